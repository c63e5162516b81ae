"""Recall and speed of the inverted-file nearest neighbour against the exact blocked GEMM.

The embedding is the one the final dense map searches: target eigenfunctions
times the ground-truth functional map, david0 -> david12 (52k vertices), k = 200.

Usage: python benchmarks/nn_recall.py [PAIR_SRC PAIR_TGT]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, machine  # noqa: E402


def main() -> None:
    import numpy as np

    from icskm_core import read_mesh
    from icskm_core.evaluate import ProtocolSamples, geodesic_errors, summarise
    from icskm_core.nn import nearest, nearest_ivf
    from icskm_core.spectrum import compute_spectrum

    a, b = (sys.argv[1], sys.argv[2]) if len(sys.argv) > 2 else ("david0", "david12")
    d = data_dir() / "tosca" / "meshes"
    X, Y = read_mesh(d / f"{a}.off"), read_mesh(d / f"{b}.off")
    sx, sy = compute_spectrum(X, 200), compute_spectrum(Y, 200)
    C = sy.evecs.T @ (sy.mass[:, None] * sx.evecs)  # ground-truth C (same vertex order)
    Z = sy.evecs @ C
    t = time.perf_counter()
    exact = nearest(sx.evecs, Z)
    t_exact = time.perf_counter() - t
    pts = ProtocolSamples.for_mesh(X).points
    print(f"{machine()}; {a} -> {b}, {X.n_vertices} queries, k=200")
    print(f"exact: {t_exact:.1f} s; " + "{:.1f}/{:.1f}/{:.1f}".format(*[summarise(geodesic_errors(Y, exact, pts, pts))[f'within_{x}'] for x in (0.025, 0.05, 0.1)]))
    for n_probe in (4, 8, 12, 24):
        t = time.perf_counter()
        approx = nearest_ivf(sx.evecs, Z, n_probe=n_probe)
        el = time.perf_counter() - t
        s = summarise(geodesic_errors(Y, approx, pts, pts))
        print(f"ivf n_probe={n_probe}: {el:.1f} s ({t_exact / el:.1f}x), same as exact for {100 * np.mean(approx == exact):.2f} % "
              f"of vertices; {s['within_0.025']:.1f}/{s['within_0.05']:.1f}/{s['within_0.1']:.1f} % within 0.025/0.05/0.1")


if __name__ == "__main__":
    main()
