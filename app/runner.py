"""Runs the engine off the GUI thread: one launch path for a match and for a symmetry.

A :class:`Runner` starts an :class:`app.engine.EngineProcess` and relays its
events (:mod:`app.events`) from a superqt worker thread to the GUI thread as
its ``event`` signal; ``finished`` comes once per run, however it ends (done,
cancelled, the engine dead or frozen).
"""

from __future__ import annotations

import logging
import time

from qtpy import QtCore
from superqt.utils import thread_worker

from .engine import EngineProcess

log = logging.getLogger(__name__)

#: seconds after Cancel within which the window is ready again, whatever the engine does
CANCEL_WITHIN = 2.0


class Runner(QtCore.QObject):
    event = QtCore.Signal(object)
    finished = QtCore.Signal(str)  # the kind of run that ended: "match" or "symmetry"

    def __init__(self, parent=None):
        super().__init__(parent)
        self.worker = None
        self.engine: EngineProcess | None = None
        self.kind = ""
        self.started_at = 0.0

    @property
    def busy(self) -> bool:
        return self.worker is not None

    def start(self, kind: str, fn, *args) -> bool:
        """Run ``fn(*args)`` (a generator function of :mod:`app.engine`) in an engine process."""
        if self.worker is not None:
            return False
        self.kind = kind
        self.engine = EngineProcess(fn, *args)

        @thread_worker
        def work(engine=self.engine):
            yield from engine.events()

        worker = work()
        worker.yielded.connect(self.event.emit)
        worker.errored.connect(lambda exc: self.event.emit(exc))
        worker.finished.connect(lambda w=worker: self._done(w))
        self.worker = worker
        self.started_at = time.perf_counter()
        worker.start()
        return True

    def cancel(self) -> None:
        """End the engine now; the last map shown stays."""
        if self.worker is None:
            return
        self.worker.quit()
        if self.engine is not None:
            self.engine.stop()
        # the relay ends as soon as the killed process's pipe closes; should it not, the window
        # does not wait for it: ready again within CANCEL_WITHIN seconds whatever the engine does
        worker = self.worker
        QtCore.QTimer.singleShot(int(1000 * CANCEL_WITHIN), lambda: self._abandon(worker))

    def _abandon(self, worker) -> None:
        """The worker a Cancel asked to stop has not finished: let it go, and be ready again."""
        if self.worker is not worker:
            return
        log.warning("the engine's relay did not end within %.0f s of Cancel: abandoned", CANCEL_WITHIN)
        for sig in (worker.yielded, worker.errored, worker.finished):
            try:
                sig.disconnect()
            except (RuntimeError, TypeError):
                pass
        if self.engine is not None:
            self.engine.stop()
        self._done(worker)

    def _done(self, worker) -> None:
        if self.worker is not worker:
            return
        self.worker = None
        self.engine = None
        self.finished.emit(self.kind)

    def shutdown(self) -> None:
        """The window closes: end the engine."""
        if self.worker is not None:
            self.worker.quit()
            if self.engine is not None:
                self.engine.stop()
