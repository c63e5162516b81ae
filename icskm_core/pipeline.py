"""Meshes in, maps out: the thin wrapper over the array algorithm.

:func:`match_iter` walks the whole data path (spectra, initial map,
iterations) as one generator, so the CLI's progress bar, the studio's worker
and the tests drive the same code and can cancel between any two steps.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace
from typing import Iterator, Union

import numpy as np

from . import init as _init
from .anchors import Anchors, inconsistent_landmarks, landmark_anchors
from .confidence import Confidence, IsometryProbe, map_agreement, map_confidence, with_agreement
from .icskm import IterationState, Options, iterate
from .orientation import CONFIDENT, OrientationProbe
from .refine import bijective_refine_iter, pullback_residual
from .spectrum import Spectrum, compute_spectra
from .validation import check_landmarks, check_map

log = logging.getLogger(__name__)

__all__ = ["Phase", "MatchResult", "match_iter", "match"]


@dataclass(frozen=True)
class Phase:
    """A step other than an ICSKM iteration, with its time.

    ``name`` is one of spectrum, anchors (payload: the landmarks'
    :class:`~icskm_core.anchors.Anchors` and their consistency check), init,
    restart (a run of the iterations
    begins), reinit (a restart's own automatic init), candidate (a run ended; payload: its score), select (payload:
    the kept run's last state and dense maps), maps, polish, confidence
    (payload: the final map's :class:`~icskm_core.confidence.Confidence`).
    """

    name: str
    detail: str
    seconds: float
    payload: object = field(default=None, repr=False, compare=False)


@dataclass(frozen=True)
class MatchResult:
    """Result of :func:`match`.

    Attributes
    ----------
    p2p_xy : (n_x,) int64 ndarray
    p2p_yx : (n_y,) int64 ndarray, or None when not asked for
    C : (k, k) ndarray
    history : list of dict
    timings : dict
        Seconds per phase: spectrum_source, spectrum_target, init,
        iterations, final_map, polish (when asked), total.
    options : Options
    init_info : dict
    confidence : Confidence or None
        How much the engine trusts ``p2p_xy`` (no ground truth used).
    """

    p2p_xy: np.ndarray
    p2p_yx: np.ndarray
    C: np.ndarray
    history: list
    timings: dict
    options: Options
    init_info: dict
    confidence: Confidence | None = None

    def report(self) -> dict:
        """JSON-ready description of the run."""
        return {
            "parameters": self.options.as_dict(),
            "timings": self.timings,
            "iterations": self.history,
            "init": self.init_info,
            "confidence": None if self.confidence is None else self.confidence.as_dict(),
        }


Event = Union[Phase, IterationState]


def match_iter(
    mesh_x,
    mesh_y,
    options: Options = Options(),
    *,
    landmarks=None,
    init="auto",
    cache: bool = True,
    spectra: tuple[Spectrum, Spectrum] | None = None,
    parallel: bool = True,
    confidence: bool = True,
    inverse: bool = True,
) -> Iterator[Event]:
    """Match two meshes, yielding a :class:`Phase` per preparation step and
    an :class:`~icskm_core.icskm.IterationState` per iteration; with
    ``options.restarts > 1``, each run of the iterations is framed by a
    ``restart`` and a ``candidate`` phase and the runs end with a ``select``
    phase (the kept run); with ``options.polish``, then a ``maps`` phase (payload: both dense maps) and
    one ``polish`` phase per refinement iteration (payload: a
    :class:`~icskm_core.refine.RefineState`).

    Parameters
    ----------
    mesh_x, mesh_y : Mesh
        Source and target.
    options : Options
    landmarks : (p, 2) int array, optional
        Trusted pairs (source vertex, target vertex).
    init : "auto", "landmarks", or (n_x,) int array
        Initial map: automatic (eigenfunction signs), from the landmarks
        (3 or more: a functional map fitted to landmark descriptors,
        :func:`~icskm_core.init.landmark_fmap`), or a given map (warm start).
    cache : bool
        Use the on-disk spectrum cache.
    spectra : (Spectrum, Spectrum), optional
        Precomputed spectra (skips that phase).
    parallel : bool
        Solve two large uncached spectra in two processes
        (:func:`~icskm_core.spectrum.compute_spectra`).
    confidence : bool
        End with the final dense maps (a ``maps`` phase, when no other
        phase carried them) and a ``confidence`` phase (payload: the kept
        map's :class:`~icskm_core.confidence.Confidence`).
    inverse : bool
        The final ``maps`` phase carries ``p2p_yx`` too (else None, one
        search less; the polish and restarts compute it anyway).
    """
    lm = None
    if landmarks is not None and len(landmarks):
        lm = check_landmarks(landmarks, mesh_x.n_vertices, mesh_y.n_vertices)
    if isinstance(init, str):
        if init not in ("auto", "landmarks"):
            raise ValueError(f"init must be 'auto', 'landmarks' or a map array, got {init!r}")
        if init == "landmarks":
            check_landmarks(lm if lm is not None else [], mesh_x.n_vertices, mesh_y.n_vertices, minimum=3)
    else:
        init = check_map(init, mesh_x.n_vertices, mesh_y.n_vertices)

    if spectra is None:
        sx, sy = compute_spectra([mesh_x, mesh_y], options.k, cache=cache, parallel=parallel)
        for side, mesh, spec in (("source", mesh_x, sx), ("target", mesh_y, sy)):
            # each phase reports its own time: solved side by side, the two overlap in wall time
            yield Phase("spectrum", f"{side} ({mesh.n_vertices} vertices{', cached' if spec.from_cache else ''})",
                        sum(spec.timings.values()), spec)
    else:
        sx, sy = spectra
    k = min(options.k, sx.k, sy.k)
    if k < options.k:
        log.warning("using k=%d (the meshes are too small for k=%d)", k, options.k)
        options = options.with_k(k)

    anchors: Anchors | None = None
    if lm is not None:
        # landmarks are constraints in every stage: features in every search, pinned in every map
        t = time.perf_counter()
        anchors = landmark_anchors(mesh_x, mesh_y, lm, weight=options.landmark_weight, width=options.landmark_width,
                                   rule=options.landmark_rule)
        check = inconsistent_landmarks(anchors)
        for msg in check.messages():
            log.info("%s", msg)  # in the result and the phase; the front ends show them
        yield Phase("anchors", f"{len(lm)} landmarks, {int(check.suspect.sum())} inconsistent", time.perf_counter() - t,
                    {"anchors": anchors, "check": check})

    isometry = _Lazy(lambda: IsometryProbe(mesh_x, mesh_y, seed=options.seed))
    n_runs, budget = options.restarts, max(options.restarts, options.max_runs)
    if not isinstance(init, str):
        budget = n_runs  # a given map starts every run: more runs would start from it again
    scored = budget > 1
    # one orientation probe for the init, the runs and the confidence (the init's own is built alike)
    probe = OrientationProbe(mesh_x, seed=options.seed) if scored or confidence or (isinstance(init, str) and init == "auto") else None

    def init_isometry():
        return isometry() if options.init_rank == "isometry" else None

    t = time.perf_counter()
    info: dict = {}
    if isinstance(init, np.ndarray):
        start, info["kind"] = _init.Start(p2p=init if anchors is None else anchors.pin_xy(init)), "map"
    elif init == "landmarks":
        C0 = _init.landmark_fmap(mesh_x, mesh_y, sx, sy, lm, distances=(anchors.D_x, anchors.D_y))
        start, info["kind"] = _init.Start(C=C0), "landmarks"
    else:
        start, auto = _init.automatic_start(mesh_x, mesh_y, sx, sy, seed=options.seed, isometry=init_isometry(),
                                            probe=probe)
        info.update(auto, kind="auto")
    yield Phase("init", info["kind"], time.perf_counter() - t, {"start": start, "info": info})

    # restarts begin from the automatic init's runner-up starts, if any, then from fresh automatic inits
    # with the next seeds (its probes are random too); after a landmark start, fresh automatic inits too
    # (the landmarks stay in every sample: 5 landmarks can leave a map mirrored, david1 -> david6);
    # a warm start (a given map) starts each run the same way.  Past options.restarts, more runs are
    # made only while the best run's confidence is low, up to options.max_runs (adaptive effort).
    best = None  # (key, run, last state, maps, confidence)
    runs_done = 0
    confident_runs = []  # (run, maps, confidence) of every confident run: do they agree?

    def residual(run_maps: "_RunMaps") -> float:
        return pullback_residual(sx.evecs, sy.evecs, sx.mass, sy.mass, *run_maps.both())

    for run, run_start in enumerate(start.runs(budget)):
        if run >= n_runs:
            runner_up = run <= len(start.alternatives)  # the init found distinct starts that fit as well: try them
            if not best[4].low and not runner_up:
                break
            log.info("run %d of at most %d: %s", run + 1, budget,
                     f"the best so far is unsure ({best[4].value:.2f})" if best[4].low else "the init's runner-up start")
        run_options = replace(options, seed=options.seed + run)
        if run > len(start.alternatives) and isinstance(init, str) and init in ("auto", "landmarks"):
            t = time.perf_counter()
            run_start, auto = _init.automatic_start(mesh_x, mesh_y, sx, sy, seed=run_options.seed,
                                                    isometry=init_isometry(),
                                                    probe=probe if run_options.seed == options.seed else None)
            run_start = replace(run_start, alternatives=())
            yield Phase("reinit", f"auto (seed {run_options.seed})", time.perf_counter() - t,
                        {"start": run_start, "info": auto})
        if run_start.C is not None:
            run_options = run_options.starting_at(len(run_start.C))  # none of the signs the init fixed is dropped
        if run_start.p2p is None and options.bidirectional:
            run_start = _init.Start(p2p=run_start.dense(sx, sy))  # its first target samples pair through a dense map
        if n_runs > 1 or run > 0:
            alt = ", the automatic init's runner-up" if 1 <= run <= len(start.alternatives) else ""
            more = "" if run < n_runs else ", the best so far unsure"
            yield Phase("restart", f"{run + 1}/{n_runs if run < n_runs else budget} (seed {run_options.seed}{alt}{more})",
                        0.0, run)
        last = None
        for last in iterate(sx.evecs, sy.evecs, sx.evals, sy.evals, run_start.p2p, run_options, C_init=run_start.C,
                            landmarks=lm, F_x=mesh_x.F, V_y=mesh_y.V, N_y=mesh_y.vertex_normals, mass_x=sx.mass,
                            anchors=anchors):
            yield last
        runs_done += 1
        if scored:
            t = time.perf_counter()
            maps = _RunMaps(last)  # the map back is computed only where it is needed
            # the residual ranks confident runs: computed when there is another run to rank against
            score = residual(maps) if n_runs > 1 else None
            orientation = probe.score(mesh_y, maps.xy[probe.rows])
            conf = map_confidence(mesh_x, mesh_y, maps.xy, isometry=isometry(), orientation=probe)
            detail = "" if score is None else f"pullback residual {score:.4g}, "
            yield Phase("candidate", f"run {run + 1}: {detail}orientation {orientation:+.2f}, confidence {conf.value:.2f}",
                        time.perf_counter() - t, {"run": run, "score": score, "orientation": orientation, "confidence": conf})
            # a confident run first; then orientation, as in the init (a mirror image fits the kernels as
            # well as the map wanted); then, among confident runs, the smoothest (the rule measured on the
            # development pairs), among unsure ones the most confident
            key = _RunKey(conf.low, orientation < CONFIDENT, conf.value, score, maps, residual)
            if not conf.low and run <= len(start.alternatives):  # the init's start and its runner-ups
                confident_runs.append((run, maps, conf))
            if best is None or key < best[0]:
                best = (key, run, last, maps, conf)
    maps = conf = agreement = None  # maps: a _RunMaps, or (p2p_xy, p2p_yx) after the polish
    if best is not None:
        _, run, last, maps, conf = best
        others = [m for r, m, _ in confident_runs if r != run]
        if others and not conf.low:
            # two confident runs, two maps: if they differ, the shape is ambiguous here (a body turned front
            # to back keeps its distances and its orientation) and the map kept may be the wrong one
            agreement = min(map_agreement(mesh_y, maps.xy, m.xy, isometry().samples) for m in others)
            conf = with_agreement(conf, agreement)
        if runs_done > 1:
            log.info("restarts: run %d of %d kept (confidence %.2f)", run + 1, runs_done, conf.value)
            yield Phase("select", f"run {run + 1} of {runs_done} kept", 0.0,
                        {"run": run, "state": last, "maps": maps.both()})
        elif not options.polish:
            yield Phase("maps", "of the only run", 0.0, maps.both() if inverse else (maps.xy, None))
    if options.polish and last is not None:
        t = time.perf_counter()
        p_xy, p_yx = maps.both() if maps is not None else last.maps()
        yield Phase("maps", "from the last C", time.perf_counter() - t, (p_xy, p_yx))
        for r in bijective_refine_iter(sx.evecs, sy.evecs, sx.mass, sy.mass, p_xy, p_yx, k=last.k,
                                       iters=options.polish, search=options.dense_nn,
                                       anchors=anchors):
            yield Phase("polish", f"{r.iteration}/{r.n_iterations}", r.seconds, r)
            maps = _RunMaps(None, (r.p2p_xy, r.p2p_yx))
        conf = None  # the polished map is another map (its agreement with the other runs stands)
    if confidence and last is not None:
        t = time.perf_counter()
        if maps is None:
            maps = _RunMaps(last)
            yield Phase("maps", "from the last C", 0.0, maps.both() if inverse else (maps.xy, None))
            t = time.perf_counter()
        if conf is None:
            conf = map_confidence(mesh_x, mesh_y, maps.xy, isometry=isometry(), orientation=probe)
            if agreement is not None:
                conf = with_agreement(conf, agreement)
        if conf.low:
            log.info("%s", conf.line())  # front ends show it (the CLI's last line, the studio's status)
        yield Phase("confidence", conf.line(), time.perf_counter() - t, conf)


class _RunMaps:
    """A run's dense maps: ``xy`` at once, the map back (``both()``) only when something needs it
    (the polish, the residual, the studio's frame of the kept run, a caller that asked for it)."""

    def __init__(self, state, both=None):
        self._state, self._both = state, both

    @property
    def xy(self) -> np.ndarray:
        return self._both[0] if self._both is not None else self._state.p2p_xy

    def both(self) -> tuple[np.ndarray, np.ndarray]:
        if self._both is None:
            self._both = self._state.maps()
        return self._both


class _RunKey:
    """How runs are ranked (lower is better): confident first, then orientation kept, then among
    confident runs the lower pullback residual (computed only when two runs are compared), among unsure
    ones the higher confidence."""

    def __init__(self, low, mirrored, value, score, maps, residual):
        self.low, self.mirrored, self.value, self.score = low, mirrored, value, score
        self._maps, self._residual = maps, residual

    def last(self) -> float:
        if self.low:
            return -self.value
        if self.score is None:
            self.score = self._residual(self._maps)
        return self.score

    def __lt__(self, other: "_RunKey") -> bool:
        a, b = (self.low, self.mirrored), (other.low, other.mirrored)
        return a < b if a != b else self.last() < other.last()


class _Lazy:
    """A value built on first call (a probe only some paths need)."""

    def __init__(self, build):
        self._build, self._value = build, None

    def __call__(self):
        if self._value is None:
            self._value = self._build()
        return self._value


def match(mesh_x, mesh_y, options: Options = Options(), *, progress=None, inverse: bool = True, **kwargs) -> MatchResult:
    """Consume :func:`match_iter` and compute both dense maps.

    Parameters
    ----------
    progress : callable, optional
        Called with every event (Phase or IterationState).
    inverse : bool
        Also compute ``p2p_yx`` (else it is None: one search less when only
        the source -> target map is wanted; the polish computes both anyway).
    **kwargs
        As for :func:`match_iter`.
    """
    t0 = time.perf_counter()
    timings: dict = {"spectrum_source": 0.0, "spectrum_target": 0.0, "init": 0.0, "iterations": 0.0}
    history = []
    info: dict = {}
    state = None
    polished = None
    run = 0
    t_it = t_end = None
    landmark_info = None
    conf = None
    for ev in match_iter(mesh_x, mesh_y, options, inverse=inverse, **kwargs):
        if isinstance(ev, Phase):
            if ev.name == "anchors":
                check = ev.payload["check"]
                landmark_info = {"count": len(check.misfit), "misfit": [round(float(m), 5) for m in check.misfit],
                                 "inconsistent": [int(r) for r in check.suspect.nonzero()[0]],
                                 "messages": check.messages()}
                timings["anchors"] = ev.seconds
            elif ev.name == "spectrum":
                timings["spectrum_source" if ev.detail.startswith("source") else "spectrum_target"] = ev.seconds
            elif ev.name == "init":
                timings["init"] = ev.seconds
                info = ev.payload["info"]
            elif ev.name == "restart":
                run = ev.payload
            elif ev.name == "candidate":
                info.setdefault("restarts", []).append({"run": ev.payload["run"], "seed": options.seed + ev.payload["run"],
                                                        "pullback_residual": ev.payload["score"],
                                                        "orientation": ev.payload["orientation"],
                                                        "confidence": ev.payload["confidence"].value})
            elif ev.name == "confidence":
                conf = ev.payload
                timings["confidence"] = ev.seconds
            elif ev.name == "select":
                state, polished = ev.payload["state"], ev.payload["maps"]
                info["kept_run"] = ev.payload["run"]
            elif ev.name == "maps":
                timings["final_map"] = ev.seconds
                polished = ev.payload
            elif ev.name == "polish":
                timings["polish"] = timings.get("polish", 0.0) + ev.seconds
                polished = (ev.payload.p2p_xy, ev.payload.p2p_yx)
            if ev.name in ("spectrum", "anchors", "init"):
                t_it = time.perf_counter()
            elif ev.name in ("select", "maps", "polish") and t_end is None:
                t_end = time.perf_counter() - ev.seconds  # the iterations (and the scoring of restarts) ended here
        else:
            state = ev
            entry = {"iteration": ev.iteration, "k": ev.k, "distortion": ev.distortion,
                     "n_pairs": ev.n_pairs, "seconds": ev.timings["total"]}
            if options.restarts > 1 or run > 0:
                entry["run"] = run
            history.append(entry)
        if progress is not None:
            progress(ev)
    timings["iterations"] = (t_end if t_end is not None else time.perf_counter()) - t_it
    if polished is not None:
        p2p_xy, p2p_yx = (None if p is None else np.array(p) for p in polished)
    else:
        t = time.perf_counter()
        p2p_xy, p2p_yx = state.maps() if inverse else (np.array(state.p2p_xy), None)
        timings["final_map"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t0
    clean_info = dict(info)
    if landmark_info is not None:
        clean_info["landmarks"] = landmark_info
    return MatchResult(p2p_xy, p2p_yx, np.array(state.C), history, timings, options, clean_info, conf)
