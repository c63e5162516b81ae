"""Iterative Closest Spectral Kernel Maps (Algorithm 1 of the paper).

The algorithm on arrays (:func:`kernel_weights`, :func:`solve_C`,
:func:`iterate`) first, the one-call :func:`run` beside it.  Conventions:

- ``Phi_x`` (n_x, k), ``Phi_y`` (n_y, k): M-orthonormal eigenfunctions of the
  unit-area shapes, ``evals_x``, ``evals_y`` (k,).
- ``C`` (k, k) maps Y-coefficients to X-coefficients as row vectors:
  ``Phi_x[x] ~ Phi_y[p2p_xy[x]] @ C`` (the paper's ``A = B C``).
- ``p2p_xy`` (n_x,) indices into Y; ``p2p_yx`` (n_y,) indices into X.

The reduction (``docs/algorithm.md``, section 2): the m^2 constraint rows are never
built; with normalised kernels ``kX`` on the sample and ``kY`` on its
images, ``B^T B = Q^T diag(w) Q`` and ``B^T A = Q^T diag(u) P`` where
``w_s = sum_s' kY(s, s')^2`` and ``u_s = sum_s' kY(s, s') kX(s, s')``.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Iterator

import numpy as np

from .kernels import Kernel, parse_kernel
from .nn import nearest, nearest_both, nearest_ivf

log = logging.getLogger(__name__)

SAMPLING = ("uniform", "area")  # how an iteration draws its sample: Options.sampling

__all__ = ["SAMPLING", "Options", "IterationState", "Result", "kernel_weights", "penalty", "solve_C", "iterate", "run", "map_from_C"]


@dataclass(frozen=True)
class Options:
    """Parameters of a run; the defaults are the paper's.

    Attributes
    ----------
    k : int
        Eigenfunctions used (paper: 200).
    iters : int
        Iterations L (paper: 45).
    samples : int
        Source points drawn anew each iteration, m (paper: 2000).
    beta : float
        Weight of the off-diagonal penalty (paper: 0.1).
    kernel : Kernel or str
        ``"gps"`` (paper) or ``"heat:T"``.
    method : {"icskm", "icp"}
        ``"icp"`` is the functional-map ICP refinement (the t -> 0 limit).
    k_start : int or None
        Coarse-to-fine schedule: grow k linearly from ``k_start`` to ``k``
        over the iterations.  ``None`` keeps k fixed (the paper).
    keep_landmarks : bool
        Landmark pairs join every sample (they are trusted).
    orientation_filter : bool
        Drop sample pairs whose triangle flips orientation under the map.
    bidirectional : bool
        Half of each sample is drawn on the target and paired with its
        nearest source point under the current C, so that the constraints
        cover both shapes (the source half alone can collapse many-to-one).
    nn_points : int or None
        Between iterations, look for the sample's images among this many
        random target vertices only (drawn once) instead of all of them: the
        nearest-neighbour step is the cost of an iteration, and the pairs only
        need to be close, not exact.  The returned C and the dense maps use
        every vertex.  ``None``: always every vertex (the paper), searched
        like the dense maps (``dense_nn``).
    dense_nn : {"exact", "ivf"}
        How the dense maps (every vertex) search: exact blocked GEMM, or an
        inverted file (:func:`~icskm_core.nn.nearest_ivf`), about 5-10 times
        faster and equal to the exact answer at >= 99.9 % of vertices in
        ``benchmarks/nn_recall.py``.
    sampling : {"uniform", "area"}
        How each iteration draws its ``samples`` source points: uniformly
        over vertices (the paper), or with probability proportional to the
        vertex area, so that the sums over the sample estimate the paper's
        integrals over the surface however unevenly the mesh is sampled
        (TOSCA's cats: the vertex areas' coefficient of variation is 1.1).
        ``"area"`` needs ``mass_x`` in :func:`iterate`.
    landmark_weight : float
        Weight of the landmark features in every nearest-neighbour search
        (:mod:`icskm_core.anchors`), relative to sqrt(k); 0 turns them off
        (the landmarks are still pinned and kept in every sample).
    landmark_width : float
        Width ``s`` of the landmark features (sqrt(area) units).
    landmark_rule : {"fixed", "count"}
        ``s = landmark_width`` or ``landmark_width / sqrt(p)`` for ``p``
        landmarks (:mod:`icskm_core.anchors`).
    restarts : int
        Runs of the iterations with seeds ``seed``, ``seed + 1``, ...: from
        the initial map, then (automatic init) from its runner-up starts and
        from fresh automatic inits with those seeds (after a landmark start,
        fresh automatic inits, the landmarks kept in the samples; a given
        map starts every run); among the runs whose
        dense maps keep orientation, the one with the lowest
        :func:`~icskm_core.refine.pullback_residual` is kept (a mirror image
        can have the lower residual).
        The random probes and samples decide which local minimum a run ends
        in (a tail folded onto a leg in some runs, not in others); 1 = a
        single run (the paper).  Applied by
        :func:`~icskm_core.pipeline.match_iter`.
    init_rank : {"distortion", "isometry"}
        How the automatic init ranks its orientation-preserving candidates:
        by the kernel distortion of their short probe, or by the share of
        geodesic distances their maps keep
        (:func:`~icskm_core.init.automatic_start`).
    max_runs : int
        Adaptive effort: after the ``restarts`` runs, more runs (the same
        kinds of start) are made while the best run is unsure (after an
        automatic start: confidence below
        :data:`~icskm_core.confidence.UNSURE`; after a landmark start: below
        :data:`~icskm_core.confidence.LOW`), up to this many in all; 1 (or
        at most ``restarts``) = none.  Applied by
        :func:`~icskm_core.pipeline.match_iter`.
    landmark_zoomout : bool
        With a landmark start (``init="landmarks"``), ZoomOut from the
        run's map (:mod:`icskm_core.zoomout`; its first 30 x 30 functional
        map, :data:`~icskm_core.pipeline.ZOOMOUT_K0`), refined, is a
        candidate beside the run, kept unless the run is more confident by
        more than 0.04 (:data:`~icskm_core.pipeline.ZOOMOUT_MARGIN`).  Applied by
        :func:`~icskm_core.pipeline.match_iter`.
    landmark_auto : bool
        With a landmark start, the automatic start (its runner-ups
        dropped), the landmarks pinned and in every search as in any run,
        is a second run beside the landmarks' own start (so at least two
        runs whatever ``max_runs`` says); the runs' ranking keeps one (the
        more confident, ``pipeline.LANDMARK_RANK``) and ZoomOut, with
        ``landmark_zoomout``, starts from it.  Applied by
        :func:`~icskm_core.pipeline.match_iter`.
    landmark_fit : {"off", "landmarks", "wks"}
        With a landmark start and ``landmark_zoomout``, a third candidate
        (pyFM's pipeline with this engine's spectra and landmarks pinned): a
        30 x 30 functional map fitted to the landmarks' distance descriptors
        (``"landmarks"``) or to them and the WKS (``"wks"``), ZoomOut from it,
        refined; kept over the candidate kept before when its confidence is
        higher by :data:`~icskm_core.pipeline.FIT_MARGIN` (0.06) or more.
        ``"off"``: none; ``"wks"`` in every preset but ``paper``.  Applied by
        :func:`~icskm_core.pipeline.match_iter`.
    auto_zoomout : bool
        The same after an automatic start: ZoomOut from the kept run's map,
        refined, is a candidate beside it, kept by the same rule.  Applied by
        :func:`~icskm_core.pipeline.match_iter`.
    warm_zoomout : bool
        The same after a warm start with landmarks (a map given, the
        studio's loop): ZoomOut from the candidate kept (the run, or the map
        given, refined), refined, kept by the same rule.  Applied by
        :func:`~icskm_core.pipeline.match_iter`.
    other_way : bool
        After an automatic start whose map is below
        :data:`~icskm_core.confidence.OTHER_WAY`, the pair is matched the
        other way too (target to source, its own automatic start), and that
        map, read back as source to target, is kept when it disagrees and is
        more confident (:func:`~icskm_core.pipeline.other_way_wins`).  Applied
        by :func:`~icskm_core.pipeline.match_iter`.
    polish : int
        Iterations of the bijective refinement run on the final maps
        (:mod:`icskm_core.refine`, every vertex, both directions); 0 = none
        (the paper).  Applied by :func:`~icskm_core.pipeline.match_iter`.
    seed : int
        Seeds the sampling; runs are reproducible.
    """

    k: int = 200
    iters: int = 45
    samples: int = 2000
    beta: float = 0.1
    kernel: Kernel = field(default_factory=Kernel)
    method: str = "icskm"
    k_start: int | None = None
    keep_landmarks: bool = True
    orientation_filter: bool = False
    bidirectional: bool = False
    nn_points: int | None = None
    dense_nn: str = "exact"
    sampling: str = "uniform"
    landmark_weight: float = 1.0
    landmark_width: float = 0.05
    landmark_rule: str = "fixed"
    restarts: int = 1
    init_rank: str = "distortion"
    max_runs: int = 1
    landmark_zoomout: bool = False
    landmark_auto: bool = False
    landmark_fit: str = "off"
    auto_zoomout: bool = False
    warm_zoomout: bool = False
    other_way: bool = False
    polish: int = 0
    seed: int = 0

    def __post_init__(self):
        object.__setattr__(self, "kernel", parse_kernel(self.kernel))
        if self.method not in ("icskm", "icp"):
            raise ValueError(f"method must be 'icskm' or 'icp', got {self.method!r}")
        if self.dense_nn not in ("exact", "ivf"):
            raise ValueError(f"dense_nn must be 'exact' or 'ivf', got {self.dense_nn!r}")
        if self.init_rank not in ("distortion", "isometry"):
            raise ValueError(f"init_rank must be 'distortion' or 'isometry', got {self.init_rank!r}")
        if self.landmark_fit not in ("off", "landmarks", "wks"):
            raise ValueError(f"landmark_fit must be 'off', 'landmarks' or 'wks', got {self.landmark_fit!r}")
        if self.landmark_rule not in ("fixed", "count"):
            raise ValueError(f"landmark_rule must be 'fixed' or 'count', got {self.landmark_rule!r}")
        if self.sampling not in SAMPLING:
            raise ValueError(f"sampling must be one of {SAMPLING}, got {self.sampling!r}")
        if self.nn_points is not None and (not isinstance(self.nn_points, (int, np.integer)) or self.nn_points < 10):
            raise ValueError(f"nn_points must be None or an integer >= 10, got {self.nn_points!r}")
        for name, lo in (("k", 2), ("iters", 1), ("samples", 3), ("restarts", 1), ("max_runs", 1), ("polish", 0)):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or v < lo:
                raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
        if not (np.isfinite(self.beta) and self.beta >= 0):
            raise ValueError(f"beta must be a non-negative number, got {self.beta!r}")
        if not (np.isfinite(self.landmark_weight) and self.landmark_weight >= 0):
            raise ValueError(f"landmark_weight must be a non-negative number, got {self.landmark_weight!r}")
        if not (np.isfinite(self.landmark_width) and self.landmark_width > 0):
            raise ValueError(f"landmark_width must be a positive number, got {self.landmark_width!r}")
        if self.k_start is not None and not (1 <= self.k_start <= self.k):
            raise ValueError(f"k_start must be in [1, k={self.k}], got {self.k_start!r}")

    def with_k(self, k: int) -> "Options":
        """These options with ``k`` eigenfunctions; a coarse-to-fine schedule
        keeps its start, clamped to ``k`` (the one place this rule lives)."""
        return replace(self, k=k, k_start=None if self.k_start is None else min(self.k_start, k))

    def starting_at(self, k0: int) -> "Options":
        """These options with the coarse-to-fine schedule starting at no fewer
        than ``k0`` functions, so that a ``C_init`` of size ``k0`` keeps all its
        rows (the last signs of an initial pattern may tell left from right)."""
        if self.k_start is None or k0 <= self.k_start:
            return self
        return replace(self, k_start=min(k0, self.k))

    def k_at(self, it: int) -> int:
        """k used at iteration ``it`` (0-based)."""
        if self.k_start is None or self.iters == 1:
            return self.k
        frac = it / (self.iters - 1)
        return int(round(self.k_start + frac * (self.k - self.k_start)))

    def as_dict(self) -> dict:
        d = {f: getattr(self, f) for f in self.__dataclass_fields__}
        d["kernel"] = str(self.kernel)
        return d


# ---------------------------------------------------------------- one step, on arrays

def kernel_weights(P: np.ndarray, Q: np.ndarray, g_x: np.ndarray, g_y: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Per-sample weights of the reduced normal equations.

    Parameters
    ----------
    P : (m, k) ndarray
        ``Phi_x`` at the sample.
    Q : (m, k) ndarray
        ``Phi_y`` at the sample's images.
    g_x, g_y : (k,) ndarray
        Spectral filters of the kernel on X and Y.

    Returns
    -------
    w : (m,) ndarray
        ``sum_s' kY(s, s')^2``: the diagonal of B^T B in sample space.
    u : (m,) ndarray
        ``sum_s' kY(s, s') kX(s, s')``.
    distortion : float
        Mean squared normalised-kernel discrepancy (the paper's Eq. 2 on the sample).
    """
    # low-rank form, O(m k^2): with P' = P diag(g_x), K_X = P' P^T and
    # kX(s, .) = K_X(s, .) / |K_X(s, s)|, so sum_s' kY kX = Q'_s (Q^T P) P'_s / (dY_s dX_s)
    Pg, Qg = P * g_x, Q * g_y
    d_x = np.abs(np.einsum("ij,ij->i", Pg, P))
    d_y = np.abs(np.einsum("ij,ij->i", Qg, Q))
    d_x[d_x == 0] = 1.0
    d_y[d_y == 0] = 1.0
    w = np.einsum("ij,ij->i", Qg @ (Q.T @ Q), Qg) / d_y**2
    u = np.einsum("ij,ij->i", Qg @ (Q.T @ P), Pg) / (d_y * d_x)
    s_x = np.einsum("ij,ij->i", Pg @ (P.T @ P), Pg) / d_x**2
    distortion = max(0.0, float(np.sum(s_x + w - 2.0 * u)) / len(P) ** 2)  # rounding can dip below 0
    return w, u, distortion


