"""Intrinsic reflective symmetry: an orientation-reversing self-map.

A left/right intrinsic symmetry is a map X -> X that preserves the kernel
and reverses orientation.  In the eigenbasis it is nearly diagonal with
+-1 entries: symmetric eigenfunctions keep their sign, antisymmetric ones
flip, and an antisymmetric function's value distribution is its own mirror
image, which is how the candidates are found.  Each candidate sign pattern
(never the identity) gets a short ICP probe; the orientation-reversing
probe with the lowest kernel distortion is refined by ICSKM on (X, X).

The distance ``d(x, phi(x))`` is ~0 on the symmetry axis.  It is computed
with the heat method at evenly spread samples, and densely as twice the
geodesic distance to the axis (the midpoint of the geodesic from x to its
mirror image lies on the axis), which costs one multi-source solve.
"""

from __future__ import annotations

import itertools
import logging
import time
from dataclasses import dataclass
from typing import Iterator, Union

import numpy as np

from .icskm import IterationState, Options, iterate, map_from_C
from .orientation import OrientationProbe, quantile_distance
from .refine import bijective_refine_iter
from .spectrum import Spectrum, compute_spectrum

log = logging.getLogger(__name__)

__all__ = ["SymmetryResult", "symmetry_iter", "symmetry_map", "antisymmetric_candidates", "coarse_symmetry",
           "SYMMETRY_OPTIONS"]

#: ICSKM settings of the refinement (a self-map needs fewer functions and iterations than a pair)
SYMMETRY_OPTIONS = Options(k=100, iters=30, samples=2000, beta=1.0, k_start=10, nn_points=4000, dense_nn="ivf")


def antisymmetric_candidates(spec: Spectrum, k0: int = 8, *, tol: float = 0.15, max_free: int = 4) -> list[np.ndarray]:
    """Diagonal sign patterns (k0 + 1,) for a self-map, the identity excluded.

    Eigenfunction i may flip when the quantile function of ``-phi_i`` is
    within ``tol`` (relative to its spread) of that of ``phi_i``.
    """
    q = np.linspace(0.01, 0.99, 99)
    scores = []
    for i in range(1, k0 + 1):
        f = spec.evecs[:, i]
        spread = float(np.ptp(f)) or 1.0
        scores.append(quantile_distance(f, spec.mass, -f, spec.mass, q) / spread)
    free = [i + 1 for i in np.argsort(scores)[:max_free] if scores[i] < tol]
    if not free:  # nothing looks antisymmetric: try the most likely few anyway
        free = [int(i) + 1 for i in np.argsort(scores)[:3]]
    out = []
    for signs in itertools.product((1.0, -1.0), repeat=len(free)):
        if all(s > 0 for s in signs):
            continue  # the identity is never an answer
        d = np.ones(k0 + 1)
        d[free] = signs
        out.append(d)
    log.debug("symmetry: antisymmetry scores %s, free %s, %d candidates", np.round(scores, 3), free, len(out))
    return out


def coarse_symmetry(mesh, spec: Spectrum, *, k0: int = 8, seed: int = 0, points: int = 4000) -> np.ndarray | None:
    """A quick functional map (20 x 20 at most) of the intrinsic reflective symmetry, or None.

    Only the sign patterns of :func:`antisymmetric_candidates` get a short ICP probe (the screening of
    :func:`symmetry_iter`, without its refinement): the orientation-reversing one that moves the shape
    (not the identity) with the lowest kernel distortion.  Cheap enough (a second or two) to turn a
    pair's mirror-image candidates around (:func:`~icskm_core.init.automatic_start`).
    """
    k = min(20, spec.k)
    k0 = min(k0, k - 1)
    rng = np.random.default_rng(seed)
    T = np.sort(rng.choice(mesh.n_vertices, size=min(points, mesh.n_vertices), replace=False))
    probe = OrientationProbe(mesh, n_centres=100, per_centre=16, seed=seed)
    opts = Options(k=k, iters=6, samples=500, k_start=k0 + 1, beta=0.1, method="icp", seed=seed)
    best = None
    for d in antisymmetric_candidates(spec, k0):
        last, o, moved = _self_probe(mesh, spec, T, probe, opts, np.diag(d))
        if o <= -0.5 and moved > 0.5 and (best is None or last.distortion < best[0]):
            best = (last.distortion, np.array(last.C))
    return None if best is None else best[1]


