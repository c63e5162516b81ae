"""A run from the window's side: start it from the panel's options, show its events, end it.

:class:`RunControl` turns the engine's events (:mod:`app.events`) into
session changes (maps, confidence, landmark check, evaluation) and status
text; the :class:`app.runner.Runner` carries them across threads.
"""

from __future__ import annotations

import numpy as np

from icskm_core import InputError

from . import events as ev
from .engine import frame_count, match_events, symmetry_events

#: above this many vertices the studio asks before starting a run
LARGE_MESH = 100_000


class RunControl:
    def __init__(self, window, runner):
        self.w, self.runner = window, runner
        self.failure = None  # the last run's EngineFailure, if it failed
        self._run_status = ""
        runner.event.connect(self.on_event)
        runner.finished.connect(self._on_finished)

    def _busy(self, busy: bool):
        self.w.run_panel.set_busy(busy)
        self.w.view_panel.symmetry_button.setEnabled(not busy)

    def start_match(self):
        s = self.w.session
        if self.runner.busy:
            return
        if s.source is None or s.target is None:
            self.w.show_error("load a source and a target mesh first")
            return
        try:
            opts = self.w.run_panel.options()
        except ValueError as exc:
            self.w.show_error(f"bad parameter: {exc}")
            return
        if max(s.source.n_vertices, s.target.n_vertices) > LARGE_MESH and not self.w.confirm(
                "These meshes are large: the eigen-decomposition alone can take minutes. Start?"):
            return
        s.options, self.w.last_error, self.failure = opts, None, None
        pairs = s.landmark_array()
        init = "landmarks" if len(pairs) >= 3 else "auto"
        if s.p2p_xy is not None and len(s.p2p_xy) == s.source.n_vertices:
            init = np.array(s.p2p_xy)  # warm start from the map shown
        s.set_report(confidence=None, evaluation=None)
        self.w.progress.setRange(0, frame_count(opts))
        self.w.progress.setValue(0)
        self._busy(True)
        self.w.status.setText("computing spectra...")
        self.w.views.run_lod(True)
        self.runner.start("match", match_events, s.source, s.target, opts, pairs, init, s.truth(), self.w.evaluate_runs)

    def start_symmetry(self):
        s = self.w.session
        if self.runner.busy:
            return
        if s.source is None:
            self.w.show_error("load a source mesh first")
            return
        self.w.last_error, self.failure = None, None
        self._busy(True)
        self.w.status.setText("symmetry: computing the spectrum...")
        self.w.progress.setRange(0, 1)
        self.runner.start("symmetry", symmetry_events, s.source)

    def cancel(self):
        if self.runner.busy:
            self.runner.cancel()
            self.w.status.setText("cancelling...")

    def on_event(self, e):
        """One event of the engine (:mod:`app.events`), on the GUI thread."""
        s = self.w.session
        if isinstance(e, ev.MapFrame):
            s.set_result(e.p2p_xy, e.p2p_yx, e.frame, e.distortion, e.elapsed, e.quality, e.error)
            if e.n_frames > self.w.progress.maximum():  # a run more than planned (adaptive effort)
                self.w.progress.setMaximum(e.n_frames)
            self.w.progress.setValue(e.frame)
            eta = e.elapsed / e.frame * (e.n_frames - e.frame)
            self._run_status = f"{e.label}  distortion {e.distortion:.3e}  elapsed {e.elapsed:.1f}s"
            self.w.status.setText(f"{self._run_status}  ETA {eta:.1f}s")
            if self.w.frames_dir is not None:
                self.w.frames_dir.mkdir(parents=True, exist_ok=True)
                self.w.screenshot(self.w.frames_dir / f"frame_{e.frame:03d}.png")
                self.w.frame_rendered.emit(e.frame)
        elif isinstance(e, ev.Progress):
            self.w.status.setText(e.text + ("..." if self.runner.kind == "match" else ""))
        elif isinstance(e, ev.ConfidenceReady):
            s.set_report(confidence=e.confidence)
        elif isinstance(e, ev.LandmarkReport):
            s.set_report(landmark_check=(np.asarray(e.pairs), e.check))
        elif isinstance(e, ev.Evaluation):
            s.set_report(evaluation=e)
            self.w.status.setText(self._run_status + "\n" + e.line())
        elif isinstance(e, ev.SymmetryStep):
            self.w.progress.setRange(0, e.n_iterations)
            self.w.progress.setValue(e.iteration)
            self.w.status.setText(f"symmetry: refinement {e.iteration}/{e.n_iterations}")
        elif isinstance(e, ev.SymmetryDone):
            self.show_symmetry(e.result)
        elif isinstance(e, ev.EngineFailure):
            self.failure = e
            self.w.show_error(e.text())
        elif isinstance(e, BaseException):
            self.w.show_error(str(e) if isinstance(e, InputError) else f"run failed: {e!r}")

    def show_symmetry(self, result):
        self.w.session.set_symmetry(result)
        self.w.session.colour_mode = "symmetry"
        self.w.views.show_symmetry(result)
        self.w.status.setText(f"symmetry: orientation {result.orientation:+.2f} (-1 = reversing), {len(result.axis)} axis "
                            f"vertices (red), {result.info['timings']['total']:.1f}s")

    def _on_finished(self, kind: str):
        self._busy(False)
        if kind == "symmetry":
            self.w.symmetry_finished.emit()
            return
        self.w.views.run_lod(False)
        s = self.w.session
        if self.failure is not None:
            kept = "; the last map is kept" if s.frames else ""
            self.w.status.setText(f"run failed: {self.failure.text()}{kept}")
        elif self.w.last_error is None:
            n = len(s.frames)
            done = n and s.confidence is not None  # the match's last phase came: it was not cancelled
            text = self._run_status + ("  done" if done else "  cancelled: last map kept")
            if s.evaluation is not None:
                text += "\n" + s.evaluation.line()
            if s.confidence is not None and done:
                text += "\n" + s.confidence.line()
            self.w.status.setText(text if n else "stopped before the first iteration")
        self.w.view_panel.arm_replay(s.frames)
        self.w.run_finished.emit()
