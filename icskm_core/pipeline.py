"""Meshes in, maps out: the thin wrapper over the array algorithm.

:func:`match_iter` walks the whole data path (spectra, initial map,
iterations) as one generator, so the CLI's progress bar, the studio's worker
and the tests drive the same code and can cancel between any two steps.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, replace
from typing import Iterator, Union

import numpy as np

from . import init as _init
from .anchors import Anchors, inconsistent_landmarks, landmark_anchors
from .confidence import OTHER_WAY, Confidence, IsometryProbe, map_agreement, map_confidence, with_agreement
from .descriptors import compare_rows, descriptor_distance, wks
from .icskm import IterationState, Options, iterate, map_from_C
from .orientation import CONFIDENT, OrientationProbe
from .refine import bijective_refine_iter, pullback_C, pullback_residual
from .spectrum import Spectrum, compute_spectra
from .validation import check_landmarks, check_map
from .zoomout import zoomout_iter

log = logging.getLogger(__name__)

__all__ = ["Phase", "SpectrumReady", "AnchorsReady", "InitDone", "RunStarted", "RunScored", "RunSelected", "ZoomOutJudged",
           "MapsReady", "PolishStep", "OtherWayStep", "OtherWayDone", "ConfidenceReady", "MatchResult", "match_iter", "match",
           "run_rank_key", "keep_run", "read_back", "other_way_wins", "RIVALS"]


@dataclass(frozen=True)
class Phase:
    """A step other than an ICSKM iteration, with its time: what every front end prints
    (``name: detail``).  Each kind is a subclass with typed fields; consumers dispatch on the type."""

    name: str
    detail: str
    seconds: float


@dataclass(frozen=True, kw_only=True)
class SpectrumReady(Phase):
    """One side's eigenpairs (``name`` "spectrum")."""

    side: str
    spectrum: Spectrum


@dataclass(frozen=True, kw_only=True)
class AnchorsReady(Phase):
    """The landmarks' :class:`~icskm_core.anchors.Anchors` and their consistency check ("anchors")."""

    anchors: Anchors
    check: object


@dataclass(frozen=True, kw_only=True)
class InitDone(Phase):
    """The initial map ("init"), or a restart's own automatic init ("reinit"): a
    :class:`~icskm_core.init.Start` and the init's scores."""

    start: object
    info: dict


@dataclass(frozen=True, kw_only=True)
class RunStarted(Phase):
    """A run of the iterations begins ("restart"); ``run`` counts from 0."""

    run: int


@dataclass(frozen=True, kw_only=True)
class RunScored(Phase):
    """A run ended and was scored ("candidate"); ``kind``: "run", :data:`GIVEN_KIND` (a warm start's
    given map refined, :data:`REFINE_GIVEN`) or :data:`ZOOMOUT_KIND` (ZoomOut from a landmark start, refined)."""

    run: int
    score: float | None
    orientation: float
    confidence: Confidence
    descriptor: float | None = None
    kind: str = "run"
    misfit: float | None = None  # with landmarks: Anchors.misfit of the run's map


@dataclass(frozen=True, kw_only=True)
class RunSelected(Phase):
    """The run kept ("select"): its last state and both dense maps.  When a given map refined is kept
    (:data:`REFINE_GIVEN`), or a landmark start's ZoomOut (:data:`ZOOMOUT_MARGIN`), ``state`` is None and ``C``
    the kept map's functional map."""

    run: int
    state: IterationState | None
    maps: tuple
    C: np.ndarray | None = None
    kind: str = "run"  # or "the map given, refined", "ZoomOut", "the descriptor map" (then state is None)


@dataclass(frozen=True, kw_only=True)
class ZoomOutJudged(Phase):
    """The ZoomOut candidate judged against the run it began at ("zoomout", 0 s): the run's map and last state
    (``run_state.maps()`` gives both of its maps, searched on request; None when the candidate ZoomOut began at
    is a warm start's map given, refined), ZoomOut's two maps ``(p2p_xy, p2p_yx)``,
    their confidences and descriptor distances, and whether ZoomOut is kept (:func:`zoomout_wins`).  A benchmark
    scores both against the truth to replay the keep rule (``benchmarks/auto_zoomout.py``)."""

    run_map: np.ndarray
    run_state: IterationState | None
    zoomout_maps: tuple
    run_confidence: float
    zoomout_confidence: float
    run_descriptor: float
    zoomout_descriptor: float
    kept: bool


@dataclass(frozen=True, kw_only=True)
class FitJudged(Phase):
    """The descriptor map (``Options.landmark_fit``) judged against the candidate kept before it ("fit", 0 s): that
    candidate's map, the descriptor map's two maps ``(p2p_xy, p2p_yx)``, both confidences, and whether it is kept
    (:data:`FIT_MARGIN`)."""

    before_map: np.ndarray
    fit_maps: tuple
    before_confidence: float
    fit_confidence: float
    kept: bool


@dataclass(frozen=True, kw_only=True)
class MapsReady(Phase):
    """Dense maps of the kept run ("maps"); ``p2p_yx`` None when not asked for."""

    p2p_xy: np.ndarray
    p2p_yx: np.ndarray | None


@dataclass(frozen=True, kw_only=True)
class PolishStep(Phase):
    """One iteration of the bijective refinement ("polish"): a :class:`~icskm_core.refine.RefineState`."""

    state: object


@dataclass(frozen=True, kw_only=True)
class OtherWayStep(Phase):
    """An iteration of the match made the other way ("other way"): the other direction's, so no
    :class:`~icskm_core.icskm.IterationState` (its maps run from the target to the source)."""

    iteration: int
    n_iterations: int


@dataclass(frozen=True, kw_only=True)
class OtherWayDone(Phase):
    """The pair matched the other way ("other way", ``Options.other_way``): that map's confidence read from the
    source, its agreement with the map kept so far, and whether it is kept (a :class:`RunSelected` follows)."""

    confidence: Confidence
    agreement: float
    kept: bool


@dataclass(frozen=True, kw_only=True)
class ConfidenceReady(Phase):
    """The final map's :class:`~icskm_core.confidence.Confidence` ("confidence")."""

    confidence: Confidence