@dataclass(frozen=True)
class SymmetryResult:
    """Outcome of :func:`symmetry_map`.

    Attributes
    ----------
    p2p : (n,) int64 ndarray
        The self-map ``phi``.
    distance : (n,) float64 ndarray
        ``d(x, phi(x)) / sqrt(area)`` per vertex (twice the geodesic
        distance to the axis).
    axis : (a,) int64 ndarray
        Vertices on the symmetry axis.
    sample_points, sample_distance : (s,) ndarrays
        Heat-method ``d(x, phi(x)) / sqrt(area)`` at evenly spread samples.
    C : (k, k) ndarray
    orientation : float
        Orientation score of the map (-1: reversing everywhere).
    info : dict
        Candidates, timings.
    """

    p2p: np.ndarray
    distance: np.ndarray
    axis: np.ndarray
    sample_points: np.ndarray
    sample_distance: np.ndarray
    C: np.ndarray
    orientation: float
    info: dict


@dataclass(frozen=True)
class SymmetryPhase:
    """A step of :func:`symmetry_iter` other than an iteration."""

    name: str
    detail: str
    seconds: float


Event = Union[SymmetryPhase, IterationState, SymmetryResult]


def symmetry_iter(mesh, options: Options = SYMMETRY_OPTIONS, *, spectrum: Spectrum | None = None, cache: bool = True,
                  k0: int = 8, n_samples: int = 64, axis_tol: float = 0.02, seed: int = 0,
                  max_tries: int = 3, probe_points: int = 12000) -> Iterator[Event]:
    """Compute the self-map step by step; the last event is a :class:`SymmetryResult`.

    Yields :class:`SymmetryPhase` (spectrum, candidates), one
    :class:`~icskm_core.icskm.IterationState` per refinement iteration, and
    finally the :class:`SymmetryResult`.
    """
    t0 = time.perf_counter()
    timings = {}
    if spectrum is None:
        spectrum = compute_spectrum(mesh, options.k, cache=cache)
        timings["spectrum"] = time.perf_counter() - t0
        yield SymmetryPhase("spectrum", f"{mesh.n_vertices} vertices{', cached' if spectrum.from_cache else ''}", timings["spectrum"])
    k = min(options.k, spectrum.k)
    if k < options.k:
        options = options.with_k(k)
    Phi, lam = spectrum.evecs, spectrum.evals

    t = time.perf_counter()
    k0 = min(k0, k - 1)
    probe = OrientationProbe(mesh, seed=seed)
    cands, order, n_screened, T_probe = _candidates(mesh, spectrum, k, k0, probe, seed, probe_points)
    timings["candidates"] = time.perf_counter() - t
    yield SymmetryPhase("candidates", f"{n_screened} sign patterns screened, {len(cands)} probed", timings["candidates"])

    # the identity attracts a self-map: a refinement that drifts there is dropped for the next candidate
    t = time.perf_counter()
    tried = []
    for best in order[:max_tries]:
        state = None
        for state in iterate(Phi, Phi, lam, lam, None, options, C_init=best["C"], mass_x=spectrum.mass):
            yield state
        o_, moved_ = _reverses(mesh, probe, T_probe[map_from_C(np.asarray(state.C), Phi, Phi[T_probe], rows=probe.rows)])
        tried.append((o_, moved_, state, best))
        if o_ <= -0.5 and moved_ > 0.5:
            break
        log.info("symmetry: refinement from %s ended at orientation %.2f (moved %.2f): next candidate",
                 best["signs"].astype(int).tolist(), o_, moved_)
    o_, moved_, state, best = min(tried, key=lambda r: (not (r[0] <= -0.5 and r[1] > 0.5), r[0]))
    timings["refine"] = time.perf_counter() - t

    t = time.perf_counter()
    C = np.array(state.C)
    if options.polish:
        p2p, p2p_back = state.maps()
        for r in bijective_refine_iter(Phi, Phi, spectrum.mass, spectrum.mass, p2p, p2p_back, k=state.k,
                                       iters=options.polish, search=options.dense_nn):
            p2p = r.p2p_xy
        timings["polish"] = time.perf_counter() - t
    else:
        p2p = map_from_C(C, Phi, Phi, method=options.dense_nn)
    orient = probe.score(mesh, p2p[probe.rows])
    axis, distance, pts, sample_d = _axis_and_distance(mesh, p2p, n_samples, axis_tol)
    timings["distance"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t0
    info = {
        "candidates": [{k_: (v.tolist() if isinstance(v, np.ndarray) else v) for k_, v in c.items() if k_ != "C"} for c in cands],
        "chosen": best["signs"].tolist(),
        "timings": timings,
        "parameters": options.as_dict(),
    }
    log.info("symmetry: %d candidates, orientation %.2f, %d axis vertices, %.1fs", len(cands), orient, len(axis), timings["total"])
    yield SymmetryResult(p2p, distance, axis, pts, sample_d, C, orient, info)


def _reverses(mesh, probe, image) -> tuple[float, float]:
    """(orientation score, share of probe vertices moved over 0.05 sqrt(area)) of a self-map's images."""
    V = np.asarray(mesh.V)
    moved = float(np.mean(np.linalg.norm(V[image] - V[probe.rows], axis=1) / np.sqrt(mesh.area) > 0.05))
    return probe.score(mesh, image), moved


def _self_probe(mesh, spec: Spectrum, T: np.ndarray, probe, opts: Options, C0: np.ndarray):
    """A short ICP run of a self-map from ``C0`` against the vertices ``T``: ``(its last state, orientation, moved)``
    (see :func:`_reverses`)."""
    Phi, lam = spec.evecs, spec.evals
    Phi_t = Phi[T]
    last = None
    for last in iterate(Phi, Phi_t, lam, lam, None, opts, C_init=C0):
        pass
    orientation, moved = _reverses(mesh, probe, T[map_from_C(last.C, Phi, Phi_t, rows=probe.rows)])
    return last, orientation, moved


def _candidates(mesh, spectrum, k, k0, probe, seed, probe_points):
    """Sign patterns of a self-map, screened then probed: ``(probed, their order, n screened, T_probe)``."""
    rng = np.random.default_rng(seed)
    T_screen = np.sort(rng.choice(mesh.n_vertices, size=min(4000, mesh.n_vertices), replace=False))
    # probes and orientation checks search a random subset of the vertices: they need the map's shape only
    T_probe = np.sort(rng.choice(mesh.n_vertices, size=min(probe_points, mesh.n_vertices), replace=False))
    screen_opts = Options(k=min(20, k), iters=6, samples=500, k_start=min(7, k), beta=0.1, method="icp", seed=seed)
    probe_opts = Options(k=min(30, k), iters=10, samples=1000, k_start=min(k0 + 1, 30), beta=0.1, method="icp", seed=seed)

    def try_C(C0, screen):
        last, orientation, moved = _self_probe(mesh, spectrum, T_screen if screen else T_probe, probe,
                                               screen_opts if screen else probe_opts, C0)
        return {"signs": np.diag(C0).copy(), "orientation": orientation, "distortion": last.distortion,
                "moved": moved, "C": last.C, "C0": C0}

    # screen every non-identity sign pattern of the first 6 functions cheaply, probe the best fully
    screened = [try_C(np.diag(np.r_[1.0, d, np.ones(k0 - 6)] if k0 > 6 else np.r_[1.0, d][: k0 + 1]), True)
                for d in itertools.product((1.0, -1.0), repeat=min(6, k0)) if min(d) < 0]
    ranked = sorted(screened, key=lambda c: (not (c["orientation"] < -0.2 and c["moved"] > 0.5), c["distortion"]))
    cands = [try_C(c["C0"], False) for c in ranked[:4]]
    cands += [try_C(np.diag(d), False) for d in antisymmetric_candidates(spectrum, k0)]
    # orientation-reversing and not (nearly) the identity first, then by distortion
    order = sorted(cands, key=lambda c: (not (c["orientation"] < -0.2 and c["moved"] > 0.5), not c["moved"] > 0.5,
                                         c["distortion"]))
    return cands, order, len(screened), T_probe


def _axis_and_distance(mesh, p2p, n_samples: int, axis_tol: float):
    """The symmetry axis (vertices whose image is nearly themselves), d(x, phi(x)) everywhere (twice the
    geodesic distance to the axis) and at ``n_samples`` farthest-point samples (heat method)."""
    from .geodesic import DistanceSolver, farthest_point_sampling

    scale = np.sqrt(mesh.area)
    solver = DistanceSolver(mesh.V, mesh.F)
    pts = farthest_point_sampling(mesh.V, n_samples)
    sample_d = solver.between(pts, p2p[pts]) / scale
    gap = np.linalg.norm(mesh.V - mesh.V[p2p], axis=1) / scale
    axis = np.flatnonzero(gap <= axis_tol)
    if len(axis) == 0:
        axis = np.argsort(gap)[: max(1, mesh.n_vertices // 200)]
    distance = 2.0 * np.maximum(solver.from_vertices(axis), 0.0) / scale
    distance[axis] = 0.0  # sources: the heat method smooths them slightly off zero
    return axis, distance, pts, np.maximum(sample_d, 0.0)


def symmetry_map(mesh, options: Options = SYMMETRY_OPTIONS, **kwargs) -> SymmetryResult:
    """Orientation-reversing self-map of ``mesh`` and its symmetry axis.

    Takes the arguments of :func:`symmetry_iter` and returns its final result.
    """
    ev = None
    for ev in symmetry_iter(mesh, options, **kwargs):
        pass
    return ev
