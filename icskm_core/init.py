"""Initial maps: from landmarks, automatic (eigenfunction signs), from a file."""

from __future__ import annotations

import itertools
import logging

import numpy as np

from .nn import nearest

log = logging.getLogger(__name__)

__all__ = ["from_landmarks", "automatic", "sign_candidates"]


def from_landmarks(mesh_x, mesh_y, pairs: np.ndarray) -> np.ndarray:
    """Map each source vertex to the target vertex with the most similar
    geodesic distances to the landmarks (trilateration), (n_x,).

    Parameters
    ----------
    mesh_x, mesh_y : Mesh
    pairs : (p, 2) int ndarray, p >= 3
    """
    from .geodesic import DistanceSolver

    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    if len(pairs) < 3:
        raise ValueError(f"landmark initialisation needs at least 3 pairs, got {len(pairs)}")
    sx, sy = DistanceSolver(mesh_x.V, mesh_x.F), DistanceSolver(mesh_y.V, mesh_y.F)
    Dx = np.stack([sx.from_vertex(i) for i in pairs[:, 0]], axis=1) / np.sqrt(mesh_x.area)  # (n_x, p)
    Dy = np.stack([sy.from_vertex(j) for j in pairs[:, 1]], axis=1) / np.sqrt(mesh_y.area)  # (n_y, p)
    p2p = nearest(Dx, Dy)
    p2p[pairs[:, 0]] = pairs[:, 1]
    return p2p


def _quantile_distance(f: np.ndarray, mass: np.ndarray, g: np.ndarray, mass_g: np.ndarray, q: np.ndarray) -> float:
    """L1 distance between the area-weighted quantile functions of f and g."""
    def quant(v, w):
        o = np.argsort(v)
        c = np.cumsum(w[o])
        c /= c[-1]
        return np.interp(q, c, v[o])

    return float(np.abs(quant(f, mass) - quant(g, mass_g)).mean())


def sign_candidates(spec_x, spec_y, k0: int = 6, *, ambiguity: float = 0.6, max_free: int = 6) -> list[np.ndarray]:
    """Candidate diagonal sign patterns for the first ``k0`` eigenfunctions.

    Each non-constant eigenfunction's sign is fixed when its value
    distribution matches one sign clearly better than the other (compared
    by area-weighted quantile functions); antisymmetric eigenfunctions (those
    that flip under an intrinsic symmetry) match both, and both signs are
    enumerated.

    Returns
    -------
    list of (k0 + 1,) float ndarray
        Diagonals of candidate C's (entry 0, the constant, is +1).
    """
    q = np.linspace(0.01, 0.99, 99)
    fixed = [1.0]
    free = []
    scores = []
    for i in range(1, k0 + 1):
        f, g = spec_x.evecs[:, i], spec_y.evecs[:, i]
        dp = _quantile_distance(f, spec_x.mass, g, spec_y.mass, q)
        dm = _quantile_distance(f, spec_x.mass, -g, spec_y.mass, q)
        ratio = min(dp, dm) / max(dp, dm, 1e-12)
        scores.append(ratio)
        fixed.append(1.0 if dp <= dm else -1.0)
        if ratio > ambiguity:
            free.append(i)
    # enumerate the most ambiguous ones first if there are too many
    free = sorted(free, key=lambda i: -scores[i - 1])[:max_free]
    out = []
    for signs in itertools.product((1.0, -1.0), repeat=len(free)):
        d = np.array(fixed)
        for i, s in zip(free, signs):
            d[i] = d[i] * s
        out.append(d)
    log.debug("sign candidates: ratios=%s free=%s -> %d candidates", np.round(scores, 2), free, len(out))
    return out


def automatic(mesh_x, mesh_y, spec_x, spec_y, *, k0: int = 6, k_probe: int = 30, probe_iters: int = 10, seed: int = 0):
    """Initial map with no landmarks.

    Each candidate sign pattern (:func:`sign_candidates`) gives a diagonal C
    on ``k0 + 1`` functions; a short coarse-to-fine ICP (to ``k_probe``)
    refines it; the candidate whose map preserves orientation best, then
    with the lowest kernel distortion, wins.  Orientation is what separates
    the true map from its mirror image on intrinsically symmetric shapes.

    Returns
    -------
    p2p : (n_x,) int64 ndarray
    info : dict
        Per-candidate scores.
    """
    from .icskm import Options, iterate, map_from_C, orientation_ok

    cands = sign_candidates(spec_x, spec_y, k0)
    rng = np.random.default_rng(seed)
    faces = mesh_x.F[rng.choice(mesh_x.n_faces, size=min(3000, mesh_x.n_faces), replace=False)]
    results = []
    for d in cands:
        C0 = np.diag(d)
        p2p = map_from_C(C0, spec_x.evecs, spec_y.evecs)
        opts = Options(k=k_probe, iters=probe_iters, samples=1000, k_start=k0 + 1, beta=0.1, method="icp", seed=seed)
        last = None
        for last in iterate(spec_x.evecs, spec_y.evecs, spec_x.evals, spec_y.evals, p2p, opts):
            pass
        p2p = last.p2p_xy
        orient = float(orientation_ok(mesh_y.V, mesh_y.vertex_normals, p2p[faces]).mean())
        results.append({"signs": d, "orientation": orient, "distortion": last.distortion, "p2p": p2p})
    best_orient = max(r["orientation"] for r in results)
    pool = [r for r in results if r["orientation"] >= best_orient - 0.05]
    best = min(pool, key=lambda r: r["distortion"])
    info = {"candidates": [{"signs": r["signs"].tolist(), "orientation": r["orientation"], "distortion": r["distortion"]} for r in results],
            "chosen": best["signs"].tolist()}
    log.info("automatic init: %d candidates, chosen orientation %.2f distortion %.3g", len(results), best["orientation"], best["distortion"])
    return best["p2p"], info
