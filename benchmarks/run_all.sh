#!/usr/bin/env bash
# Every measurement behind BENCHMARKS.md, in order of importance (about an hour on 2 cores).
# Usage: benchmarks/run_all.sh [OUT_DIR]   (needs ../shared/data or $ICSKM_DATA)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-bench-out}
DATA=${ICSKM_DATA:-../shared/data}
PY=.venv/bin/python
ICSKM=.venv/bin/icskm
SUB=benchmarks/pairs_tosca_subset.txt
mkdir -p "$OUT"
/usr/bin/time -v $ICSKM bench "$DATA/tosca" --jobs 2 -o "$OUT/tosca_auto" 2> >(tee "$OUT/tosca_auto.log" >&2)
$ICSKM bench "$DATA/scape" --jobs 2 -o "$OUT/scape_auto"
$PY benchmarks/symmetry_tosca.py "$OUT"
$PY benchmarks/speed_david.py "$OUT"
xvfb-run -a $PY benchmarks/studio_latency.py "$OUT"
$ICSKM bench "$DATA/tosca" --pairs $SUB --method icp --jobs 2 -o "$OUT/tosca_icp_subset"
$ICSKM bench "$DATA/tosca" --pairs $SUB --init landmarks:5 --jobs 2 -o "$OUT/tosca_lm5_subset"
$ICSKM bench "$DATA/tosca" --pairs $SUB --init landmarks:5 --method pyfm-zoomout --jobs 2 -o "$OUT/tosca_pyfm_subset"
$PY benchmarks/nn_recall.py > "$OUT/nn_recall.txt"
$PY benchmarks/large_mesh.py "$OUT"
$PY benchmarks/timing_table.py "$OUT"
$PY benchmarks/make_report.py "$OUT"
