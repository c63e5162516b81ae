"""How isometric is the ground truth?  The ceiling of every intrinsic matcher.

For each pair (one class, identical vertex order: the truth is the
identity), geodesic distances from 20 random vertices (the first 20 of
``landmark_counts.py``'s landmarks) to the 1024 protocol samples are
compared between source and target: ``|d_X - d_Y|`` in sqrt(area) units
(median and 90th percentile) and relative to the mean of the two (median;
distances under 0.05 count as 0.05).  A method that trusts distances or
kernels (ICSKM, landmark trilateration, the isometry part of the
confidence) is pulled away from the truth where the truth itself changes
them by about the protocol's 0.05.  The last column is the truth scored by the
confidence's own distance part (:class:`~icskm_core.confidence.IsometryProbe`):
what a right map of the pair can score there.

Usage: python benchmarks/truth_isometry.py [--pairs FILE] [--json OUT]  (every TOSCA pair: --pairs ../shared/data/tosca/pairs.txt)
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, read_pairs  # noqa: E402
from landmark_counts import _landmarks  # noqa: E402


def measure(source: str, target: str, root: Path, n: int = 20) -> dict:
    import numpy as np

    from icskm_core import read_mesh
    from icskm_core.anchors import landmark_anchors
    from icskm_core.confidence import IsometryProbe
    from icskm_core.evaluate import ProtocolSamples

    X, Y = read_mesh(root / f"{source}.off"), read_mesh(root / f"{target}.off")
    lm = _landmarks(X.n_vertices, f"{source}_to_{target}")[:n]
    a = landmark_anchors(X, Y, np.stack([lm, lm], 1))  # heat-method distance fields, / sqrt(area)
    pts = ProtocolSamples.for_mesh(X).points
    dx, dy = a.D_x[pts], a.D_y[pts]
    diff = np.abs(dx - dy)
    rel = diff / np.maximum(0.5 * (dx + dy), 0.05)
    # the truth read by the confidence's own distance part: what a right map of this pair can score there
    kept = IsometryProbe(X, Y).kept(np.arange(X.n_vertices))
    return {"source": source, "target": target, "median": float(np.median(diff)), "p90": float(np.percentile(diff, 90)),
            "relative_median": float(np.median(rel)), "truth_isometry": float(kept)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    here = Path(__file__).resolve().parent
    ap.add_argument("--pairs", default=str(here / "pairs_tosca_subset.txt"))
    ap.add_argument("--json")
    a = ap.parse_args()
    root = data_dir() / "tosca" / "meshes"
    pairs = read_pairs(a.pairs)
    rows = [measure(s, t, root) for s, t in pairs]
    print("| pair | median abs(d_X - d_Y) | 90th percentile | median relative | the truth's isometry part |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['source']} -> {r['target']} | {r['median']:.3f} | {r['p90']:.3f} | {100 * r['relative_median']:.1f} % "
              f"| {r['truth_isometry']:.2f} |")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
