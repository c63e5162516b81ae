#!/usr/bin/env bash
# Every measurement behind BENCHMARKS.md (hours on 2 cores, the pyFM run the longest, with a warm
# spectrum cache). The timing scripts (speed_david, timing_table, symmetry_tosca,
# studio_latency, studio_fluidity, large_mesh) must run alone on the machine.
# Usage: benchmarks/run_all.sh [OUT_DIR]   (needs ../shared/data or $ICSKM_DATA)
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-bench-out}
DATA=${ICSKM_DATA:-../shared/data}
PY=.venv/bin/python
ICSKM=.venv/bin/icskm
SUB=benchmarks/pairs_tosca_subset.txt
CROSS=benchmarks/pairs_tosca_cross.txt
mkdir -p "$OUT"
/usr/bin/time -v $ICSKM bench "$DATA/tosca" --jobs 2 -o "$OUT/tosca_auto" 2> >(tee "$OUT/tosca_auto.log" >&2)
/usr/bin/time -v $ICSKM bench "$DATA/tosca" --preset accurate --jobs 2 -o "$OUT/tosca_accurate" 2> >(tee "$OUT/tosca_accurate.log" >&2)
/usr/bin/time -v $ICSKM bench "$DATA/tosca" --preset thorough --jobs 2 -o "$OUT/tosca_thorough" 2> >(tee "$OUT/tosca_thorough.log" >&2)
$ICSKM bench "$DATA/tosca" --init landmarks:5 --preset accurate --jobs 2 -o "$OUT/tosca_lm5_accurate"
$ICSKM bench "$DATA/tosca" --init landmarks:5 --preset thorough --jobs 2 -o "$OUT/tosca_lm5_thorough"
OPENBLAS_NUM_THREADS=1 $ICSKM bench "$DATA/tosca" --init landmarks:5 --method pyfm-zoomout --jobs 2 -o "$OUT/tosca_pyfm"
$ICSKM bench "$DATA/tosca" --method icp --jobs 2 -o "$OUT/tosca_icp"
$ICSKM bench "$DATA/scape" --jobs 2 -o "$OUT/scape_auto"
$ICSKM bench "$DATA/scape" --preset accurate --jobs 2 -o "$OUT/scape_accurate"
$ICSKM bench "$DATA/scape" --preset accurate --allow-symmetry --jobs 2 -o "$OUT/scape_accurate_sym"
$ICSKM bench "$DATA/scape" --preset thorough --jobs 2 -o "$OUT/scape_thorough"
$ICSKM bench "$DATA/scape" --preset thorough --allow-symmetry --jobs 2 -o "$OUT/scape_thorough_sym"
$ICSKM bench "$DATA/tosca" --pairs $CROSS --init pid-half --jobs 2 -o "$OUT/tosca_cross"
$ICSKM bench "$DATA/tosca" --pairs $CROSS --init pid-half --preset accurate --jobs 2 -o "$OUT/tosca_cross_accurate"
$ICSKM bench "$DATA/tosca" --pairs $CROSS --init pid-half --method pyfm-zoomout --jobs 2 -o "$OUT/tosca_cross_pyfm"
$ICSKM bench "$DATA/tosca" --pairs $SUB --jobs 2 -o "$OUT/tosca_auto_subset"
$ICSKM bench "$DATA/tosca" --pairs $SUB --method icp --jobs 2 -o "$OUT/tosca_icp_subset"
$ICSKM bench "$DATA/tosca" --pairs $SUB --init landmarks:5 --jobs 2 -o "$OUT/tosca_lm5_subset"
$ICSKM bench "$DATA/tosca" --pairs $SUB --init landmarks:5 --preset accurate --jobs 2 -o "$OUT/tosca_lm5_accurate_subset"
$ICSKM bench "$DATA/tosca" --pairs $SUB --init landmarks:5 --method pyfm-zoomout --jobs 2 -o "$OUT/tosca_pyfm_subset"
$PY benchmarks/drift_from_truth.py "$OUT"
$PY benchmarks/symmetry_tosca.py "$OUT"
$PY benchmarks/speed_david.py "$OUT"
$PY benchmarks/speed_ab.py "$OUT" --revs 03d4dc4,HEAD --reps 6   # the speed bar as a ratio to the code it was set with
xvfb-run -a $PY benchmarks/studio_latency.py "$OUT"
xvfb-run -a -s "-screen 0 1920x1080x24" $PY benchmarks/studio_fluidity.py "$OUT"
$PY benchmarks/nn_recall.py > "$OUT/nn_recall.txt"
$PY benchmarks/timing_table.py "$OUT"
$PY benchmarks/large_mesh.py "$OUT"
$PY benchmarks/error_map_bound.py "$OUT"
# generalisation: the stress set, the confidence, adaptive effort, landmarks as constraints
$PY benchmarks/stress_set.py "$OUT"
$PY benchmarks/confidence_calibration.py "$OUT"
$PY benchmarks/confidence_calibration.py "$OUT" --set max_runs=3
$PY benchmarks/effort_policy.py "$OUT"
$PY benchmarks/truth_isometry.py --json "$OUT/truth_isometry.json"
$PY benchmarks/truth_isometry.py --pairs "$DATA/tosca/pairs.txt" --json "$OUT/truth_isometry_all.json"
$PY benchmarks/landmark_counts.py "$OUT" --weights 0,1 --widths 0.05 --pyfm
$PY benchmarks/landmark_counts.py "$OUT" --data scape --pairs benchmarks/pairs_scape_subset.txt --weights 1 --widths 0.05 --pyfm
# stop 18: 5 landmarks on every pair (TOSCA's 45, SCAPE's 10 and the 30 extra), both candidates of a landmark start scored
grep -hv '^#' benchmarks/pairs_scape_extra.txt "$DATA/scape/pairs.txt" > "$OUT/pairs_scape_all.txt"
$PY benchmarks/landmark_counts.py "$OUT" --tag wide --data scape --pairs "$OUT/pairs_scape_all.txt" --counts 5 --weights 1 --widths 0.05
$PY benchmarks/landmark_counts.py "$OUT" --tag wide --counts 5 --weights 1 --widths 0.05
# stop 19: landmark starts on remeshed targets (SCAPE's subset at every count, TOSCA's at 5, 20, 50), two people
$PY benchmarks/landmark_counts.py "$OUT" --data scape --pairs benchmarks/pairs_scape_subset.txt --weights 1 --widths 0.05 --pyfm --variant remeshed
$PY benchmarks/landmark_counts.py "$OUT" --pairs benchmarks/pairs_tosca_subset.txt --counts 5,20,50 --weights 1 --widths 0.05 --variant remeshed
$PY benchmarks/cross_person.py "$OUT"
$PY benchmarks/cross_person.py "$OUT" --landmarks 5 --pyfm
# stop 20: the other way (both readings of every pair below 0.95; the threshold replayed)
$PY benchmarks/other_way.py "$OUT"
$PY benchmarks/landmark_check.py "$OUT"
$PY benchmarks/landmark_loop.py "$OUT"
$PY benchmarks/quality_map.py "$OUT"
$PY benchmarks/make_report.py "$OUT"
