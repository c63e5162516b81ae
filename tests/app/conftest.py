"""The studio's test window: the demo pair with its landmarks, short runs, no dialogs."""

from dataclasses import replace

import pytest


def demo_session(landmarks: bool = True, autosave=None):
    from app.model import Session, demo_paths

    s = Session(autosave_path=autosave)
    src, tgt, lm = demo_paths()
    s.load("source", src)
    s.load("target", tgt)
    if landmarks:
        s.load_landmarks(lm)
    s.options = replace(s.options, iters=6, k=40, k_start=10)
    return s


@pytest.fixture
def window(qtbot):
    from app.window import StudioWindow

    w = StudioWindow(demo_session())
    w.quiet_dialogs = True
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    yield w
    w.close()