@dataclass(frozen=True)
class MatchResult:
    """Result of :func:`match`.

    Attributes
    ----------
    p2p_xy : (n_x,) int64 ndarray
    p2p_yx : (n_y,) int64 ndarray, or None when not asked for
    C : (k, k) ndarray
        The kept run's functional map (``Phi_y[p2p_xy] C ~ Phi_x``); when a
        warm start's given map, refined, is kept, that map's projection.
    history : list of dict
    timings : dict
        Seconds per phase: spectrum_source, spectrum_target, init,
        iterations, final_map, polish (when asked), refine (a given map's
        refinement, warm starts), total.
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
    phase (the kept run); from a given map (warm start), after the runs, the map given refined, one ``refine``
    phase per iteration (:class:`PolishStep`), scored like a run and kept or not (:meth:`_Matcher._given_kept`),
    and always a ``select`` phase; with ``options.polish``, then a ``maps`` phase (:class:`MapsReady`) and
    one ``polish`` phase per refinement iteration (:class:`PolishStep`, holding a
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
        phase carried them) and a ``confidence`` phase (:class:`ConfidenceReady`: the kept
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
    m = _Matcher(mesh_x, mesh_y, options, lm, init, confidence, inverse)
    yield from m.spectra(spectra, cache, parallel)
    yield from m.landmark_anchors()
    start = yield from m.initial_start()
    best = yield from m.runs(start)
    maps, conf, agreement, last = yield from m.kept(best)
    maps, conf, last = yield from m.polish(maps, conf, last)
    yield from m.final_confidence(maps, conf, agreement, last)


class _Matcher:
    """The stages of :func:`match_iter`, each a generator of its events, sharing the pair's state."""

    def __init__(self, mesh_x, mesh_y, options: Options, lm, init, confidence: bool, inverse: bool):
        self.mesh_x, self.mesh_y, self.options, self.lm, self.init = mesh_x, mesh_y, options, lm, init
        self.confidence, self.inverse = confidence, inverse
        self.anchors: Anchors | None = None
        self.runs_done = 0
        self.kept_what = None  # which candidate that is not a run is kept (runs), for the select phase
        self.confident_runs = []  # (run, maps, confidence) of every confident run: do they agree?

    # ---------------------------------------------------------------- preparation
    def spectra(self, spectra, cache, parallel):
        self.cache = cache  # the spectra's on-disk cache keeps the isometry probe's source fields too
        o, mesh_x, mesh_y = self.options, self.mesh_x, self.mesh_y
        if spectra is None:
            sx, sy = compute_spectra([mesh_x, mesh_y], o.k, cache=cache, parallel=parallel)
            for side, mesh, spec in (("source", mesh_x, sx), ("target", mesh_y, sy)):
                # each phase reports its own time: solved side by side, the two overlap in wall time
                yield SpectrumReady("spectrum", f"{side} ({mesh.n_vertices} vertices{', cached' if spec.from_cache else ''})",
                                    sum(spec.timings.values()), side=side, spectrum=spec)
        else:
            sx, sy = spectra
        self.sx, self.sy = sx, sy
        k = min(o.k, sx.k, sy.k)
        if k < o.k:
            log.warning("using k=%d (the meshes are too small for k=%d)", k, o.k)
            self.options = o.with_k(k)

    def landmark_anchors(self):
        """Landmarks are constraints in every stage: features in every search, pinned in every map."""
        o, lm = self.options, self.lm
        if lm is not None:
            t = time.perf_counter()
            self.anchors = landmark_anchors(self.mesh_x, self.mesh_y, lm, weight=o.landmark_weight,
                                            width=o.landmark_width, rule=o.landmark_rule)
            check = inconsistent_landmarks(self.anchors)
            for msg in check.messages():
                log.info("%s", msg)  # in the result and the phase; the front ends show them
            yield AnchorsReady("anchors", f"{len(lm)} landmarks, {int(check.suspect.sum())} inconsistent",
                               time.perf_counter() - t, anchors=self.anchors, check=check)
        self.isometry = _Lazy(lambda: IsometryProbe(self.mesh_x, self.mesh_y, seed=o.seed, cache=self.cache))
        self.descriptors = _Lazy(lambda: (wks(self.sx.evals, self.sx.evecs), wks(self.sy.evals, self.sy.evecs)))
        # the source vertices the runs are compared at (descriptors, agreement); the same draw as the benchmark's
        self.compare_rows = compare_rows(self.mesh_x.n_vertices, o.seed)
        self.n_runs, self.budget = o.restarts, max(o.restarts, o.max_runs)
        if not isinstance(self.init, str):
            # a given map starts every run: more runs would start from it again; with 3 landmarks or more, the
            # landmarks' own start is its runner-up (see initial_start)
            self.budget = max(self.n_runs, 1 + self._warm_alternatives())
        elif self.init == "landmarks" and o.landmark_auto:
            self.budget = max(self.budget, 2)  # the automatic start, landmarks pinned, runs beside (initial_start)
        # a given map's run is compared with the given map refined (see runs): its confidence is needed
        # and so is the ZoomOut candidate of a landmark start
        self.scored = (self.budget > 1 or not isinstance(self.init, str)
                       or (self.init == "landmarks" and o.landmark_zoomout) or (self.init == "auto" and o.auto_zoomout))
        # one orientation probe for the init, the runs and the confidence (the init's own is built alike)
        needed = self.scored or self.confidence or (isinstance(self.init, str) and self.init == "auto")
        self.probe = OrientationProbe(self.mesh_x, seed=o.seed) if needed else None

    def _warm_alternatives(self) -> int:
        """1 when a given map comes with 3 landmarks or more: the landmarks' own start is tried beside it."""
        return int(not isinstance(self.init, str) and self.lm is not None and len(self.lm) >= 3)

    def _compared(self):
        """The descriptors and the source vertices the runs are compared at (the init reads the same)."""
        return (*self.descriptors(), self.compare_rows)

    def _init_isometry(self):
        return self.isometry() if self.options.init_rank == "isometry" else None

    def initial_start(self):
        init, sx, sy = self.init, self.sx, self.sy
        t = time.perf_counter()
        info: dict = {}
        if isinstance(init, np.ndarray):
            # Landmarks placed on a map that is wrong everywhere (a body turned front to back) are pinned, but
            # cannot pull the rest of it round: the landmarks' own start runs beside it, and the runs' ranking
            # chooses (the studio's loop on SCAPE mesh021 -> mesh026: 15.5 % within 0.05 after 10 landmarks
            # from the warm start alone).
            landmark_start = (_init.Start(C=self._landmark_C(), kind="landmarks"),) if self._warm_alternatives() else ()
            start = _init.Start(p2p=init if self.anchors is None else self.anchors.pin_xy(init), kind="map",
                                alternatives=landmark_start)
            info["kind"] = "map"
        elif init == "landmarks":
            start, info["kind"] = _init.Start(C=self._landmark_C(), kind="landmarks"), "landmarks"
            if self.options.landmark_auto:
                # the automatic start is the landmark start's runner-up, its own runner-ups dropped: from the
                # landmarks' 20 x 20 map the run begins at k = 20 and keeps that map's coarse errors (TOSCA
                # david13 -> david12: 92.7 % within 0.05 from 3 to 50 landmarks, 98.0 to 99.7 from the automatic
                # start with the same landmarks pinned); the runs' ranking chooses (BENCHMARKS.md, *Two starts*)
                auto, info["auto"] = _init.automatic_start(self.mesh_x, self.mesh_y, sx, sy, seed=self.options.seed,
                                                           isometry=self._init_isometry(), probe=self.probe,
                                                           descriptors=self._compared, careful=False)
                start = replace(start, alternatives=(replace(auto, alternatives=(), kind=AUTO_KIND),))
        else:
            start, auto = _init.automatic_start(self.mesh_x, self.mesh_y, sx, sy, seed=self.options.seed,
                                                isometry=self._init_isometry(), probe=self.probe,
                                                descriptors=self._compared)
            info.update(auto, kind="auto")
        yield InitDone("init", info["kind"], time.perf_counter() - t, start=start, info=info)
        return start

    def _landmark_C(self):
        return _init.landmark_fmap(self.mesh_x, self.mesh_y, self.sx, self.sy, self.lm,
                                   distances=(self.anchors.D_x, self.anchors.D_y))

    # ---------------------------------------------------------------- the runs
    def _residual(self, run_maps: "_RunMaps") -> float:
        return pullback_residual(self.sx.evecs, self.sy.evecs, self.sx.mass, self.sy.mass, *run_maps.both())

    def runs(self, start):
        """Restarts begin from the automatic init's runner-up starts, if any, then from fresh automatic inits
        with the next seeds (its probes are random too); after a landmark start, its runner-up is the automatic
        start (``Options.landmark_auto``), then fresh automatic inits too (the landmarks stay in every sample:
        5 landmarks can leave a map mirrored, david1 -> david6); a warm start (a given map) starts each run the
        same way, its runner-up being the landmarks' own start when there are 3 or more.  Past ``restarts``,
        more runs are made only while the best run is unsure (:meth:`_unsure`), up to ``max_runs`` (adaptive effort).  Returns the best
        ``(key, run, last state, maps, confidence)``, or None when runs are not scored."""
        o, n_runs = self.options, self.n_runs
        best, cands = None, []
        for run, run_start in enumerate(start.runs(self.budget)):
            if run >= n_runs:
                runner_up = run <= len(start.alternatives)  # the init found distinct starts that fit as well
                unsure = self._unsure(best[4])
                if not unsure and not runner_up:
                    break
                log.info("run %d of at most %d: %s", run + 1, self.budget,
                         f"the best so far is unsure ({best[4].value:.2f})" if unsure else
                         "the automatic start" if run_start.kind == AUTO_KIND else "the init's runner-up start")
            run_options = replace(o, seed=o.seed + run)
            if run > len(start.alternatives) and isinstance(self.init, str) and self.init in ("auto", "landmarks"):
                t = time.perf_counter()
                run_start, auto = _init.automatic_start(self.mesh_x, self.mesh_y, self.sx, self.sy, seed=run_options.seed,
                                                        isometry=self._init_isometry(), careful=False,
                                                        probe=self.probe if run_options.seed == o.seed else None)
                run_start = replace(run_start, alternatives=())
                yield InitDone("reinit", f"auto (seed {run_options.seed})", time.perf_counter() - t,
                               start=run_start, info=auto)
            if run_start.C is not None:
                run_options = run_options.starting_at(len(run_start.C))  # none of the signs the init fixed is dropped
            if run_start.p2p is None and o.bidirectional:
                run_start = _init.Start(p2p=run_start.dense(self.sx, self.sy), kind=run_start.kind)  # its first samples need a map
            if n_runs > 1 or run > 0:
                alt = ("" if not 1 <= run <= len(start.alternatives) else
                       ", the landmarks' own start" if run_start.kind == "landmarks" else
                       ", the automatic start" if run_start.kind == AUTO_KIND else ", the automatic init's runner-up")
                more = "" if run < n_runs else ", the best so far unsure"
                yield RunStarted("restart", f"{run + 1}/{n_runs if run < n_runs else self.budget} "
                                            f"(seed {run_options.seed}{alt}{more})", 0.0, run=run)
            last = None
            for last in iterate(self.sx.evecs, self.sy.evecs, self.sx.evals, self.sy.evals, run_start.p2p, run_options,
                                C_init=run_start.C, landmarks=self.lm, F_x=self.mesh_x.F, V_y=self.mesh_y.V,
                                N_y=self.mesh_y.vertex_normals, mass_x=self.sx.mass, anchors=self.anchors):
                yield last
            self.last = last
            self.runs_done += 1
            if self.scored:
                cands.append((yield from self._candidate(run, _RunMaps(last), last, len(start.alternatives))))
                best = self._keep(cands)
        run = None if best is None else next(c for c in cands if c[1] == best[1])  # the candidate kept, scored
        if start.kind == "map":
            refined = yield from self._refine_given(start.p2p, len(cands))
            if self._given_kept(refined, run):
                best, run, self.kept_what = refined[:5], refined, "the map given, refined,"
        if self._zoomout_applies(start) and best is not None:
            n_scored = len(cands) + (start.kind == "map")  # the runs, and the map given, refined, when there is one
            zo = yield from self._zoomout_candidate(self._zoomout_start(start, run), n_scored)
            kept = self._zoomout_kept(zo, run)
            yield ZoomOutJudged("zoomout", "ZoomOut kept" if kept else "the run kept", 0.0, run_map=run[3].xy,
                                run_state=run[2], zoomout_maps=zo[3].both(), run_confidence=run[4].value, zoomout_confidence=zo[4].value,
                                run_descriptor=run[5], zoomout_descriptor=zo[5], kept=kept)
            if kept:
                best, run, self.kept_what = zo[:5], zo, "ZoomOut"
        if self._fit_applies(start) and best is not None:
            n_scored = len(cands) + (start.kind == "map") + self._zoomout_applies(start)
            fit = yield from self._zoomout_candidate(self._fit_start(), n_scored, FIT_KIND)
            kept = fit[4].value >= run[4].value + FIT_MARGIN
            log.info("the descriptor map: confidence %.2f against %.2f: %s kept", fit[4].value, run[4].value,
                     "the descriptor map" if kept else "the candidate before")
            yield FitJudged("fit", "the descriptor map kept" if kept else "the candidate before kept", 0.0,
                            before_map=run[3].xy, fit_maps=fit[3].both(), before_confidence=run[4].value,
                            fit_confidence=fit[4].value, kept=kept)
            if kept:
                best, self.kept_what = fit[:5], "the descriptor map"
        return best

    def _fit_applies(self, start) -> bool:
        """The descriptor map is a third candidate after a landmark start with ZoomOut (``Options.landmark_fit``)."""
        return (self.options.landmark_fit != "off" and start.kind == "landmarks" and start.C is not None
                and self._zoomout_applies(start))

    def _fit_start(self) -> np.ndarray:
        """The descriptor map's first functional map: :data:`ZOOMOUT_K0` x :data:`ZOOMOUT_K0`, fitted to the landmarks'
        distance descriptors and, with ``landmark_fit="wks"``, the WKS (:func:`~icskm_core.init.landmark_fmap`)."""
        extra = self.descriptors() if self.options.landmark_fit == "wks" else None
        return _init.landmark_fmap(self.mesh_x, self.mesh_y, self.sx, self.sy, self.lm, k0=min(ZOOMOUT_K0, self.options.k),
                                   distances=(self.anchors.D_x, self.anchors.D_y), extra=extra)

    def _zoomout_applies(self, start) -> bool:
        """ZoomOut is a candidate beside the runs (:mod:`icskm_core.zoomout`, from :meth:`_zoomout_start`) after a
        landmark start (``init="landmarks"``) with ``Options.landmark_zoomout``, after a warm start with landmarks
        (a map given, the studio's loop) with ``Options.warm_zoomout``, and after an automatic start with
        ``Options.auto_zoomout``."""
        o = self.options
        if start.kind == "landmarks" and start.C is not None:
            return o.landmark_zoomout
        if start.kind == "map":
            return o.warm_zoomout and self.anchors is not None
        return o.auto_zoomout and isinstance(self.init, str) and self.init == "auto"

    def _zoomout_start(self, start, run) -> np.ndarray:
        """ZoomOut's first functional map: the run kept, projected onto :data:`ZOOMOUT_K0` basis functions
        (:data:`ZOOMOUT_FROM` "run"), or the landmarks' own start (``"landmarks"``, stops 18 to 22)."""
        if ZOOMOUT_FROM == "landmarks":
            return start.C
        return self._fmap(run[3].xy, min(ZOOMOUT_K0, self.options.k))

    def _fmap(self, p_xy, k: int) -> np.ndarray:
        """The (k, k) functional map of a point map X -> Y (map_from_C's convention): ``Phi_y[p_xy] C ~ Phi_x``."""
        return pullback_C(self.sx.evecs[:, :k], self.sx.mass, self.sy.evecs[np.asarray(p_xy), :k]).T

    def _zoomout_candidate(self, C0, run, kind: str = None):
        """ZoomOut from ``C0`` (one ``zoomout`` phase per size of k), refined as a given map is
        (:meth:`_refine_given`) and scored like a run; ``kind``: :data:`ZOOMOUT_KIND` unless told."""
        o = self.options
        for st in zoomout_iter(self.sx.evecs, self.sy.evecs, self.sx.mass, C0, k=o.k, seed=o.seed,
                               anchors=self.anchors, dense_nn=o.dense_nn, V_x=self.mesh_x.V):
            yield Phase("zoomout", f"k {st.k}/{st.k_final}", st.seconds)
        return (yield from self._refine_given(st.p2p_xy, run, kind or ZOOMOUT_KIND))

    def _zoomout_kept(self, zo, best) -> bool:
        """Is the ZoomOut candidate kept over the run kept (both as :meth:`_candidate` returns them)?  Unless the run
        is more confident by more than ``-ZOOMOUT_MARGIN`` (and, were :data:`ZOOMOUT_SLACK` finite, unless its
        descriptor distance is more than ``1 + ZOOMOUT_SLACK`` times the run's).  ZoomOut from the run's map on
        every vertex is mostly the sharper of the two readings (cat0 -> cat6 from 3 landmarks: 66.3 % within 0.025
        against 59.6) but has no kernel weights and no regulariser: on a non-isometric pair it can lose ground at
        0.05 (gorilla14 -> gorilla8 from 10: 99.0 against 99.6), and confidence then mostly says so (0.90 against
        0.93).  Both constants are chosen leave one class out (BENCHMARKS.md)."""
        kept = zoomout_wins(zo[4].value, best[4].value, zo[5], best[5], ZOOMOUT_MARGIN, ZOOMOUT_SLACK)
        log.info("ZoomOut from the %s: confidence %.2f against the run's %.2f, descriptors %.3f against %.3f: "
                 "%s kept", ZOOMOUT_FROM, zo[4].value, best[4].value, zo[5], best[5], "ZoomOut" if kept else "the run")
        return kept

    def _given_kept(self, given, run) -> bool:
        """A warm start (the studio's loop): is the map given, refined, kept over the run kept?

        If the two maps agree (:func:`map_agreement` at or above :data:`RIVALS`) they are one reading of the
        pair, and the more confident is kept: a run grown again from the map, coarse to fine, can come back
        worse (TOSCA david1 -> david6, one landmark: 87.5 % within 0.05 against 94.4 refined).  If they are
        rivals (a body and its torso turned front to back; a map wrong everywhere and the landmarks' own
        start), confidence does not tell them apart reliably (a turned body is as isometric and as oriented), and
        with :data:`MISFIT_LANDMARKS` landmarks or more the map that keeps the geodesic
        distances to them better is kept (:meth:`~icskm_core.anchors.Anchors.misfit`, lower): the landmarks
        are the user's truth.  With fewer, confidence decides rivals too."""
        agreement = map_agreement(self.mesh_y, given[3].xy, run[3].xy, self.compare_rows)
        rivals = (agreement < RIVALS and self.anchors is not None
                  and len(self.anchors.pairs) >= MISFIT_LANDMARKS)
        kept = given[6] < run[6] if rivals else given[4].value > run[4].value
        cue = (f"landmark misfit {given[6]:.4f} against {run[6]:.4f}" if rivals else
               f"confidence {given[4].value:.2f} against {run[4].value:.2f}")
        log.info("the map given, refined, and run %d agree at %.2f: %s, %s kept", run[1] + 1, agreement, cue,
                 "the map given, refined," if kept else "the run")
        return kept

    def _refine_given(self, p2p_xy, run, kind: str | None = None):
        """The given map refined (:data:`REFINE_GIVEN` iterations of the bijective refinement at the full k,
        the landmarks in its searches, from the map and its inverse through its functional map), scored as a
        run (:meth:`_candidate`, with ``last`` None); ``kind``: :data:`GIVEN_KIND` unless told."""
        kind = kind or GIVEN_KIND
        t = time.perf_counter()
        k = self.options.k
        Px, Py = self.sx.evecs[:, :k], self.sy.evecs[:, :k]
        p_xy = np.asarray(p2p_xy)
        C_yx = pullback_C(Px, self.sx.mass, Py[p_xy])  # Py[p_xy] ~ Px C_yx
        p_yx = map_from_C(C_yx, Py, Px, method=self.options.dense_nn)  # argmin_x ||Py[y] - Px[x] C_yx||
        if self.anchors is not None:
            p_xy, p_yx = self.anchors.pin(p_xy, p_yx)
        log.debug("the map given and its inverse: %.2fs", time.perf_counter() - t)
        for r in bijective_refine_iter(self.sx.evecs, self.sy.evecs, self.sx.mass, self.sy.mass, p_xy, p_yx, k=k,
                                       iters=REFINE_GIVEN, search=self.options.dense_nn, anchors=self.anchors):
            yield PolishStep("refine", f"{r.iteration}/{r.n_iterations} ({_PHASE_LABELS[kind]})", r.seconds, state=r)
            p_xy, p_yx = r.p2p_xy, r.p2p_yx
        maps = _RunMaps(None, (p_xy, p_yx))
        return (yield from self._candidate(run, maps, None, 0, kind))

    def _unsure(self, conf) -> bool:
        """Is another run worth its time?  Automatic starts: below ``UNSURE`` (measured on every run of the
        development and stress pairs, ``benchmarks/effort_policy.py``); landmark starts keep the rule they
        were measured with (below ``LOW``)."""
        auto = isinstance(self.init, str) and self.init == "auto"
        return conf.unsure if auto else conf.low

    def _candidate(self, run, maps, last, n_alternatives, what=None):
        """Score a finished run (its maps, the map back computed only where it is needed):
        ``(key, run, last, maps, confidence, descriptor distance, landmark misfit or None)``."""
        t = time.perf_counter()
        # the residual ranks confident runs: computed when there is another run to rank against
        score = self._residual(maps) if self.n_runs > 1 else None
        orientation = self.probe.score(self.mesh_y, maps.xy[self.probe.rows])
        conf = map_confidence(self.mesh_x, self.mesh_y, maps.xy, isometry=self.isometry(), orientation=self.probe)
        D_x, D_y = self.descriptors()
        descriptor = descriptor_distance(D_x, D_y, maps.xy, self.compare_rows)
        misfit = None if self.anchors is None else self.anchors.misfit(maps.xy, self.compare_rows)
        detail = "" if score is None else f"pullback residual {score:.4g}, "
        detail_lm = "" if misfit is None else f", landmark misfit {misfit:.4f}"
        yield RunScored("candidate", f"{what or f'run {run + 1}'}: {detail}orientation {orientation:+.2f}, confidence {conf.value:.2f}, "
                                     f"descriptors {descriptor:.3f}{detail_lm}",
                        time.perf_counter() - t, run=run, score=score, orientation=orientation, confidence=conf,
                        descriptor=descriptor, kind="run" if what is None else what, misfit=misfit)
        # a confident run first; then orientation, as in the init (a mirror image fits the kernels as
        # well as the map wanted); then, among confident runs, the smoothest (the rule measured on the
        # development pairs) or, after a landmark start, the most confident (LANDMARK_RANK); among unsure
        # ones the most confident
        by = LANDMARK_RANK if isinstance(self.init, str) and self.init == "landmarks" else "residual"
        key = run_rank_key(conf, orientation, score, lambda: self._residual(maps), by=by)
        if not conf.low and run <= n_alternatives and last is not None:  # the init's start and its runner-ups
            self.confident_runs.append((run, maps, conf))
        return key, run, last, maps, conf, descriptor, misfit

    def _keep(self, cands):
        """The run to keep so far (:func:`keep_run` on the runs' keys, maps and descriptor distances)."""
        rows = self.compare_rows
        i = keep_run([c[0] for c in cands], [c[5] for c in cands],
                     lambda a, b: map_agreement(self.mesh_y, cands[a][3].xy, cands[b][3].xy, rows))
        return cands[i][:5]

    # ---------------------------------------------------------------- the map kept
    def kept(self, best):
        """``(maps, confidence, agreement, last state)`` of the run kept; maps: a _RunMaps, or None."""
        maps = conf = agreement = None
        last = getattr(self, "last", None)
        if best is not None:
            _, run, run_last, maps, conf = best
            refined = run_last is None  # the map given, refined (runs): the last run's state stays the last state
            last = last if refined else run_last
            # another run of the init's starts at least as confident as the one kept: if their maps differ, the
            # shape is ambiguous here (a body turned front to back keeps its distances and its orientation) and
            # the map kept, chosen against confidence, may be the wrong one.  A less confident rival does not
            # count: on the 113 development and stress pairs it lowered 9 right maps below LOW and no wrong one
            # (every class chose this rule on the others, BENCHMARKS.md *Adaptive effort*)
            others = [] if refined else [m for r, m, c in self.confident_runs
                                         if r != run and is_rival(c.value, conf.value)]
            if others and not conf.low:
                agreement = min(map_agreement(self.mesh_y, maps.xy, m.xy, self.isometry().samples) for m in others)
                conf = with_agreement(conf, agreement)
            if refined:
                p_xy, p_yx = maps.both()
                C = self._fmap(p_xy, self.options.k)
                what = self.kept_what
                yield RunSelected("select", f"{what} kept (confidence {conf.value:.2f})", 0.0,
                                  run=run, state=None, maps=(p_xy, p_yx), C=C, kind=what.rstrip(","))
            elif self.runs_done > 1 or isinstance(self.init, np.ndarray):  # more than one candidate
                log.info("restarts: run %d of %d kept (confidence %.2f)", run + 1, self.runs_done, conf.value)
                yield RunSelected("select", f"run {run + 1} of {self.runs_done} kept", 0.0, run=run, state=last,
                                  maps=maps.both())
            elif not self.options.polish:
                yield self._maps_ready("of the only run", 0.0, maps)
        return maps, conf, agreement, last

    def polish(self, maps, conf, last):
        o = self.options
        if o.polish and last is not None:
            t = time.perf_counter()
            p_xy, p_yx = maps.both() if maps is not None else last.maps()
            yield MapsReady("maps", "from the last C", time.perf_counter() - t, p2p_xy=p_xy, p2p_yx=p_yx)
            for r in bijective_refine_iter(self.sx.evecs, self.sy.evecs, self.sx.mass, self.sy.mass, p_xy, p_yx,
                                           k=last.k, iters=o.polish, search=o.dense_nn, anchors=self.anchors):
                yield PolishStep("polish", f"{r.iteration}/{r.n_iterations}", r.seconds, state=r)
                maps = _RunMaps(None, (r.p2p_xy, r.p2p_yx))
            conf = None  # the polished map is another map (its agreement with the other runs stands)
        return maps, conf, last

    def final_confidence(self, maps, conf, agreement, last):
        if not self.confidence or last is None:
            return
        t = time.perf_counter()
        if maps is None:
            maps = _RunMaps(last)
            yield self._maps_ready("from the last C", 0.0, maps)
            t = time.perf_counter()
        if conf is None:
            conf = map_confidence(self.mesh_x, self.mesh_y, maps.xy, isometry=self.isometry(), orientation=self.probe)
            if agreement is not None:
                conf = with_agreement(conf, agreement)
        seconds = time.perf_counter() - t
        maps, conf = yield from self.other_way(maps, conf)
        if conf.low:
            log.info("%s", conf.line())  # front ends show it (the CLI's last line, the studio's status)
        yield ConfidenceReady("confidence", conf.line(), seconds, confidence=conf)

    def other_way(self, maps, conf):
        """``Options.other_way``: an automatic map below :data:`~icskm_core.confidence.OTHER_WAY` is checked
        against the pair matched the other way (target to source, its own automatic start and runs, the spectra
        reused), read back as source to target and scored by this side's probes; it is kept when the two
        disagree and it is the more confident (:func:`other_way_wins`).  Its events come as ``other way``
        phases (its iterations are the other direction's: no :class:`~icskm_core.icskm.IterationState`).
        Returns ``(maps, confidence)`` of the map kept."""
        o = self.options
        if not (o.other_way and isinstance(self.init, str) and self.init == "auto" and conf.value < OTHER_WAY):
            return maps, conf
        t = time.perf_counter()
        yield Phase("other way", f"confidence {conf.value:.2f}: the target matched to the source", 0.0)
        back = _Final()
        for ev in match_iter(self.mesh_y, self.mesh_x, replace(o, other_way=False), init="auto",
                             spectra=(self.sy, self.sx), confidence=True, inverse=True):
            back.feed(ev)
            if isinstance(ev, Phase):
                yield Phase("other way", f"{ev.name}: {ev.detail}", ev.seconds)
            else:
                yield OtherWayStep("other way", f"iteration {ev.iteration}/{ev.n_iterations} k={ev.k}",
                                   ev.timings["total"], iteration=ev.iteration, n_iterations=ev.n_iterations)
        p_yx, p_xy = back.maps  # that match's source is this one's target
        other, agreement = read_back(self.mesh_x, self.mesh_y, maps.xy, p_xy, self.isometry(), self.probe)
        kept = other_way_wins(conf.value, other.value, agreement)
        log.info("the other way: confidence %.2f against %.2f, agreement %.2f: %s kept", other.value, conf.value,
                 agreement, "that map" if kept else "this one")
        yield OtherWayDone("other way", f"confidence {other.value:.2f} against {conf.value:.2f}, agreement "
                                        f"{agreement:.2f}: {'the other way' if kept else 'this way'} kept",
                           time.perf_counter() - t, confidence=other, agreement=agreement, kept=kept)
        if not kept:
            return maps, conf
        C = self._fmap(p_xy, o.k)
        yield RunSelected("select", f"the other way kept (confidence {other.value:.2f})", 0.0, run=self.runs_done,
                          state=None, maps=(p_xy, p_yx), C=C, kind=OTHER_WAY_KIND)
        return _RunMaps(None, (p_xy, p_yx)), other

    def _maps_ready(self, detail, seconds, maps: "_RunMaps") -> MapsReady:
        p_xy, p_yx = maps.both() if self.inverse else (maps.xy, None)
        return MapsReady("maps", detail, seconds, p2p_xy=p_xy, p2p_yx=p_yx)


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


