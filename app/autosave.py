"""The session autosaved after each landmark edit and each run, and offered back after a crash.

``<user data>/icskm-studio/autosave.icskm`` is the session
(:mod:`app.sessions`); ``running.lock`` holds the process id of the studio
that writes it and is removed when the window closes.  A studio that finds
a lock whose process is gone (a crash, a kill, a power cut) and an
autosave offers to open it.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

log = logging.getLogger(__name__)

SESSION, LOCK = "autosave.icskm", "running.lock"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
        return True
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True


class Autosave:
    def __init__(self, window, folder: Path | None):
        self.w = window
        self.folder = None if folder is None else Path(folder)
        self.saves = 0

    @property
    def path(self) -> Path | None:
        return None if self.folder is None else self.folder / SESSION

    def crashed_before(self) -> bool:
        """A previous studio ended without closing its window, and left an autosave."""
        if self.folder is None or not (self.folder / LOCK).exists() or not self.path.exists():
            return False
        try:
            pid = int((self.folder / LOCK).read_text().strip() or 0)
        except (OSError, ValueError):
            return True
        return pid != os.getpid() and not _alive(pid)

    def start(self) -> None:
        if self.folder is None:
            return
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            if self.crashed_before() and self.w.confirm("The studio did not close properly last time. "
                                                        "Open the session it autosaved?"):
                self.w.open_session(self.path)
            (self.folder / LOCK).write_text(str(os.getpid()))
        except OSError as exc:
            log.warning("no autosave in %s: %s", self.folder, exc)
            self.folder = None
            return
        self.w.session.subscribe(lambda event, _payload: event == "landmarks" and self.save())
        self.w.run_finished.connect(self.save)
        self.w.destroyed.connect(lambda *_: self.stop())
        from qtpy import QtWidgets

        app = QtWidgets.QApplication.instance()
        if app is not None:
            app.aboutToQuit.connect(self.stop)

    def save(self) -> None:
        s = self.w.session
        if self.folder is None or s.source is None or s.target is None:
            return
        from .sessions import save_session

        try:
            save_session(self.path, s, self.w.cameras.state())
            self.saves += 1
        except Exception as exc:  # noqa: BLE001 - never lose the edit because the autosave failed
            log.warning("autosave to %s failed: %s", self.path, exc)

    def stop(self) -> None:
        """A clean end: no crash to offer back next time."""
        if self.folder is not None:
            try:
                (self.folder / LOCK).unlink(missing_ok=True)
            except OSError:
                pass