def penalty(evals_x: np.ndarray, evals_y: np.ndarray, U: np.ndarray) -> np.ndarray:
    """The paper's off-diagonal penalty ``W_ij^2 = |lt_i - l_j| / l_j * U_i``, (k, k).

    ``l_0 = 0`` would divide by zero: column 0 (the constant function on X)
    uses ``l_1`` in the denominator, so it is penalised like column 1 and
    ``W_00 = 0`` (both constants have eigenvalue 0).
    """
    lx = np.asarray(evals_x, float).copy()
    ly = np.asarray(evals_y, float)
    if len(lx) > 1:
        lx_den = lx.copy()
        lx_den[0] = lx[1] if lx[1] > 0 else 1.0
    else:
        lx_den = np.ones_like(lx)
    return np.abs(ly[:, None] - lx[None, :]) / lx_den[None, :] * U[:, None]


def solve_C(G: np.ndarray, H: np.ndarray, W2: np.ndarray, beta: float) -> np.ndarray:
    """Minimise ``||A - B C||^2 + beta ||W o C||^2`` column by column.

    Parameters
    ----------
    G : (k, k) ndarray
        ``B^T B``.
    H : (k, k) ndarray
        ``B^T A``.
    W2 : (k, k) ndarray
        Squared penalty ``W ** 2``.

    Returns
    -------
    C : (k, k) ndarray
        Column j solves ``(G + beta diag(W2[:, j])) c_j = H[:, j]`` (batched).
    """
    k = G.shape[0]
    A = np.broadcast_to(G, (k, k, k)).copy()  # A[j] is the system of column j
    idx = np.arange(k)
    A[:, idx, idx] += beta * W2.T
    # a tiny ridge keeps columns solvable when the sample spans fewer than k directions
    A[:, idx, idx] += 1e-12 * max(1.0, float(np.trace(G)) / k)
    return np.linalg.solve(A, H.T[:, :, None])[:, :, 0].T


