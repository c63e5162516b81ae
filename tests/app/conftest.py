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


def shown_window(qtbot, session):
    """A studio window on ``session``, shown and exposed, dialogs off."""
    from app.window import StudioWindow

    w = StudioWindow(session)
    w.quiet_dialogs = True
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    return w


@pytest.fixture
def window(qtbot):
    w = shown_window(qtbot, demo_session())
    yield w
    w.close()


@pytest.fixture
def large_window(qtbot, tmp_path):
    """A window on two meshes over app.lod.LOD_MIN_TRIANGLES (81,920 triangles each): they get stand-ins."""
    from app.lod import LOD_MIN_TRIANGLES
    from app.model import Session
    from icskm_core.mesh import write_off
    from icskm_core.shapes import bend, icosphere

    V, F = icosphere(6)
    assert len(F) >= LOD_MIN_TRIANGLES
    write_off(tmp_path / "a.off", V, F)
    write_off(tmp_path / "b.off", bend(V, 0.5), F)
    s = Session()
    s.load("source", tmp_path / "a.off")
    s.load("target", tmp_path / "b.off")
    w = shown_window(qtbot, s)
    yield w
    w.close()
