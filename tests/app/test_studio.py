"""Studio smoke tests under a virtual display (Xvfb)."""

import os

import numpy as np
import pytest

pytestmark = pytest.mark.gui

if not os.environ.get("DISPLAY"):
    pytest.skip("no X display (run the suite through scripts/test, which starts Xvfb)", allow_module_level=True)

from app.model import Session, demo_paths  # noqa: E402
from app.window import StudioWindow  # noqa: E402


@pytest.fixture
def window(qtbot):
    s = Session()
    src, tgt, lm = demo_paths()
    s.load("source", src)
    s.load("target", tgt)
    s.load_landmarks(lm)
    from dataclasses import replace

    s.options = replace(s.options, iters=6, k=40, k_start=10)
    w = StudioWindow(s)
    w.quiet_dialogs = True
    qtbot.addWidget(w)
    w.show()
    yield w
    w.close()


def test_run_on_demo_pair_updates_every_iteration(window, qtbot):
    with qtbot.waitSignal(window.run_finished, timeout=60000):
        window.start_run()
    assert window.updates == 6
    assert len(window.session.history) == 6
    p = window.session.p2p_xy
    assert (p == np.arange(len(p))).mean() > 0.5  # identical vertex order: ground truth is the identity


def test_bad_file_keeps_session(window, tmp_path):
    bad = tmp_path / "bad.off"
    bad.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n")
    before = window.session.source
    assert not window.load("source", bad)
    assert window.session.source is before
    assert "out of range" in window.last_error


def test_cameras_are_linked(window):
    assert window.view_source.renderer.camera is window.view_target.renderer.camera
