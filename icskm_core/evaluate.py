"""The Princeton protocol: geodesic error of a map at evenly spread samples.

Error at a source point x = geodesic distance on the target between the
mapped point and the true image, divided by sqrt(target area).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geodesic import DistanceSolver, farthest_point_sampling

__all__ = ["THRESHOLDS", "geodesic_errors", "errors_allowing_symmetry", "summarise", "cumulative_curve", "ProtocolSamples"]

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
