"""The studio's long work, as generators of typed events, and a process to run them in.

The events are the dataclasses of :mod:`app.events`: :class:`Progress`,
:class:`MapFrame` (every frame's maps with their quality and error maps),
:class:`Evaluation`, :class:`ConfidenceReady`, :class:`LandmarkReport`,
:class:`SymmetryStep`, :class:`SymmetryDone`, and, from
:class:`EngineProcess`, :class:`EngineFailure` when the engine dies or
raises: a failure is an event like any other, never an exception out of
the relaying thread (superqt's worker swallows a ``RuntimeError`` from its
generator without emitting ``finished``, which left the window busy for
good).  This module imports neither Qt nor VTK.

:class:`EngineProcess` runs such a generator in a separate process and
yields its events back.  Some of the engine's numpy calls hold Python's
GIL for a long stretch (the fancy indexing of the per-iteration dense maps,
mesh checks): run in a thread, david0 -> david12 stalled another thread of
the same process for up to 0.2 s at a time (measured without the GUI).  In
a process of its own the engine cannot stall the GUI thread; the thread
relaying the events only waits on a pipe.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from .events import (ConfidenceReady, EngineFailure, Evaluation, LandmarkReport, MapFrame, Progress, SymmetryDone,
                     SymmetryStep)

log = logging.getLogger(__name__)

__all__ = ["frame_count", "iteration_label", "match_events", "symmetry_events", "EngineProcess", "EngineFailure"]


def frame_count(opts) -> int:
    """Frames a match is planned to show: every iteration of every run, the kept run (with restarts), the polish.
    More runs can follow (adaptive effort; a warm start's landmark run and its given map refined): their frames come
    after, numbered on."""
    return opts.restarts * opts.iters + (opts.restarts > 1) + opts.polish


def iteration_label(opts, run: int, iteration: int) -> str:
    """What a frame of run ``run`` (0-based), iteration ``iteration`` (1-based) shows, for the status line."""
    label = f"iteration {iteration}/{opts.iters}"
    if opts.restarts > 1 or run > 0:
        label += f" of run {run + 1}" + (f"/{opts.restarts}" if run < opts.restarts and opts.restarts > 1 else "")
    return label


class _Frames:
    """Turns the maps of each frame into a :class:`MapFrame` with its quality and error maps."""

    def __init__(self, source, target, opts, truth):
        from icskm_core.distortion import LocalStretch

        self.source, self.opts, self.truth = source, opts, truth
        self.n = frame_count(opts)  # planned; more runs number on
        self.shown = 0
        self.stretch = LocalStretch(target.V, target.area)
        self.bound = None  # geodesic distances on the source, once the truth is known (after the init)
        self.t0 = time.perf_counter()

    def start_error_map(self):
        from icskm_core.geodesic import AnchorBound

        self.bound = AnchorBound(self.source.V, self.source.F)

    def __call__(self, label, distortion, p2p_xy, p2p_yx, elapsed=None) -> MapFrame:
        self.shown += 1
        quality = self.stretch(self.source.V, self.source.area, p2p_yx)
        error = None
        if self.bound is not None:
            # target vertex y is shown with the source's texture at p2p_yx[y]; its true match is truth_yx[y]
            error = self.bound.between(p2p_yx, self.truth[1]) / np.sqrt(self.source.area)
        return MapFrame(self.shown, max(self.n, self.shown), label, float(distortion), p2p_xy, p2p_yx,
                        time.perf_counter() - self.t0 if elapsed is None else elapsed, quality, error)


def match_events(source, target, opts, pairs, init, truth=None, evaluate=False):
    """Run ICSKM on (source, target); yield the window's events (:mod:`app.events`).

    ``truth``: ``(truth_xy, truth_yx)``, the true match of every source and target vertex, or None;
    with it every frame has an error map, and ``evaluate`` adds the protocol's figures at the end.
    """
    from icskm_core import match_iter
    from icskm_core import pipeline as P
    from icskm_core.evaluate import ProtocolSamples, geodesic_errors, summarise
    from icskm_core.icskm import IterationState, maps_from_C

    spectra, landmark_anchors = [], []
    frames = _Frames(source, target, opts, truth)
    last_distortion, last_map, run = float("nan"), None, 0
    for ev in match_iter(source, target, opts, landmarks=pairs if len(pairs) else None, init=init):
        if isinstance(ev, IterationState):
            if len(spectra) == 2:  # the display needs every iteration's dense maps: the fast search
                p2p_xy, p2p_yx = maps_from_C(np.asarray(ev.C), spectra[0].evecs, spectra[1].evecs, method="ivf",
                                             anchors=landmark_anchors[0] if landmark_anchors else None)
            else:
                p2p_xy, p2p_yx = ev.maps()
            last_distortion, last_map = ev.distortion, p2p_xy
            yield frames(iteration_label(opts, run, ev.iteration), ev.distortion, p2p_xy, p2p_yx, ev.elapsed)
            continue
        if isinstance(ev, P.RunSelected):  # the kept run's maps come back as a frame of their own
            last_distortion = last_distortion if ev.state is None else ev.state.distortion
            last_map = ev.maps[0]
            yield Progress(ev.name, f"{ev.name}: {ev.detail}")
            yield frames("the best run kept" if ev.state is not None else f"{ev.kind}, kept", last_distortion, *ev.maps)
        elif isinstance(ev, P.PolishStep):  # both maps refined on every vertex
            last_map = ev.state.p2p_xy
            yield frames(f"{ev.name} {ev.detail}", last_distortion, ev.state.p2p_xy, ev.state.p2p_yx)
        elif isinstance(ev, P.ConfidenceReady):
            yield ConfidenceReady(ev.confidence)
        elif isinstance(ev, P.AnchorsReady):  # which landmark pairs disagree with the others (icskm_core.anchors)
            landmark_anchors.append(ev.anchors)  # every frame's maps go through the landmarks
            yield Progress(ev.name, f"{ev.name}: {ev.detail}")
            yield LandmarkReport(ev.anchors.pairs, ev.check)
        else:
            if isinstance(ev, P.SpectrumReady):
                spectra.append(ev.spectrum)
            elif isinstance(ev, P.RunStarted):
                run = ev.run
            yield Progress(ev.name, f"{ev.name}: {ev.detail}")
            if isinstance(ev, P.InitDone) and truth is not None and frames.bound is None:
                yield Progress("error map", "error map: geodesic distances from 256 anchors on the source")
                frames.start_error_map()
    if evaluate and truth is not None and last_map is not None:
        # the benchmark's figure for the map shown: geodesic error at 1024 evenly spread samples
        yield Progress("evaluation", "evaluating: geodesic error at 1024 samples")
        pts = ProtocolSamples.for_mesh(source).points
        yield Evaluation(summarise(geodesic_errors(target, last_map, truth[0][pts], pts)))


def symmetry_events(mesh):
    """Compute the self-map of ``mesh``; yield progress, steps and finally :class:`SymmetryDone`."""
    from icskm_core.icskm import IterationState
    from icskm_core.symmetry import SymmetryResult, symmetry_iter

    for ev in symmetry_iter(mesh):
        if isinstance(ev, SymmetryResult):
            yield SymmetryDone(ev)
        elif isinstance(ev, IterationState):
            yield SymmetryStep(ev.iteration, ev.n_iterations)
        else:
            yield Progress(ev.name, f"symmetry {ev.name}: {ev.detail}")


HINT_DIED = ("The system may have run out of memory: try fewer eigenfunctions (k), fewer samples, "
             "or a smaller mesh; Run starts a new engine")
HINT_RAISED = "The details are in the log; Run starts a new engine"


def failure_of_exit(returncode: int | None) -> EngineFailure:
    """The failure of a process that ended with ``returncode`` (negative: a signal)."""
    import signal

    if returncode is not None and returncode < 0:
        try:
            how = f"was killed by {signal.Signals(-returncode).name}"
        except ValueError:
            how = f"was killed by signal {-returncode}"
    else:
        how = f"stopped (exit code {returncode})"
    return EngineFailure("died", f"the engine process {how} before the run ended", HINT_DIED)


def failure_of_exception(exc: BaseException) -> EngineFailure:
    from icskm_core.errors import InputError

    if isinstance(exc, InputError):
        return EngineFailure("input", str(exc), "Nothing was changed; fix the input and run again")
    if isinstance(exc, MemoryError):
        return EngineFailure("died", "the engine ran out of memory", HINT_DIED)
    log.error("the engine raised %s: %s", type(exc).__name__, exc)
    return EngineFailure("raised", f"the engine failed: {type(exc).__name__}: {exc}", HINT_RAISED)


ENGINE_NICE = 5  # the engine's scheduling priority below the GUI's (``ICSKM_ENGINE_NICE`` overrides)


def _lower_priority() -> None:
    """Yield the CPU to the GUI process when both want it (Unix ``nice``; elsewhere nothing).

    Without a GPU, a view renders on the CPU (Mesa's llvmpipe splits a frame over one thread per
    core), so a render that shares its cores with the engine at the same priority takes up to twice
    as long.  A niced engine loses almost nothing to the GUI, idle between updates; but beside other
    work at normal priority it gets a smaller share of the machine (at nice 10, a 4-iteration demo run
    took over a minute beside four benchmark processes), hence a mild 5.
    """
    import os

    if hasattr(os, "nice"):
        try:
            os.nice(int(os.environ.get("ICSKM_ENGINE_NICE", ENGINE_NICE)))
        except (OSError, ValueError):
            log.warning("could not lower the engine's priority")


def _serve() -> None:
    """The engine process (``python -m app.engine``): read ``(fn, args)``, send every event of ``fn(*args)``
    as a pickle, then ``("done",)`` or ``("raised", exc)``."""
    import pickle
    import sys

    from icskm_core.subprocess_io import protocol_stream

    out = protocol_stream()
    _lower_priority()
    fn, args = pickle.load(sys.stdin.buffer)

    def send(msg):
        pickle.dump(msg, out, protocol=pickle.HIGHEST_PROTOCOL)
        out.flush()

    try:
        for ev in fn(*args):
            send(("event", ev))
        send(("done",))
    except BaseException as exc:  # noqa: BLE001 - every failure goes back to the window
        try:
            send(("raised", exc))
        except Exception:  # an exception that does not pickle: its text
            send(("raised", RuntimeError(f"{type(exc).__name__}: {exc}")))


class EngineProcess:
    """``fn(*args)`` (a generator function of this module) run in a process of its own.

    Iterate over :meth:`events` (from a worker thread): it yields the
    generator's events as they arrive, ends with an :class:`EngineFailure`
    when the generator raised or the process died, and ends the process
    when closed early.  :meth:`stop` ends it from any thread; after it
    :meth:`events` returns at once, without a failure.

    Its BLAS gets one thread fewer than the machine's cores
    (``ICSKM_ENGINE_THREADS`` overrides), so that the GUI thread always
    finds a core.  A plain ``python -m app.engine`` subprocess
    (:mod:`icskm_core.subprocess_io`): a spawned one would import the
    caller's ``__main__`` again (a script without a main guard would start a
    second studio).
    """

    def __init__(self, fn, *args):
        import os
        import pickle

        from icskm_core.subprocess_io import start_child

        # one core stays with the GUI (its renders are software-rasterised on machines without a GPU)
        threads = os.environ.get("ICSKM_ENGINE_THREADS") or max(1, (os.cpu_count() or 1) - 1)
        self._proc = start_child("app.engine", blas_threads=threads)
        self._stopped = False
        self._request = pickle.dumps((fn, args), protocol=pickle.HIGHEST_PROTOCOL)

    def events(self):
        import pickle

        try:
            try:  # here, in the worker thread: the pipe takes the meshes only once the process has started
                self._proc.stdin.write(self._request)
                self._proc.stdin.close()
            except (BrokenPipeError, OSError):
                pass  # the process died at start: the read below says so
            while True:
                try:
                    msg = pickle.load(self._proc.stdout)
                except (EOFError, OSError, ValueError, pickle.UnpicklingError):
                    if self._stopped:
                        return  # cancelled: the events so far stand
                    try:
                        self._proc.wait(timeout=5)
                    except Exception:  # noqa: BLE001 - still alive after its pipe broke: end it
                        self._proc.kill()
                    yield failure_of_exit(self._proc.returncode)
                    return
                if msg[0] == "event":
                    yield msg[1]
                elif msg[0] == "raised":
                    yield failure_of_exception(msg[1])
                    return
                else:
                    return
        finally:
            self.stop()
            try:
                self._proc.wait(timeout=5)
            finally:
                self._proc.stdout.close()

    @property
    def pid(self) -> int:
        return self._proc.pid

    @property
    def running(self) -> bool:
        """The process is alive."""
        return self._proc.poll() is None

    def stop(self) -> None:
        """End the process now (from any thread); :meth:`events` then returns."""
        self._stopped = True
        if self._proc.poll() is None:
            self._proc.kill()


if __name__ == "__main__":
    _serve()