def map_from_C(C: np.ndarray, Phi_x: np.ndarray, Phi_y: np.ndarray, rows: np.ndarray | None = None, *,
               method: str = "exact", anchors=None, rows_y: np.ndarray | None = None) -> np.ndarray:
    """``argmin_y ||Phi_x[x] - Phi_y[y] @ C||`` for ``x`` in ``rows`` (default all).

    ``Phi_y`` may hold a subset of the target's rows (``rows_y``, their
    vertex numbers; the result then indexes that subset).  With ``anchors``
    (:class:`~icskm_core.anchors.Anchors`) the landmark features join the
    search, and (on the whole target) every landmark maps to its partner.
    """
    k = C.shape[0]
    Z = Phi_y[:, :k] @ C  # (n_y, k)
    Q = Phi_x[:, :k] if rows is None else Phi_x[rows, :k]
    if anchors is not None:
        Q, Z = anchors.augment(Q, Z, k, rows_x=rows, rows_y=rows_y)
    p2p = nearest_ivf(Q, Z) if method == "ivf" else nearest(Q, Z)
    return anchors.pin_xy(p2p, rows) if anchors is not None and rows_y is None else p2p


def _embedded(C: np.ndarray, Phi_x: np.ndarray, Phi_y: np.ndarray, anchors) -> tuple[np.ndarray, np.ndarray]:
    """The two sides of a dense search under ``C``: ``Phi_x`` and ``Phi_y @ C`` (with the landmark features)."""
    k = C.shape[0]
    X, Z = Phi_x[:, :k], Phi_y[:, :k] @ C
    return anchors.augment(X, Z, k) if anchors is not None else (X, Z)