#: two runs whose maps agree at fewer than this share of the sample vertices are rivals (agreements are
#: bimodal: near 1 for two runs of one map, near 0.05 for a body and its turned copy)
RIVALS = 0.5
#: iterations of the bijective refinement that refine a given map (a warm start) into a candidate of its own:
#: as many as the presets' polish (on TOSCA cat0 -> cat6, run again from its automatic map, 93.6 % within 0.05:
#: 94.7 after 1, 95.1 after 3, 94.5 after 10; ad hoc)
REFINE_GIVEN = 3
#: the landmark misfit tells rival maps apart from this many landmarks on: distances to one or two points do
#: not fix a point of a surface (to two, a vertex and its mirror image across the line through them are alike),
#: and with one landmark it pointed the wrong way on SCAPE mesh021 -> mesh026 (0.0416 for the 36 %-right run
#: against 0.0453 for the 95 %-right map; ad hoc).  The landmarks' own start needs as many.
MISFIT_LANDMARKS = 3
#: a landmark start's runner-up (``Options.landmark_auto``): the automatic start, the landmarks pinned
AUTO_KIND = "automatic"
#: the orders :func:`run_rank_key` knows for confident runs past their orientation
RANK_BY = ("residual", "confidence")
#: how a landmark start's confident runs are ranked (:func:`run_rank_key`'s ``by``): "confidence", the more
#: confident, or "residual", the lower pullback residual (the automatic path's rule, stop 28).  Replayed on
#: the two runs of 83 landmark cells (16 pairs, 3 to 50 landmarks, stop 28), before ZoomOut: 80.8 / 96.0 %
#: within 0.025 / 0.05 against 80.5 / 95.7, and every class held out chose it on the others (TOSCA
#: david13 -> david12 from 3 to 10 landmarks: the automatic run, 0.91 and 95.9 %, over the landmarks' 0.83 and
#: 91.0 %, which has the lower residual).  End to end in BENCHMARKS.md, *Two starts*.
LANDMARK_RANK = "confidence"
#: the candidates' kinds beside "run": a warm start's given map refined, ZoomOut (from the run) refined
GIVEN_KIND = "map given, refined"
ZOOMOUT_KIND = "zoomout, refined"
#: where a landmark start's ZoomOut begins: "run", the run kept projected onto ZOOMOUT_K0 basis functions (ZoomOut
#: as a refinement of a map, its paper's use), or "landmarks", the landmarks' own 20 x 20 start (stops 18 to 22).
#: From the run, ZoomOut keeps what the run got right at the coarse scales and sharpens the rest
#: (BENCHMARKS.md, *Landmark starts*); from the landmarks, with k0 = 20, it lost ground at 0.05 where the run had
#: none to lose (gorilla14 -> gorilla8 from 3 landmarks: 95.4 against the run's 99.0)
ZOOMOUT_FROM = "run"
#: ZoomOut's first size from a map: pyFM's k_init (``bench.pyfm_zoomout``).  From the run's map at 20 on
#: gorilla14 -> gorilla8 (3 landmarks) ZoomOut ends at 95.0 % within 0.05, at 30 at 99.0 (ad hoc)
ZOOMOUT_K0 = 30
#: the ZoomOut candidate is kept unless the run is more confident by more than -ZOOMOUT_MARGIN; ZOOMOUT_SLACK bounds
#: its descriptor distance (at most 1 + ZOOMOUT_SLACK times the run's): infinite, no test.  Both are chosen leave one
#: class out by the mean of % within 0.025 and 0.05 (the two thresholds the landmark bars are set at), with
#: ``benchmarks/landmark_counts.py``'s grid (``zoomout_rules``).  Stop 31, on the 296 cells of the shipped landmark
#: start (50 pairs at 3 to 50 landmarks, and 46 cells on remeshed targets; every cell scores both candidates, so
#: the replay is exact), the margin alone: seven classes of eight choose -0.04 on the others (centaur -0.06); held
#: out 96.04 / 85.40 % within 0.05 / 0.025 against -0.01's 96.11 / 85.03 (BENCHMARKS.md, *The ZoomOut margin
#: chosen again*): 0.07 given back at 0.05 for 0.37 at 0.025, and 30 of the 50 pairs at or ahead of pyFM's ZoomOut
#: from 5 landmarks at both thresholds against 29.  -0.01 (stops 22 to 30) was chosen on 60 and then 191 cells.
#: With the 5000-vertex ZoomOut of stops 18 to 21 the rule was a margin of 0 and a slack of 0.02: its candidate
#: could look as confident and be far worse (a cat's, 81.0 % within 0.05 against 93.4), and only its descriptors
#: told; on every vertex the descriptor test no longer pays.
ZOOMOUT_MARGIN = -0.04
ZOOMOUT_SLACK = float("inf")
#: the descriptor map (``Options.landmark_fit``, pyFM's basin): ZoomOut from a 30 x 30 map fitted to descriptors,
#: refined; kept over the candidate kept before when its confidence is at least that one's plus FIT_MARGIN.  Chosen
#: leave one class out (stop 32, ``landmark_fit="wks"``, 112 cells: the 50 pairs at 5 and 10 landmarks, 12 remeshed
#: at 5; every cell scores every candidate, so the replay is exact): seven classes of eight choose 0.06 on the
#: others, cat 0.00; held out the mean of % within 0.025 and 0.05 is 89.74 against 89.55 without the candidate, and
#: no class loses.  The candidate is most often a little less precise than ZoomOut from the run and only as
#: confident, so a small margin keeps it in cells where it is worse (cat4 -> cat1 from 5: 92.6 % within 0.025
#: against 94.8); where the run and ZoomOut are both in the wrong basin it is clearly more confident (cat9 -> cat5
#: from 5: 0.81 against 0.73, 97.9 % within 0.05 against 82.7).  BENCHMARKS.md, *The descriptor map*.
FIT_KIND = "descriptor map, zoomout, refined"
FIT_MARGIN = 0.06
_PHASE_LABELS = {GIVEN_KIND: "the map given", ZOOMOUT_KIND: "ZoomOut", FIT_KIND: "the descriptor map"}


