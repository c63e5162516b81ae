"""Where the cats' accuracy goes: ICSKM started from the ground-truth map.

On cat0 -> cat6 (identical vertex order, so the truth is the identity), the
iterations start from the true map and the dense map is scored (the
protocol's 1024 samples) after iterations 1, 2, 5, 15 and 45: with k fixed at
200 (the `default` preset otherwise, samples drawn by area), the paper's
uniform sampling, and the ICP baseline.  A method whose fixed point were the
truth would stay near the first figure.

Usage: python benchmarks/drift_from_truth.py [OUT_DIR] [SRC TGT]
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, machine, write_json  # noqa: E402

CHECKPOINTS = (1, 2, 5, 15, 45)


def main() -> None:
    args = sys.argv[1:]
    out = Path(args[0] if args else "bench-out")
    src, tgt = (args[1], args[2]) if len(args) >= 3 else ("cat0", "cat6")
    import numpy as np

    from icskm_core import PRESETS, compute_spectrum, read_mesh
    from icskm_core.evaluate import ProtocolSamples, geodesic_errors, summarise
    from icskm_core.geodesic import DistanceSolver
    from icskm_core.icskm import iterate

    d = data_dir() / "tosca" / "meshes"
    X, Y = read_mesh(d / f"{src}.off"), read_mesh(d / f"{tgt}.off")
    sx, sy = compute_spectrum(X, 200), compute_spectrum(Y, 200)
    pts = ProtocolSamples.for_mesh(X).points
    solver = DistanceSolver(Y.V, Y.F)
    base = replace(PRESETS["default"], k_start=None, iters=max(CHECKPOINTS))
    variants = {"default, k fixed at 200": base, "uniform samples (the paper's)": replace(base, sampling="uniform"),
                "ICP baseline": replace(base, method="icp")}
    rows = []
    for label, o in variants.items():
        curve = {}
        for state in iterate(sx.evecs, sy.evecs, sx.evals, sy.evals, np.arange(X.n_vertices), o, mass_x=sx.mass):
            if state.iteration in CHECKPOINTS:
                s = summarise(geodesic_errors(Y, state.p2p_xy, pts, pts, solver=solver))
                curve[state.iteration] = [s["within_0.025"], s["within_0.05"], s["within_0.1"]]
        rows.append({"variant": label, "within_0.025_0.05_0.1": curve})
        print(label, " ".join(f"{i}: {v[0]:.1f}/{v[1]:.1f}" for i, v in curve.items()), flush=True)
    write_json(out / "drift_from_truth.json", {"machine": machine(), "pair": f"{src} -> {tgt}", "rows": rows})


if __name__ == "__main__":
    main()
