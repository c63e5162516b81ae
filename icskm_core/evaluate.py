"""The Princeton protocol: geodesic error of a map at evenly spread samples.

Error at a source point x = geodesic distance on the target between the
mapped point and the true image, divided by sqrt(target area).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geodesic import DistanceSolver, farthest_point_sampling

__all__ = ["THRESHOLDS", "geodesic_errors", "errors_allowing_symmetry", "summarise", "cumulative_curve", "ProtocolSamples",
           "trilaterate_mirrors", "symmetry_landmark_errors"]

#: thresholds reported by the CLI and the benchmark
THRESHOLDS = (0.025, 0.05, 0.1, 0.15, 0.25)


def geodesic_errors(target, p2p: np.ndarray, truth: np.ndarray, points: np.ndarray, *, solver: DistanceSolver | None = None,
                    method: str = "heat") -> np.ndarray:
    """Normalised geodesic errors of a map at some source points.

    Parameters
    ----------
    target : Mesh
    p2p : (n_x,) int ndarray
        The map under test, X -> Y.
    truth : (p,) int ndarray
        True image of each evaluated point (indices into Y).
    points : (p,) int ndarray
        Evaluated source vertices.
    solver : DistanceSolver, optional
        Reused across calls on the same target.

    Returns
    -------
    (p,) float64 ndarray
    """
    solver = solver or DistanceSolver(target.V, target.F, method)
    d = solver.between(np.asarray(truth), np.asarray(p2p)[np.asarray(points)])
    return d / np.sqrt(target.area)


def errors_allowing_symmetry(target, p2p, truth, truth_flipped, points, *, solver: DistanceSolver | None = None,
                             method: str = "heat") -> tuple[np.ndarray, bool]:
    """Errors against the truth or its mirror image, whichever is lower on
    average (chosen once for the whole map, as in the paper's SCAPE figure).

    Returns
    -------
    errors : (p,) ndarray
    flipped : bool
        True when the mirrored truth was used.
    """
    solver = solver or DistanceSolver(target.V, target.F, method)
    e = geodesic_errors(target, p2p, truth, points, solver=solver)
    ef = geodesic_errors(target, p2p, truth_flipped, points, solver=solver)
    return (ef, True) if ef.mean() < e.mean() else (e, False)


def summarise(errors: np.ndarray, thresholds=THRESHOLDS) -> dict:
    """Mean error and percentage within each threshold."""
    e = np.asarray(errors, float)
    out = {"n": int(e.size), "mean": float(e.mean()) if e.size else float("nan")}
    for t in thresholds:
        out[f"within_{t:g}"] = 100.0 * float((e <= t).mean()) if e.size else float("nan")
    return out


def cumulative_curve(errors: np.ndarray, *, max_error: float = 0.25, steps: int = 101) -> tuple[np.ndarray, np.ndarray]:
    """(thresholds, percentage of errors <= threshold) on [0, max_error]."""
    t = np.linspace(0.0, max_error, steps)
    e = np.sort(np.asarray(errors, float))
    return t, 100.0 * np.searchsorted(e, t, side="right") / max(1, e.size)


@dataclass(frozen=True)
class ProtocolSamples:
    """The 1024 evenly spread source samples of the protocol (deterministic)."""

    points: np.ndarray

    @classmethod
    def for_mesh(cls, mesh, n: int = 1024) -> "ProtocolSamples":
        return cls(farthest_point_sampling(mesh.V, n))


def trilaterate_mirrors(mesh, landmarks: np.ndarray, partner: np.ndarray, *,
                        solver: DistanceSolver | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Where an isometric self-symmetry must send each landmark, judged from the other landmarks alone.

    An intrinsic symmetry S preserves geodesic distances, so the mirror
    image of landmark j is the point whose distances to the landmarks q
    equal j's distances to their partners S(q).  This finds, for every
    landmark j, the vertex that best fits those distances (median absolute
    difference over the other landmarks, heat-method geodesics).  It checks
    a symmetry annotation against itself: where the annotated partner of j
    lies far from the trilaterated mirror of j, the annotation is not a
    mirror pair of the shape's symmetry.

    Parameters
    ----------
    mesh : Mesh
    landmarks : (L,) int ndarray
        Landmark vertices.
    partner : (L,) int ndarray
        Index (into ``landmarks``) of each landmark's mirror partner: itself
        on the axis, -1 when it has none (then it is neither placed nor used).

    Returns
    -------
    mirror : (L,) int64 ndarray
        Trilaterated mirror vertex of each landmark (-1 without a partner).
    fit : (L,) float64 ndarray
        Its median distance misfit / sqrt(area) (nan without a partner).
    """
    landmarks, partner = np.asarray(landmarks, np.int64), np.asarray(partner, np.int64)
    if landmarks.shape != partner.shape:
        raise ValueError("landmarks and partner must have the same length")
    solver = solver or DistanceSolver(mesh.V, mesh.F)
    scale = np.sqrt(mesh.area)
    D = np.stack([solver.from_vertex(int(v)) for v in landmarks]) / scale  # (L, n)
    mirror = np.full(len(landmarks), -1, np.int64)
    fit = np.full(len(landmarks), np.nan)
    for j in np.flatnonzero(partner >= 0):
        others = [q for q in np.flatnonzero(partner >= 0) if q != j and q != partner[j]]
        if len(others) < 3:
            continue
        want = D[j, landmarks[partner[others]]]  # d(j, S(q)) = d(S(j), q)
        misfit = np.median(np.abs(D[others] - want[:, None]), axis=0)
        mirror[j] = int(np.argmin(misfit))
        fit[j] = float(misfit[mirror[j]])
    return mirror, fit


def symmetry_landmark_errors(mesh, p2p: np.ndarray, landmarks: np.ndarray, pairs: np.ndarray, axis: np.ndarray, *,
                             solver: DistanceSolver | None = None) -> dict[str, np.ndarray]:
    """A self-map scored on a symmetry annotation (``.sym.info``), all / sqrt(area).

    Per pair direction i -> j (``pairs`` both ways): ``"pairs"`` the map's
    distance to the annotated partner, ``"offset"`` the annotated partner's
    distance to the trilaterated mirror of i (:func:`trilaterate_mirrors`),
    ``"mirror"`` the map's distance to that mirror; ``"axis"`` each axis
    landmark's distance to its own image.
    """
    landmarks, pairs, axis = (np.asarray(a, np.int64) for a in (landmarks, pairs, axis))
    solver = solver or DistanceSolver(mesh.V, mesh.F)
    s = np.sqrt(mesh.area)
    partner = np.full(len(landmarks), -1)
    partner[pairs[:, 0]], partner[pairs[:, 1]], partner[axis] = pairs[:, 1], pairs[:, 0], axis
    mirror, _ = trilaterate_mirrors(mesh, landmarks, partner, solver=solver)
    i, j = np.r_[pairs[:, 0], pairs[:, 1]], np.r_[pairs[:, 1], pairs[:, 0]]
    return {"pairs": solver.between(landmarks[j], p2p[landmarks[i]]) / s,
            "offset": solver.between(landmarks[j], mirror[i]) / s,
            "mirror": solver.between(mirror[i], p2p[landmarks[i]]) / s,
            "axis": solver.between(landmarks[axis], p2p[landmarks[axis]]) / s}