class _Final:
    """The final maps of a :func:`match_iter` stream, read as :func:`match` reads them."""

    def __init__(self):
        self.polished = self.state = self.C = None

    def feed(self, ev) -> None:
        if isinstance(ev, RunSelected):
            self.polished, self.C = ev.maps, ev.C
            self.state = self.state if ev.state is None else ev.state
        elif isinstance(ev, MapsReady):
            self.polished = (ev.p2p_xy, ev.p2p_yx)
        elif isinstance(ev, PolishStep):
            self.polished = (ev.state.p2p_xy, ev.state.p2p_yx)
        elif not isinstance(ev, Phase):
            self.state = ev

    @property
    def maps(self) -> tuple:
        """``(p2p_xy, p2p_yx)`` (copies); from the last iteration's state when no phase carried maps."""
        if self.polished is not None:
            return tuple(None if p is None else np.array(p) for p in self.polished)
        return self.state.maps()


OTHER_WAY_KIND = "the other way"


def zoomout_wins(conf_zoomout: float, conf_run: float, desc_zoomout: float, desc_run: float, margin: float,
                 slack: float) -> bool:
    """The keep rule of a landmark start's ZoomOut candidate (:meth:`_Matcher._zoomout_kept`), on its numbers alone:
    confidence higher by ``margin`` or more, descriptor distance at most ``1 + slack`` times the run's.  The
    benchmark replays it for other margins and slacks (``benchmarks/landmark_counts.py``)."""
    return conf_zoomout >= conf_run + margin and desc_zoomout <= (1 + slack) * desc_run