def maps_from_C(C: np.ndarray, Phi_x: np.ndarray, Phi_y: np.ndarray, *, method: str = "exact",
                anchors=None) -> tuple[np.ndarray, np.ndarray]:
    """Both maps from one C: ``p2p_xy`` (n_x,) and ``p2p_yx`` (n_y,); with
    ``anchors``, searched with the landmark features and pinned at the landmarks."""
    X, Z = _embedded(C, Phi_x, Phi_y, anchors)
    if method == "ivf":
        maps = nearest_ivf(X, Z), nearest_ivf(Z, X)
    else:
        maps = nearest_both(X, Z)
    return anchors.pin(*maps) if anchors is not None else maps


def map_yx_from_C(C: np.ndarray, Phi_x: np.ndarray, Phi_y: np.ndarray, *, anchors=None) -> np.ndarray:
    """``p2p_yx`` alone, searched as :func:`maps_from_C` searches it with ``method="ivf"``."""
    X, Z = _embedded(C, Phi_x, Phi_y, anchors)
    p2p = nearest_ivf(Z, X)
    return anchors.pin_yx(p2p) if anchors is not None else p2p


# ---------------------------------------------------------------- orientation

def orientation_ok(V_y: np.ndarray, N_y: np.ndarray, tri_images: np.ndarray) -> np.ndarray:
    """Whether triangles keep their orientation under a map.

    Parameters
    ----------
    V_y : (n_y, 3) target positions
    N_y : (n_y, 3) target vertex normals
    tri_images : (t, 3) int
        Images of the three corners of each source triangle (in source order).

    Returns
    -------
    (t,) bool
        True where the image triangle is oriented like the target surface
        (or is degenerate: no evidence of a flip).
    """
    a, b, c = V_y[tri_images[:, 0]], V_y[tri_images[:, 1]], V_y[tri_images[:, 2]]
    n = N_y[tri_images[:, 0]] + N_y[tri_images[:, 1]] + N_y[tri_images[:, 2]]
    s = np.einsum("ij,ij->i", np.cross(b - a, c - a), n)
    return s >= 0


