"""Exploration: does descriptor agreement tell a body turned front to back from the right map?

For each pair, the ``default`` preset's three runs are all made (as in
``effort_policy.py``); per run: % within 0.05 against the truth (identical
vertex order), the engine's confidence and pullback residual, and the mean
distance between the wave kernel signatures (WKS, 32 energies over the first
100 eigenpairs, each column scaled to unit RMS) of 3000 random source
vertices and of their images; the same for the true map.  Lower is better.
Not used by the engine (BENCHMARKS.md has no row from it): a lead, measured.

Usage: python benchmarks/wks_runs.py DATA SRC:TGT [SRC:TGT ...]   (DATA: tosca or scape; JSON lines on stdout)
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import per_pair_lines  # noqa: E402


def one_pair(root: Path, source: str, target: str) -> dict:
    import numpy as np

    from icskm_core import PRESETS, read_mesh
    from icskm_core.descriptors import wks
    from icskm_core.evaluate import ProtocolSamples, geodesic_errors, summarise
    from icskm_core.geodesic import DistanceSolver
    from icskm_core.icskm import IterationState
    from icskm_core.pipeline import RunScored, SpectrumReady, match_iter

    X, Y = read_mesh(root / f"{source}.off"), read_mesh(root / f"{target}.off")
    pts, solver = ProtocolSamples.for_mesh(X).points, DistanceSolver(Y.V, Y.F)
    spectra, last, runs = {}, None, []
    for ev in match_iter(X, Y, replace(PRESETS["default"], restarts=3, max_runs=3), parallel=False, confidence=False):
        if isinstance(ev, SpectrumReady):
            spectra[ev.side] = ev.spectrum
        elif isinstance(ev, IterationState):
            last = ev
        elif isinstance(ev, RunScored):
            s = summarise(geodesic_errors(Y, last.p2p_xy, pts, pts, solver=solver))
            runs.append((s["within_0.05"], ev.confidence.value, ev.score, np.array(last.p2p_xy)))
    Wx = wks(spectra["source"].evals, spectra["source"].evecs)
    Wy = wks(spectra["target"].evals, spectra["target"].evecs)
    S = np.random.default_rng(0).choice(X.n_vertices, min(3000, X.n_vertices), replace=False)
    dist = lambda p: float(np.mean(np.linalg.norm(Wx[S] - Wy[p[S]], axis=1)))  # noqa: E731
    return {"pair": f"{source}:{target}", "truth_wks": round(dist(np.arange(X.n_vertices)), 4),
            "runs": [{"within_0.05": round(a, 1), "confidence": round(c, 3), "residual": round(r, 3), "wks": round(dist(p), 4)}
                     for a, c, r, p in runs]}


if __name__ == "__main__":
    per_pair_lines(one_pair)