def read_back(mesh_x, mesh_y, this_xy, other_xy, isometry: IsometryProbe, orientation) -> tuple[Confidence, float]:
    """The map made the other way, read back as ``other_xy`` (source -> target), as :meth:`_Matcher.other_way` scores
    it: its confidence by this side's probes, and its agreement with ``this_xy`` at the isometry probe's samples."""
    conf = map_confidence(mesh_x, mesh_y, other_xy, isometry=isometry, orientation=orientation)
    return conf, map_agreement(mesh_y, this_xy, other_xy, isometry.samples)


def other_way_wins(conf_this: float, conf_other: float, agreement: float) -> bool:
    """Is the map made the other way (target to source, read back as source to target) kept over this one
    (:meth:`_Matcher.other_way`)?  When the two disagree (``agreement`` below :data:`RIVALS`: two readings of the
    pair, not two runs of one) and it is the more confident, both scored by the same probes of the source.

    A body turned front to back keeps its distances and its orientation, so both readings can look right from
    one side; the automatic start of the other side reads the shapes afresh (its own sign patterns, probes and
    runner-up starts), and between two people it found the right reading where this side's missed it
    (BENCHMARKS.md, *The other way*).  The benchmark replays this rule (``benchmarks/other_way.py``)."""
    return agreement < RIVALS and conf_other > conf_this