# ---------------------------------------------------------------- the iteration

@dataclass(frozen=True, eq=False)
class IterationState:
    """What one iteration produced (immutable).

    Attributes
    ----------
    iteration : int
        1-based.
    n_iterations : int
    k : int
        Eigenfunctions used in this iteration.
    C : (k, k) ndarray (read-only)
    distortion : float
        Mean squared normalised-kernel discrepancy on the sample (Eq. 2).
    n_pairs : int
        Sample pairs that entered the solve (after the orientation filter).
    timings : dict
        Seconds spent per phase in this iteration.
    elapsed : float
        Seconds since the run started.
    """

    iteration: int
    n_iterations: int
    k: int
    C: np.ndarray
    distortion: float
    n_pairs: int
    timings: dict
    elapsed: float
    _problem: "Problem" = field(repr=False)

    @property
    def is_last(self) -> bool:
        return self.iteration == self.n_iterations

    @cached_property
    def p2p_xy(self) -> np.ndarray:
        """Dense map X -> Y from this iteration's C, (n_x,), computed on first use."""
        pr = self._problem
        p = map_from_C(self.C, pr.Phi_x, pr.Phi_y, method=pr.dense_nn, anchors=pr.anchors)
        p.setflags(write=False)
        return p

    def maps(self) -> tuple[np.ndarray, np.ndarray]:
        """``(p2p_xy, p2p_yx)`` from this iteration's C (one pass; with the inverted file, a ``p2p_xy``
        already computed is reused: its search is the one :func:`maps_from_C` would make)."""
        pr = self._problem
        if pr.dense_nn == "ivf" and "p2p_xy" in self.__dict__:
            return self.p2p_xy.copy(), map_yx_from_C(self.C, pr.Phi_x, pr.Phi_y, anchors=pr.anchors)
        return maps_from_C(self.C, pr.Phi_x, pr.Phi_y, method=pr.dense_nn, anchors=pr.anchors)


