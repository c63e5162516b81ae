"""Exploration: the automatic init's fully probed candidates, scored against the truth.

For each pair, the automatic init of the ``default`` preset is run as the
engine runs it; every candidate it fully probes (its functional map at
``k_probe``) is recorded with the init's own scores (orientation, kernel
distortion, share of distances kept) and, for study, with cues the init does
not use yet: the mean distance between multiscale descriptors (WKS and HKS
over several bands of the spectrum) of random source vertices and of their
images.  Each candidate's dense map is scored against the truth (identical
vertex order): % of 1024 protocol samples whose image lies within 0.05
sqrt(area) of the true image, Euclidean (a proxy of the geodesic error that
tells a right start from a turned one, which is all this asks).

Usage: python benchmarks/init_candidates.py DATA SRC:TGT [SRC:TGT ...]   (DATA: tosca or scape; JSON lines on stdout)
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import per_pair_lines  # noqa: E402


def descriptors(spec, k: int, n: int = 16, kind: str = "wks"):
    """(n_vertices, n) WKS or HKS over eigenpairs 1..k-1, each column scaled to unit RMS."""
    import numpy as np

    lam, phi = np.maximum(spec.evals[1:k], 1e-12), spec.evecs[:, 1:k]
    if kind == "wks":
        e = np.linspace(np.log(lam[0]), np.log(lam[-1]), n)
        sigma = 7 * (e[1] - e[0])
        W = np.exp(-(e[None, :] - np.log(lam)[:, None]) ** 2 / (2 * sigma**2))
    else:
        t = np.geomspace(4 * np.log(10) / lam[-1], 4 * np.log(10) / lam[0], n)
        W = np.exp(-lam[:, None] * t[None, :])
    D = (phi**2) @ W
    return D / np.linalg.norm(D, axis=0)[None, :] * np.sqrt(len(D))


def distance_errors(iso, p2p):
    """Mean and 90th percentile of |d_X - d_Y| over the isometry probe's (source point, sample) pairs, and the
    share kept at half the probe's tolerances."""
    import numpy as np

    img_s, img_x = p2p[iso.sources], p2p[iso.samples]
    diffs, half = [], 0
    for r, y in enumerate(img_s.tolist()):
        dy = iso._solver_y.from_vertex(y)[img_x] / iso._scale_y
        dx = iso._Dx[r]
        diffs.append(np.abs(dy - dx))
        half += int(np.count_nonzero(np.abs(dy - dx) < 0.025 + 0.05 * 0.5 * (dx + dy)))
    d = np.concatenate(diffs)
    return {"dd_mean": round(float(d.mean()), 4), "dd_p90": round(float(np.quantile(d, 0.9)), 4),
            "kept_half": round(half / d.size, 4)}


def one_pair(root: Path, source: str, target: str) -> dict:
    import numpy as np

    from icskm_core import PRESETS, read_mesh
    from icskm_core import init as _init
    from icskm_core.confidence import IsometryProbe
    from icskm_core.evaluate import ProtocolSamples
    from icskm_core.icskm import map_from_C
    from icskm_core.orientation import OrientationProbe
    from icskm_core.spectrum import compute_spectra

    o = PRESETS["default"]
    X, Y = read_mesh(root / f"{source}.off"), read_mesh(root / f"{target}.off")
    sx, sy = compute_spectra([X, Y], o.k, parallel=False)
    probe, iso = OrientationProbe(X, seed=o.seed), IsometryProbe(X, Y, seed=o.seed)
    probed = []
    try_C = _init._Prober.try_C

    def spy(self, C0, label, screen=False):
        r = try_C(self, C0, label, screen)
        if not screen:
            probed.append(r)
        return r

    _init._Prober.try_C = spy
    try:
        start, info = _init.automatic_start(X, Y, sx, sy, seed=o.seed, isometry=iso, probe=probe)
    finally:
        _init._Prober.try_C = try_C
    pts = ProtocolSamples.for_mesh(X).points
    scale = np.sqrt(Y.area)
    S = np.random.default_rng(0).choice(X.n_vertices, min(3000, X.n_vertices), replace=False)
    bands = {f"{kind}{k}": (descriptors(sx, k, kind=kind), descriptors(sy, k, kind=kind))
             for kind in ("wks", "hks") for k in (30, 60, 100)}
    chosen = start.C if start.C is not None else None
    rows = []
    for r in probed:
        p2p = map_from_C(r["C"], sx.evecs, sy.evecs, method="ivf")
        err = np.linalg.norm(Y.V[p2p[pts]] - Y.V[pts], axis=1) / scale
        row = {"kind": r["label"], "signs": "".join("+" if s > 0 else "-" for s in r["signs"]),
               "orientation": round(float(r["orientation"]), 3), "distortion": float(r["distortion"]),
               "isometry": round(float(r.get("isometry", iso.kept(p2p))), 4),
               "right": round(float(np.mean(err < 0.05) * 100), 1),
               "chosen": chosen is not None and np.array_equal(r["C"], chosen),
               "alternative": any(np.array_equal(r["C"], a.C) for a in start.alternatives if a.C is not None)}
        row.update(distance_errors(iso, p2p))
        for name, (Dx, Dy) in bands.items():
            row[name] = round(float(np.mean(np.linalg.norm(Dx[S] - Dy[p2p[S]], axis=1))), 4)
        rows.append(row)
    truth = {name: round(float(np.mean(np.linalg.norm(Dx[S] - Dy[S], axis=1))), 4) for name, (Dx, Dy) in bands.items()}
    truth.update(distance_errors(iso, np.arange(X.n_vertices)), isometry=round(iso.kept(np.arange(X.n_vertices)), 4))
    return {"pair": f"{source}:{target}", "turned_by_symmetry": info["mirrored_by_target_symmetry"],
            "truth": truth, "candidates": rows}


if __name__ == "__main__":
    per_pair_lines(one_pair)