def is_rival(conf_other: float, conf_kept: float, margin: float = 0.0) -> bool:
    """Does another confident run's map, if it differs, lower the confidence of the map kept
    (:meth:`_Matcher.kept`)?  When it is at least as confident (``margin`` 0); the benchmark replays other margins
    (``benchmarks/effort_policy.py``, ``agreement_study``)."""
    return conf_other >= conf_kept - margin


def keep_run(keys: list, descriptors: list, agreement) -> int:
    """Which run to keep: the first by :func:`run_rank_key`, unless a confident run disagrees with it
    (``agreement(i, j)`` below :data:`RIVALS`); then, among it and its rivals, the one whose map keeps the
    multiscale descriptors best (:func:`~icskm_core.descriptors.descriptor_distance`, lower).

    Two confident runs that disagree are two readings of an ambiguous shape (a body and the same body
    turned front to back keep the same distances and orientation, and the turned one can be the smoother
    map); the descriptors are a cue independent of everything the runs were fitted and ranked by.
    Measured on every run of the development and stress pairs (``benchmarks/effort_policy.py``).
    """
    best = min(range(len(keys)), key=lambda i: keys[i])
    if keys[best].low:
        return best
    rivals = [i for i in range(len(keys)) if i != best and not keys[i].low and agreement(best, i) < RIVALS]
    return min([best] + rivals, key=lambda i: descriptors[i])