@dataclass(frozen=True)
class Problem:
    """The arrays a run works on (see the module docstring for conventions)."""

    Phi_x: np.ndarray
    Phi_y: np.ndarray
    evals_x: np.ndarray
    evals_y: np.ndarray
    F_x: np.ndarray | None = None
    V_y: np.ndarray | None = None
    N_y: np.ndarray | None = None
    dense_nn: str = "exact"
    anchors: object = None  # icskm_core.anchors.Anchors, or None


def iterate(
    Phi_x: np.ndarray,
    Phi_y: np.ndarray,
    evals_x: np.ndarray,
    evals_y: np.ndarray,
    p2p_init: np.ndarray | None,
    options: Options = Options(),
    *,
    C_init: np.ndarray | None = None,
    landmarks: np.ndarray | None = None,
    F_x: np.ndarray | None = None,
    V_y: np.ndarray | None = None,
    N_y: np.ndarray | None = None,
    mass_x: np.ndarray | None = None,
    anchors=None,
) -> Iterator[IterationState]:
    """Run ICSKM, yielding one :class:`IterationState` per iteration (each yield is a cancellation
    point: stop iterating to cancel).

    ``Phi_x`` (n_x, K), ``Phi_y`` (n_y, K): eigenfunctions, ``K >= options.k``; ``evals_x``, ``evals_y`` (K,).
    Start from ``p2p_init`` (n_x,) X -> Y, or from ``C_init`` (k0, k0) with ``p2p_init=None`` (only the
    first sample's images are computed from it, not a dense map).  ``landmarks`` (p, 2): trusted pairs
    (source vertex, target vertex).  ``F_x`` (source faces) with ``V_y``, ``N_y`` (target positions and
    vertex normals): needed by the orientation filter.  ``mass_x`` (n_x,): source vertex areas, needed by
    ``options.sampling == "area"``.  ``anchors``: the landmarks' features
    (:func:`~icskm_core.anchors.landmark_anchors`): every search of the sample's images and of the dense
    maps compares them beside the spectral embedding, and the dense maps are pinned at the landmarks.
    """
    o = options
    n_x = Phi_x.shape[0]
    p2p_init = _check_iterate_inputs(Phi_x, Phi_y, p2p_init, C_init, o, F_x, V_y, N_y)
    lm = np.zeros((0, 2), np.int64) if landmarks is None else np.asarray(landmarks, np.int64).reshape(-1, 2)
    if anchors is not None and (anchors.weight, anchors.width, anchors.rule) != (o.landmark_weight, o.landmark_width,
                                                                                 o.landmark_rule):
        anchors = replace(anchors, weight=o.landmark_weight, width=o.landmark_width, rule=o.landmark_rule)
    problem = Problem(Phi_x, Phi_y, evals_x, evals_y, F_x, V_y, N_y, o.dense_nn, anchors)
    samples = _Sampler(Phi_x, Phi_y, o, lm, F_x, mass_x, anchors if anchors is not None and o.landmark_weight > 0 else None)
    t_start = time.perf_counter()

    S = samples.draw()
    if p2p_init is None:
        # a sparse stand-in for the dense initial map: images of the first sample only
        need = samples.needed(S)
        p2p_init = np.zeros(n_x, np.int64)
        p2p_init[need] = map_from_C(np.asarray(C_init), Phi_x, Phi_y, rows=need, anchors=samples.anchors)
    Y_S, T, X_T, tri_img = samples.first_images(S, p2p_init)

    for it in range(o.iters):
        t0 = time.perf_counter()
        k = o.k_at(it)
        keep = samples.kept(tri_img, len(S), k, V_y, N_y)
        src_idx, tgt_idx = S[keep], Y_S[keep]
        if T is not None:
            src_idx = np.concatenate([src_idx, X_T])
            tgt_idx = np.concatenate([tgt_idx, T])
        t1 = time.perf_counter()
        C, dist = fit_C(Phi_x[src_idx, :k], Phi_y[tgt_idx, :k], evals_x[:k], evals_y[:k], o)
        t2 = time.perf_counter()
        if it < o.iters - 1:
            S = samples.draw()
            Y_S, tri_img = samples.images(C, S)
            if o.bidirectional:
                T, X_T = samples.target_half(C, k)
        t3 = time.perf_counter()
        C.setflags(write=False)
        yield IterationState(
            iteration=it + 1,
            n_iterations=o.iters,
            k=k,
            C=C,
            distortion=dist,
            n_pairs=int(keep.sum()),
            timings={"kernels": t2 - t1, "nearest": t3 - t2, "total": t3 - t0},
            elapsed=t3 - t_start,
            _problem=problem,
        )


