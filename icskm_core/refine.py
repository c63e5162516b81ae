"""Bijective refinement of a pair of dense maps (a last stage after ICSKM).

ICSKM estimates C from a random sample of 2000 points; its maps are right
at large scale and smeared at the scale of a few edges.  This stage treats
every vertex and both directions at once, after the discrete solver of Ren
et al., "Discrete Optimization for Shape Matching" (SGP 2021): with the
functional maps that the two point maps induce by projection,

    C_yx = Phi_x^T M_x Phi_y[p2p_xy]     (functions on Y pulled back to X)
    C_xy = Phi_y^T M_y Phi_x[p2p_yx]     (functions on X pulled back to Y)

each vertex x takes the target vertex y minimising

    ||Phi_x[x] C_yx - Phi_y[y]||^2 + ||Phi_x[x] - Phi_y[y] C_xy||^2

(the first term asks that the map transports the basis, the second that it
agrees with the map the other way: bijectivity), and symmetrically for the
target's vertices.  Both terms are one nearest-neighbour search in the
concatenated 2k-dimensional embedding.

What it gains on the benchmark pairs (the ``accurate`` preset is
``default`` plus 3 iterations) is in ``BENCHMARKS.md``.  Tried beside it on
cat0 -> cat6 and centaur1 -> centaur4: a projection alone (ZoomOut at fixed
k, no bijectivity term) gains about half as much, ZoomOut's growing-k
schedule started from the ICSKM map loses accuracy, and estimating the
functional maps from a random 5000-vertex subsample loses most of the gain.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Iterator

import numpy as np

from .nn import nearest, nearest_ivf

log = logging.getLogger(__name__)

__all__ = ["RefineState", "bijective_refine_iter", "bijective_refine", "pullback_C", "pullback_residual"]


def pullback_C(Phi_to: np.ndarray, mass_to: np.ndarray, Phi_from_at_map: np.ndarray) -> np.ndarray:
    """Functional map of a point map by projection: ``Phi_to^T M Phi_from[p2p]``, (k, k).

    ``Phi_from_at_map`` is the other shape's basis at the images of
    ``Phi_to``'s vertices: row i is ``Phi_from[p2p[i]]``.
    """
    return Phi_to.T @ (np.asarray(mass_to)[:, None] * Phi_from_at_map)


def pullback_residual(Phi_x: np.ndarray, Phi_y: np.ndarray, mass_x: np.ndarray, mass_y: np.ndarray,
                      p2p_xy: np.ndarray, p2p_yx: np.ndarray, k: int = 50) -> float:
    """How far a pair of maps is from carrying smooth functions to smooth functions.

    For each direction, the first ``k`` eigenfunctions of the other shape are
    pulled back through the map and projected onto this shape's first ``k``;
    the score is the mass-weighted squared remainder, summed over both
    directions.  A map that is smooth (near-isometric) keeps low-frequency
    functions low-frequency: the remainder is small.  A map that folds a part
    onto the wrong one (a tail onto a leg) tears them: the remainder grows.
    Used to choose among restarts of the same pair (lower is better); the
    figures behind that choice are in ``BENCHMARKS.md``.
    """
    k = min(k, Phi_x.shape[1], Phi_y.shape[1])
    total = 0.0
    for P, mass, Q_at_map in ((Phi_x[:, :k], mass_x, Phi_y[p2p_xy, :k]), (Phi_y[:, :k], mass_y, Phi_x[p2p_yx, :k])):
        R = Q_at_map - P @ pullback_C(P, mass, Q_at_map)
        total += float(np.einsum("i,ij,ij->", np.asarray(mass, float), R, R))
    return total


@dataclass(frozen=True)
class RefineState:
    """One iteration of :func:`bijective_refine_iter` (maps read-only)."""

    iteration: int
    n_iterations: int
    p2p_xy: np.ndarray
    p2p_yx: np.ndarray
    changed: float
    seconds: float


def bijective_refine_iter(Phi_x: np.ndarray, Phi_y: np.ndarray, mass_x: np.ndarray, mass_y: np.ndarray,
                          p2p_xy: np.ndarray, p2p_yx: np.ndarray, *, k: int | None = None, iters: int = 3,
                          search: str = "ivf", anchors=None) -> Iterator[RefineState]:
    """Refine both maps, yielding one :class:`RefineState` per iteration.

    Parameters
    ----------
    Phi_x, Phi_y : (n_x, K), (n_y, K) ndarray
        M-orthonormal eigenfunctions.
    mass_x, mass_y : (n_x,), (n_y,) ndarray
        Lumped masses of the unit-area shapes.
    p2p_xy, p2p_yx : int ndarray
        The maps to refine.
    k : int, optional
        Eigenfunctions used (default all).
    iters : int
    search : {"ivf", "exact"}
        Nearest-neighbour search (see :mod:`icskm_core.nn`).
    anchors : Anchors, optional
        Landmarks (:mod:`icskm_core.anchors`): their features join both
        searches and both maps are pinned at them after every iteration, so
        the functional maps of the next iteration see them too.
    """
    if search not in ("ivf", "exact"):
        raise ValueError(f"search must be 'ivf' or 'exact', got {search!r}")
    k = min(k or Phi_x.shape[1], Phi_x.shape[1], Phi_y.shape[1])
    Px, Py = Phi_x[:, :k], Phi_y[:, :k]
    p2p_xy, p2p_yx = np.asarray(p2p_xy, np.int64), np.asarray(p2p_yx, np.int64)
    if p2p_xy.shape != (len(Px),) or p2p_yx.shape != (len(Py),):
        raise ValueError("the maps must have one entry per vertex of their source")
    nn = nearest_ivf if search == "ivf" else nearest
    for it in range(iters):
        t0 = time.perf_counter()
        C_yx = pullback_C(Px, mass_x, Py[p2p_xy])  # Py[p2p_xy] ~ Px C_yx
        C_xy = pullback_C(Py, mass_y, Px[p2p_yx])  # Px[p2p_yx] ~ Py C_xy
        PxC, PyC = Px @ C_yx, Py @ C_xy
        fx = fy = np.zeros((0, 0))
        if anchors is not None:  # the landmark features, weighed for two k-function blocks per row
            fx, fy = anchors.augment(np.zeros((len(Px), 0)), np.zeros((len(Py), 0)), 2 * k)
        new_xy = nn(_cat(PxC, Px, fx), _cat(Py, PyC, fy))
        new_yx = nn(_cat(PyC, Py, fy), _cat(Px, PxC, fx))
        if anchors is not None:
            new_xy, new_yx = anchors.pin(new_xy, new_yx)
        changed = float(np.mean(new_xy != p2p_xy))
        p2p_xy, p2p_yx = new_xy, new_yx
        p2p_xy.setflags(write=False)
        p2p_yx.setflags(write=False)
        dt = time.perf_counter() - t0
        log.debug("bijective refinement %d/%d: %.1f%% of source vertices moved (%.2fs)", it + 1, iters, 100 * changed, dt)
        yield RefineState(it + 1, iters, p2p_xy, p2p_yx, changed, dt)


def _cat(*blocks) -> np.ndarray:
    return np.hstack([b for b in blocks if b.size])


def bijective_refine(Phi_x, Phi_y, mass_x, mass_y, p2p_xy, p2p_yx, **kwargs) -> tuple[np.ndarray, np.ndarray]:
    """Consume :func:`bijective_refine_iter`; returns the final ``(p2p_xy, p2p_yx)``."""
    for st in bijective_refine_iter(Phi_x, Phi_y, mass_x, mass_y, p2p_xy, p2p_yx, **kwargs):
        p2p_xy, p2p_yx = st.p2p_xy, st.p2p_yx
    return np.asarray(p2p_xy), np.asarray(p2p_yx)