def run_rank_key(conf: Confidence, orientation: float, score: float | None, residual=None,
                 by: str = "residual") -> "_RunKey":
    """How runs are ranked (lower is better): confident first, then orientation kept, then among
    confident runs the lower pullback residual ``score`` (``residual()`` computes it when it is None and
    two runs are compared; ``by="confidence"``: the higher confidence, as :data:`LANDMARK_RANK` ranks a
    landmark start's runs), among unsure ones the higher confidence.  The one place the rule lives: the
    engine and ``benchmarks/effort_policy.py``'s replay both rank with it."""
    if by not in RANK_BY:
        raise ValueError(f"run_rank_key: by must be one of {RANK_BY}, not {by!r}")
    return _RunKey(conf, orientation < CONFIDENT, score, residual, "confidence" if conf.low else by)


class _RunKey:
    """A run's place in :func:`run_rank_key`'s order: ``(low, mirrored)``, then ``last()``, the residual or
    minus the confidence (``by``; an unsure run always by confidence)."""

    def __init__(self, conf: Confidence, mirrored: bool, score, residual, by: str):
        self.low, self.mirrored, self.value = conf.low, mirrored, conf.value
        self.score, self._residual, self.by = score, residual, by

    def last(self) -> float:
        if self.by == "confidence":
            return -self.value
        if self.score is None:
            self.score = self._residual()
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
    final = _Final()
    run = 0
    t_it = t_end = None
    landmark_info = None
    conf = None
    for ev in match_iter(mesh_x, mesh_y, options, inverse=inverse, **kwargs):
        final.feed(ev)
        if isinstance(ev, Phase):
            if isinstance(ev, AnchorsReady):
                check = ev.check
                landmark_info = {"count": len(check.misfit), "misfit": [round(float(m), 5) for m in check.misfit],
                                 "inconsistent": [int(r) for r in check.suspect.nonzero()[0]],
                                 "messages": check.messages()}
                timings["anchors"] = ev.seconds
            elif isinstance(ev, SpectrumReady):
                timings[f"spectrum_{ev.side}"] = ev.seconds
            elif isinstance(ev, InitDone) and ev.name == "init":
                timings["init"] = ev.seconds
                info = ev.info
            elif isinstance(ev, RunStarted):
                run = ev.run
            elif isinstance(ev, RunScored):
                row = {"run": ev.run, "seed": options.seed + ev.run} if ev.kind == "run" else {"run": ev.run}
                info.setdefault("restarts", []).append({**row, "kind": ev.kind, "pullback_residual": ev.score,
                                                        "orientation": ev.orientation, "confidence": ev.confidence.value,
                                                        "descriptor_distance": ev.descriptor,
                                                        "landmark_misfit": ev.misfit})
            elif isinstance(ev, ConfidenceReady):
                conf = ev.confidence
                timings["confidence"] = ev.seconds
            elif isinstance(ev, RunSelected):
                info["kept_run"] = ev.run
            elif isinstance(ev, MapsReady):
                timings["final_map"] = ev.seconds
            elif isinstance(ev, OtherWayDone):
                info["other_way"] = {"confidence": ev.confidence.value, "agreement": ev.agreement, "kept": ev.kept}
            elif ev.name in ("zoomout", "other way"):
                key = ev.name.replace(" ", "_")
                timings[key] = timings.get(key, 0.0) + ev.seconds
            elif isinstance(ev, PolishStep):
                timings[ev.name] = timings.get(ev.name, 0.0) + ev.seconds  # "polish", or "refine" (a candidate)
            if isinstance(ev, (SpectrumReady, AnchorsReady)) or ev.name == "init":
                t_it = time.perf_counter()
            elif (isinstance(ev, (RunSelected, MapsReady, PolishStep)) or ev.name == "zoomout") and t_end is None:
                t_end = time.perf_counter() - ev.seconds  # the iterations (and the scoring of restarts) ended here
        else:
            entry = {"iteration": ev.iteration, "k": ev.k, "distortion": ev.distortion,
                     "n_pairs": ev.n_pairs, "seconds": ev.timings["total"]}
            if options.restarts > 1 or run > 0:
                entry["run"] = run
            history.append(entry)
        if progress is not None:
            progress(ev)
    timings["iterations"] = (t_end if t_end is not None else time.perf_counter()) - t_it
    state = final.state
    if final.polished is not None:
        p2p_xy, p2p_yx = final.maps
    else:
        t = time.perf_counter()
        p2p_xy, p2p_yx = state.maps() if inverse else (np.array(state.p2p_xy), None)
        timings["final_map"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t0
    clean_info = dict(info)
    if landmark_info is not None:
        clean_info["landmarks"] = landmark_info
    return MatchResult(p2p_xy, p2p_yx, np.array(state.C if final.C is None else final.C), history, timings, options,
                       clean_info, conf)