def _check_iterate_inputs(Phi_x, Phi_y, p2p_init, C_init, o, F_x, V_y, N_y):
    """:func:`iterate`'s arguments checked; the initial map as int64 (or None)."""
    n_x = Phi_x.shape[0]
    kmax = min(o.k, Phi_x.shape[1], Phi_y.shape[1])
    if kmax < o.k:
        raise ValueError(f"options.k={o.k} but the spectra hold only {kmax} eigenfunctions")
    if (p2p_init is None) == (C_init is None):
        raise ValueError("give exactly one of p2p_init and C_init")
    if p2p_init is not None:
        p2p_init = np.asarray(p2p_init, np.int64)
        if p2p_init.shape != (n_x,):
            raise ValueError(f"p2p_init must be ({n_x},), got {p2p_init.shape}")
    if o.bidirectional and p2p_init is None:
        raise ValueError("bidirectional sampling needs p2p_init")
    if o.orientation_filter and (F_x is None or V_y is None or N_y is None):
        raise ValueError("the orientation filter needs F_x, V_y and N_y")
    return p2p_init


def fit_C(P: np.ndarray, Q: np.ndarray, evals_x: np.ndarray, evals_y: np.ndarray, o: Options) -> tuple[np.ndarray, float]:
    """One solve of Algorithm 1: the ``C`` (k, k) that best carries the kernels of the sample's images
    (rows ``Q`` of Phi_y) to those of the sample (rows ``P`` of Phi_x), and the kernel distortion."""
    g_x, g_y = o.kernel.filter(evals_x), o.kernel.filter(evals_y)
    w, u, dist = kernel_weights(P, Q, g_x, g_y)
    if o.method == "icp":
        w = np.ones_like(w)
        u = np.ones_like(u)
    G = Q.T @ (Q * w[:, None])  # (k, k) = B^T B
    H = Q.T @ (P * u[:, None])  # (k, k) = B^T A
    W2 = penalty(evals_x, evals_y, np.diag(G).copy())
    return solve_C(G, H, W2, o.beta), dist


