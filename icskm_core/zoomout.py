"""ZoomOut (Melzi et al., SIGGRAPH Asia 2019) on a sample: a second reading of a landmark start.

From a small functional map ``C0`` (k0, k0), ZoomOut alternates two steps
while k grows by ``step`` up to ``k``:

    p2p(x)  = argmin_y || Phi_x[x] - Phi_y[y] C_yx^T ||   (the map of the current C)
    C_yx    = Phi_x^T M_x Phi_y[p2p]                      (the C of the current map, one size larger)

with no regulariser and no kernel weights: the map is whatever the spectral
embedding, grown one band at a time, keeps.  Here both steps run on a fixed
area-weighted sample of source vertices (the projection a mass-weighted
Monte-Carlo sum) searched among a fixed sample of target vertices, with the
landmarks in the sample, in every search (their features) and pinned: each
step costs one nearest-neighbour search of ``samples`` points, and the dense
map is searched once at the end.

Why it is here: on SCAPE mesh001 -> mesh002 from 5 landmarks an arm comes
out turned about its own axis from ICSKM's iterations, from the landmarks'
start and from a right map alike (96.3 % within 0.05), where ZoomOut from
the same start, refined, keeps it (99.5).  On non-isometric cats it does
worse than ICSKM (cat0 -> cat6 from 10 landmarks: 81.0 against 93.4): it is
a candidate beside the runs, kept only when at least as confident and as
descriptive (:meth:`icskm_core.pipeline._Matcher._zoomout_kept`).  The
figures are in ``BENCHMARKS.md``.  pyFM has a ZoomOut too, but it is a
benchmark peer here (its own meshes and spectra), and the loop is a few
lines once the landmarks must join every search.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Iterator

import numpy as np

from .icskm import map_from_C

__all__ = ["ZoomOutStep", "zoomout_iter", "zoomout", "SAMPLES", "STEP"]

#: source and target vertices the steps run on (SCAPE mesh001 -> mesh002, 5 landmarks, before the refinement:
#: 2000 kept the arm turned, 95.9 % within 0.05; 5000: 99.7 %; ad hoc, the one pair tried)
SAMPLES = 5000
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
                 dense_nn: str = "ivf") -> Iterator[ZoomOutStep]:
    """ZoomOut from ``C0`` (k0, k0; the convention of :func:`~icskm_core.icskm.map_from_C`) to ``k``,
    one :class:`ZoomOutStep` per size; the last carries ``p2p_xy`` (n_x,), searched on every vertex."""
    k = min(k or Phi_x.shape[1], Phi_x.shape[1], Phi_y.shape[1])
    k0 = min(len(C0), k)
    rng = np.random.default_rng(seed)
    n_x, n_y = len(Phi_x), len(Phi_y)
    mass = np.asarray(mass_x, float)
    w = np.where(np.isfinite(mass) & (mass > 0), mass, 0.0)
    lm_x = lm_y = np.zeros(0, np.int64)
    if anchors is not None:
        lm_x, lm_y = anchors.pairs[:, 0], anchors.pairs[:, 1]
    S = np.unique(np.concatenate([lm_x, rng.choice(n_x, min(samples, np.count_nonzero(w)), replace=False, p=w / w.sum())]))
    T = np.unique(np.concatenate([lm_y, rng.choice(n_y, min(samples, n_y), replace=False)]))
    w_S = w[S] * (w.sum() / w[S].sum())  # a Monte-Carlo estimate of the projection onto the source basis
    at = np.searchsorted(S, lm_x)  # the landmarks' rows in the sample
    C = np.asarray(C0)[:k0, :k0]
    sizes = list(range(k0, k + 1, step))
    if sizes[-1] != k:
        sizes.append(k)
    for size in sizes:
        t = time.perf_counter()
        p = T[map_from_C(C, Phi_x, Phi_y[T], rows=S, anchors=anchors, rows_y=T)]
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
