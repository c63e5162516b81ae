"""ZoomOut (Melzi et al., SIGGRAPH Asia 2019): a second reading of a landmark start's map.

From a small functional map ``C0`` (k0, k0), ZoomOut alternates two steps
while k grows by ``step`` up to ``k``:

    p2p(x)  = argmin_y || Phi_x[x] - Phi_y[y] C_yx^T ||   (the map of the current C)
    C_yx    = Phi_x^T M_x Phi_y[p2p]                      (the C of the current map, one size larger)

with no regulariser and no kernel weights: the map is whatever the spectral
embedding, grown one band at a time, keeps.  Here both steps run on a fixed
set of source vertices searched among a fixed set of target vertices, with
the landmarks in every search (their features) and pinned.  Up to
:data:`SAMPLES` vertices a side that set is every vertex, and the
projection is the exact mass-weighted sum (ZoomOut as published, and as
pyFM runs it); on larger meshes it is an area-weighted sample, and the
projection gives each vertex's mass to its nearest sample vertex (a Voronoi
quadrature: on TOSCA cat0 -> cat6 from an automatic run's map, an 8000-vertex
sample of the 27,894 (the target searched whole) scored 65.1 / 93.6 % within
0.025 / 0.05, refined, against 65.5 / 93.8 on every vertex and 33.0 / 77.9 with
the sample's own masses as a Monte-Carlo sum; ad hoc, stop 24).  Each step is one nearest-neighbour search
(the inverted file of :mod:`icskm_core.nn` unless told), and the last step's
map is the dense map.

Why it is here: on SCAPE mesh001 -> mesh002 from 5 landmarks an arm comes
out turned about its own axis from ICSKM's iterations, from the landmarks'
start and from a right map alike (96.3 % within 0.05), where ZoomOut,
refined, untwists it (99.9).  The pipeline starts it from the run's map
projected onto its first 30 basis functions
(:data:`icskm_core.pipeline.ZOOMOUT_FROM`, ``ZOOMOUT_K0``): ZoomOut as a
refinement of a map, its paper's use.  Started from the landmarks' own
20 x 20 map (stops 18 to 22) it could undo what the run got right on
non-isometric pairs (cat0 -> cat6 from 3 landmarks: 65.7 % within 0.05
against the run's 93.7; gorilla14 -> gorilla8: 95.4 against 99.0).  It is a
candidate beside the run, kept unless the run is clearly the more confident
(:meth:`icskm_core.pipeline._Matcher._zoomout_kept`).  The figures are in
``BENCHMARKS.md``.  pyFM has a ZoomOut too, but it is a
benchmark peer here (its own meshes and spectra), and the loop is a few
lines once the landmarks must join every search.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Iterator

import numpy as np
from scipy.spatial import cKDTree

from .icskm import map_from_C

__all__ = ["ZoomOutStep", "zoomout_iter", "zoomout", "SAMPLES", "STEP"]

#: at most this many source and target vertices in the steps: every vertex of a mesh up to that size (TOSCA's
#: david, 52,565 vertices, included).  Until stop 24 a sample weighed itself by its own masses; a 5000-vertex
#: sample then (the size before stop 22) estimated a 200 x 200 projection with a Monte-Carlo error of about
#: sqrt(200 / 5000) = 0.2 of a row and quantised the images to 5000 target points: horse0 -> horse10 from 5
#: landmarks, refined, 81.2 / 98.7 % within 0.025 / 0.05 against 98.7 / 99.8 with every vertex (BENCHMARKS.md,
#: *Landmark starts*).  A larger source now gets the Voronoi quadrature above (the pipeline passes its
#: vertices).  Searching every vertex of a larger target instead of a sample was tried at stop 24 and not kept:
#: david0 -> david12 with the target at 123,797 vertices, 5 landmarks, ZoomOut 66.9 s against 41.4 s, both
#: 100 % within 0.025 after the refinement (two runs at a time)
SAMPLES = 60_000
#: growth of k per step (ZoomOut's and pyFM's usual step)
STEP = 5


@dataclass(frozen=True)
class ZoomOutStep:
    """One step of :func:`zoomout_iter`: the size ``k`` reached, and, on the last step, the dense map."""

    k: int
    k_final: int
    C: np.ndarray
    seconds: float
    p2p_xy: np.ndarray | None = None


def zoomout_iter(Phi_x: np.ndarray, Phi_y: np.ndarray, mass_x: np.ndarray, C0: np.ndarray, *, k: int | None = None,
                 step: int = STEP, samples: int = SAMPLES, seed: int = 0, anchors=None,
                 dense_nn: str = "ivf", V_x: np.ndarray | None = None,
                 target_samples: int | None = None) -> Iterator[ZoomOutStep]:
    """ZoomOut from ``C0`` (k0, k0; the convention of :func:`~icskm_core.icskm.map_from_C`) to ``k``,
    one :class:`ZoomOutStep` per size; the last carries ``p2p_xy`` (n_x,), searched on every vertex.
    ``dense_nn``: the search of every step ({"ivf", "exact"}).  ``V_x``: the source's vertex positions; on a
    sample (more than ``samples`` vertices) each vertex's mass then goes to its nearest sample vertex (a
    Voronoi quadrature of the projection), else the sample's own masses, rescaled (a Monte-Carlo sum).
    ``target_samples``: the target's sample size, if not ``samples``."""
    k = min(k or Phi_x.shape[1], Phi_x.shape[1], Phi_y.shape[1])
    k0 = min(len(C0), k)
    rng = np.random.default_rng(seed)
    n_x, n_y = len(Phi_x), len(Phi_y)
    mass = np.asarray(mass_x, float)
    w = np.where(np.isfinite(mass) & (mass > 0), mass, 0.0)
    lm_x = lm_y = np.zeros(0, np.int64)
    if anchors is not None:
        lm_x, lm_y = anchors.pairs[:, 0], anchors.pairs[:, 1]
    if samples >= np.count_nonzero(w):  # every vertex: the exact projection
        S = np.union1d(lm_x, np.flatnonzero(w))
    else:
        S = np.unique(np.concatenate([lm_x, rng.choice(n_x, samples, replace=False, p=w / w.sum())]))
    n_T = samples if target_samples is None else target_samples
    T = np.arange(n_y) if n_T >= n_y else np.unique(np.concatenate([lm_y, rng.choice(n_y, n_T, replace=False)]))
    if V_x is not None and len(S) < np.count_nonzero(w):
        cell = cKDTree(V_x[S]).query(V_x)[1]  # each vertex's mass goes to the sample nearest to it
        w_S = np.bincount(cell, weights=w, minlength=len(S))
    else:
        w_S = w[S] * (w.sum() / w[S].sum())  # on a sample, a Monte-Carlo estimate of the projection onto the source basis
    at = np.searchsorted(S, lm_x)  # the landmarks' rows in the sample
    C = np.asarray(C0)[:k0, :k0]
    sizes = list(range(k0, k + 1, step))
    if sizes[-1] != k:
        sizes.append(k)
    Phi_y_T = Phi_y if len(T) == n_y else Phi_y[T]  # the target's rows searched (a sample: gathered once)
    for size in sizes:
        t = time.perf_counter()
        p = T[map_from_C(C, Phi_x, Phi_y_T, rows=S, method=dense_nn, anchors=anchors, rows_y=T)]
        p[at] = lm_y
        C_yx = Phi_x[S, :size].T @ (w_S[:, None] * Phi_y[p, :size])  # Phi_y[p] ~ Phi_x C_yx
        C = C_yx.T
        dense = None
        if size == sizes[-1]:
            dense = map_from_C(C, Phi_x, Phi_y, method=dense_nn, anchors=anchors)
        yield ZoomOutStep(size, k, C, time.perf_counter() - t, dense)


def zoomout(*args, **kwargs) -> np.ndarray:
    """Consume :func:`zoomout_iter`; returns the dense map ``p2p_xy``."""
    last = None
    for last in zoomout_iter(*args, **kwargs):
        pass
    return last.p2p_xy