class _Sampler:
    """The samples of :func:`iterate` and their images: drawn anew each iteration (uniformly or by
    area, the landmarks always first), searched among ``nn_points`` target vertices, their triangles'
    images for the orientation filter, and the target half of a bidirectional sample.  One random
    generator, drawn from in a fixed order, so that a seed gives the same run."""

    def __init__(self, Phi_x, Phi_y, o: Options, lm: np.ndarray, F_x, mass_x, anchors):
        self.Phi_x, self.Phi_y, self.o, self.lm, self.F_x, self.anchors = Phi_x, Phi_y, o, lm, F_x, anchors
        self.n_x, self.n_y = Phi_x.shape[0], Phi_y.shape[0]
        self.rng = np.random.default_rng(o.seed)
        self.m = min(o.samples, self.n_x)
        self.face_of = None
        if o.orientation_filter:  # vertex -> one incident face; unreferenced vertices get face 0: harmless
            self.face_of = np.zeros(self.n_x, np.int64)
            for c in (2, 1, 0):
                self.face_of[F_x[:, c]] = np.arange(len(F_x))
        self.p_draw = None
        if o.sampling == "area":
            if mass_x is None or np.shape(mass_x) != (self.n_x,):
                raise ValueError(f"sampling='area' needs mass_x of shape ({self.n_x},)")
            w = np.asarray(mass_x, float)
            w = np.where(np.isfinite(w) & (w > 0), w, 0.0)  # unreferenced vertices have no area: never drawn
            if w.sum() > 0:
                self.p_draw = w / w.sum()
                self.m = min(self.m, int(np.count_nonzero(w)))
        self.nn_ids, self.Phi_y_nn = None, Phi_y
        if o.nn_points is not None and o.nn_points < self.n_y:
            self.nn_ids = np.sort(self.rng.choice(self.n_y, size=o.nn_points, replace=False))
            self.Phi_y_nn = Phi_y[self.nn_ids]

    @property
    def pinned(self) -> bool:
        return self.o.keep_landmarks and len(self.lm) > 0

    def draw(self) -> np.ndarray:
        S = self.rng.choice(self.n_x, size=self.m, replace=False, p=self.p_draw)
        if self.pinned:
            S = np.setdiff1d(S, self.lm[:, 0], assume_unique=False)
            S = np.concatenate([self.lm[:, 0], S])
        return S

    def needed(self, S: np.ndarray) -> np.ndarray:
        """The source vertices whose images an iteration needs: the sample, and its triangles' corners."""
        if not self.o.orientation_filter:
            return S
        return np.unique(np.concatenate([S, self.F_x[self.face_of[S]].ravel()]))

    def first_images(self, S, p2p_init):
        """``(Y_S, T, X_T, tri_img)`` of the first iteration, from the initial map."""
        Y_S = p2p_init[S].copy()
        T = X_T = None
        if self.o.bidirectional:  # preimages of target samples from the initial map
            T = self.rng.choice(self.n_y, size=min(self.m // 2, self.n_y), replace=False)
            inv = np.full(self.n_y, -1, np.int64)
            inv[p2p_init] = np.arange(self.n_x)
            have = inv[T] >= 0
            T, X_T = T[have], inv[T[have]]
        if self.pinned:
            Y_S[: len(self.lm)] = self.lm[:, 1]
        tri_img = p2p_init[self.F_x[self.face_of[S]]] if self.o.orientation_filter else None
        return Y_S, T, X_T, tri_img

    def kept(self, tri_img, n: int, k: int, V_y, N_y) -> np.ndarray:
        """The sample pairs the orientation filter keeps (all without it)."""
        keep = np.ones(n, bool)
        if tri_img is not None:
            keep = orientation_ok(V_y, N_y, tri_img)
            if self.pinned:
                keep[: len(self.lm)] = True
            if keep.sum() < max(3, k // 4):  # nearly everything flipped: the filter is no evidence
                keep[:] = True
        return keep

    def images(self, C: np.ndarray, S: np.ndarray):
        """``(Y_S, tri_img)``: the sample's images under ``C`` (and its triangles', for the filter)."""
        need = self.needed(S)
        # with nn_points None the search is the dense maps' (the init's careful probe: an inverted file over every
        # target vertex, so that a triangle's corners land as finely as the mesh, which the orientation filter needs)
        img = map_from_C(C, self.Phi_x, self.Phi_y_nn, rows=need, anchors=self.anchors,
                         method=self.o.dense_nn if self.o.nn_points is None else "exact",
                         rows_y=self.nn_ids if self.nn_ids is not None else np.arange(self.n_y))
        if self.nn_ids is not None:
            img = self.nn_ids[img]
        lookup = np.empty(self.n_x, np.int64)
        lookup[need] = img
        Y_S = lookup[S]
        if self.pinned:
            Y_S[: len(self.lm)] = self.lm[:, 1]
        return Y_S, (lookup[self.F_x[self.face_of[S]]] if self.o.orientation_filter else None)

    def target_half(self, C: np.ndarray, k: int):
        """``(T, X_T)``: target samples and their nearest source points under ``C`` (bidirectional)."""
        T = self.rng.choice(self.n_y, size=min(self.m // 2, self.n_y), replace=False)
        q_T, p_X = self.Phi_y[T, :k] @ C, self.Phi_x[:, :k]
        if self.anchors is not None:
            p_X, q_T = self.anchors.augment(p_X, q_T, k, rows_y=T)
        return T, nearest(q_T, p_X)


@dataclass(frozen=True)
class Result:
    """Outcome of :func:`run`.

    Attributes
    ----------
    p2p_xy : (n_x,) int64 ndarray
    p2p_yx : (n_y,) int64 ndarray
    C : (k, k) ndarray
    history : list of dict
        Per iteration: k, distortion, n_pairs, timings.
    timings : dict
        Seconds per phase of the whole run.
    """

    p2p_xy: np.ndarray
    p2p_yx: np.ndarray
    C: np.ndarray
    history: list
    timings: dict


def run(*args, **kwargs) -> Result:
    """Consume :func:`iterate` and compute both dense maps from the final C.

    Takes the same arguments as :func:`iterate`.
    """
    history = []
    state = None
    t0 = time.perf_counter()
    for state in iterate(*args, **kwargs):
        history.append({"iteration": state.iteration, "k": state.k, "distortion": state.distortion,
                        "n_pairs": state.n_pairs, "seconds": state.timings["total"]})
    t1 = time.perf_counter()
    p2p_xy, p2p_yx = state.maps()
    t2 = time.perf_counter()
    return Result(p2p_xy, p2p_yx, np.array(state.C), history, {"iterations": t1 - t0, "final_map": t2 - t1})
