"""How close the studio's per-vertex geodesic error map comes to the benchmark's geodesic error.

The studio colours every vertex by its error each iteration, through
:class:`icskm_core.geodesic.AnchorBound` (Euclidean distance and 256 anchor
distance fields, both lower bounds).  Here the same map (the ``default``
preset's, for each pair) is scored both ways at the protocol's 1024 samples:
the heat-method distance of the benchmark and the bound; the script prints
the % within each threshold for both, how far the bound falls below, and
what the bound costs (set-up once per mesh, then one query of every vertex).

Usage: python benchmarks/error_map_bound.py [OUT_DIR] [SRC TGT ...]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, machine, write_json  # noqa: E402

PAIRS = (("cat7", "cat1"), ("dog1", "dog0"), ("david0", "david12"))


def main() -> None:
    args = sys.argv[1:]
    out = Path(args[0] if args else "bench-out")
    names = args[1:]
    pairs = list(zip(names[::2], names[1::2])) if names else PAIRS
    import numpy as np

    from icskm_core import PRESETS, match, read_mesh
    from icskm_core.evaluate import THRESHOLDS, ProtocolSamples, geodesic_errors, summarise
    from icskm_core.geodesic import AnchorBound, DistanceSolver

    d = data_dir() / "tosca" / "meshes"
    rows = []
    for src, tgt in pairs:
        X, Y = read_mesh(d / f"{src}.off"), read_mesh(d / f"{tgt}.off")
        p2p = match(X, Y, PRESETS["default"], inverse=False).p2p_xy
        pts = ProtocolSamples.for_mesh(X).points
        heat = geodesic_errors(Y, p2p, pts, pts, solver=DistanceSolver(Y.V, Y.F))
        t0 = time.perf_counter()
        bound = AnchorBound(Y.V, Y.F)
        t_setup = time.perf_counter() - t0
        t0 = time.perf_counter()
        every = bound.between(p2p, np.arange(Y.n_vertices)) / np.sqrt(Y.area)  # what the studio computes
        t_query = time.perf_counter() - t0
        low = every[pts]
        euclid = np.linalg.norm(Y.V[p2p[pts]] - Y.V[pts], axis=1) / np.sqrt(Y.area)
        s_heat, s_low, s_euc = summarise(heat), summarise(low), summarise(euclid)
        gap = heat - low
        row = {"pair": f"{src} -> {tgt}", "n_vertices": Y.n_vertices, "setup_s": t_setup, "query_all_s": t_query,
               "heat": s_heat, "bound": s_low, "euclidean": s_euc,
               "median_gap": float(np.median(gap)), "p95_gap": float(np.percentile(gap, 95)),
               "max_gap": float(gap.max())}
        rows.append(row)
        fmt = lambda s: " / ".join(f"{s[f'within_{t}']:.1f}" for t in THRESHOLDS[:4])  # noqa: E731
        print(f"{src} -> {tgt} ({Y.n_vertices} vertices): % within {' / '.join(map(str, THRESHOLDS[:4]))}: "
              f"heat {fmt(s_heat)}; bound {fmt(s_low)}; Euclidean alone {fmt(s_euc)}; heat - bound median "
              f"{row['median_gap']:.4f}, 95th percentile {row['p95_gap']:.4f}; set-up {t_setup:.1f} s, "
              f"all {Y.n_vertices} vertices {1000 * t_query:.0f} ms", flush=True)
    write_json(out / "error_map_bound.json", {"machine": machine(), "rows": rows})


if __name__ == "__main__":
    main()
