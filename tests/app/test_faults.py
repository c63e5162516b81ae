"""The studio keeps working when its engine fails (issue 20): the real window under Xvfb, real kills."""

import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.gui

if not os.environ.get("DISPLAY"):
    pytest.skip("no X display (run the suite through scripts/test, which starts Xvfb)", allow_module_level=True)

from PySide6 import QtCore  # noqa: E402

from app.model import Session, demo_paths  # noqa: E402
from app.runner import CANCEL_WITHIN  # noqa: E402
from app.window import StudioWindow  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def _ready(w) -> bool:
    return w.run_button.isEnabled() and not w.cancel_button.isEnabled() and not w.runner.busy


def _kill_engine(w):
    os.kill(w.runner.engine.pid, signal.SIGKILL)  # as the out-of-memory killer would


def _run_to_end(w, qtbot):
    # from the map shown: its run, with 3 landmarks or more the landmarks' own run too, the map shown refined,
    # and the one kept
    from icskm_core.pipeline import REFINE_GIVEN

    warm = w.session.p2p_xy is not None
    runs = 2 if warm and len(w.session.landmark_array()) >= 3 else 1
    with qtbot.waitSignal(w.run_finished, timeout=60000):
        qtbot.mouseClick(w.run_button, QtCore.Qt.MouseButton.LeftButton)
    assert w.failure is None and len(w.session.frames) == runs * 6 + (REFINE_GIVEN + 1 if warm else 0)
    assert "done" in w.status.text() and "confidence" in w.status.text(), w.status.text()


@pytest.mark.parametrize("when", ["preparation", "iterations", "final map"])
def test_a_killed_engine_is_reported_and_run_works_again(window, qtbot, when):
    w = window
    killed = {"done": False}

    def kill_at_last_frame(event, payload):
        if event == "map" and payload == 6 and not killed["done"]:
            killed["done"] = True
            _kill_engine(w)  # the engine is now on the final maps, the confidence and the evaluation

    if when == "final map":
        w.session.subscribe(kill_at_last_frame)
    with qtbot.waitSignal(w.run_finished, timeout=60000):
        qtbot.mouseClick(w.run_button, QtCore.Qt.MouseButton.LeftButton)
        if when == "preparation":
            qtbot.waitUntil(lambda: w.runner.engine is not None and w.runner.engine.running, timeout=10000)
            _kill_engine(w)
        elif when == "iterations":
            qtbot.waitUntil(lambda: len(w.session.frames) >= 2, timeout=60000)
            _kill_engine(w)
    assert _ready(w)
    assert w.failure is not None and w.failure.kind == "died", w.status.text()
    assert "SIGKILL" in w.status.text() and "fewer eigenfunctions" in w.status.text()
    if when != "preparation":
        assert w.session.p2p_xy is not None and "last map is kept" in w.status.text()
    _run_to_end(w, qtbot)  # a new engine, at once


def test_an_input_error_inside_the_engine_is_reported(window, qtbot):
    from icskm_core.mesh import Mesh

    # the window refuses such a mesh at load; set on the model directly, it is input only the engine refuses
    V = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0.0]])
    window.session.target = Mesh(V, np.array([[0, 1, 2], [1, 2, 3]]), name="flat")
    window.session.landmarks = type(window.session.landmarks)()
    with qtbot.waitSignal(window.run_finished, timeout=60000):
        window.start_run()
    assert _ready(window) and window.failure.kind == "input" and "zero surface area" in window.status.text()


def test_an_exception_inside_the_engine_is_reported(window, qtbot, monkeypatch):
    import app.engine
    import app.runs

    # a generator that raises in the engine process (a real exception there, named in the window)
    monkeypatch.setattr(app.runs, "match_events", app.engine.symmetry_events)
    with qtbot.waitSignal(window.run_finished, timeout=60000):
        window.start_run()
    assert _ready(window) and window.failure.kind == "raised" and "TypeError" in window.status.text()


def test_cancel_always_ends_within_two_seconds(window, qtbot):
    w = window
    qtbot.mouseClick(w.run_button, QtCore.Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: w.runner.engine is not None and w.runner.engine.running, timeout=10000)
    os.kill(w.runner.engine.pid, signal.SIGSTOP)  # a frozen engine: not even reading its pipe
    t = time.perf_counter()
    with qtbot.waitSignal(w.run_finished, timeout=int(1000 * (CANCEL_WITHIN + 1))):
        qtbot.mouseClick(w.cancel_button, QtCore.Qt.MouseButton.LeftButton)
        qtbot.mouseClick(w.cancel_button, QtCore.Qt.MouseButton.LeftButton)  # a second Cancel changes nothing
    assert time.perf_counter() - t <= CANCEL_WITHIN + 0.5
    assert _ready(w)
    _run_to_end(w, qtbot)


def test_twenty_run_cancel_cycles_leak_nothing(window, qtbot):
    import psutil

    w = window
    me = psutil.Process()
    _run_to_end(w, qtbot)
    rss0 = me.memory_info().rss
    for _ in range(20):
        with qtbot.waitSignal(w.run_finished, timeout=30000):
            qtbot.mouseClick(w.run_button, QtCore.Qt.MouseButton.LeftButton)
            qtbot.wait(150)
            qtbot.mouseClick(w.cancel_button, QtCore.Qt.MouseButton.LeftButton)
        assert _ready(w)
    qtbot.wait(500)
    def engine_alive(p):
        try:  # a dead child not yet reaped (a zombie) runs nothing: not a leak
            return p.status() != psutil.STATUS_ZOMBIE and "app.engine" in " ".join(p.cmdline())
        except (psutil.ZombieProcess, psutil.NoSuchProcess):
            return False

    engines = [p for p in me.children(recursive=True) if engine_alive(p)]
    assert len(engines) == 0, engines
    assert QtCore.QThreadPool.globalInstance().activeThreadCount() == 0  # no relay thread left behind
    assert me.memory_info().rss <= 1.1 * rss0, (me.memory_info().rss, rss0)


def test_closing_the_window_during_a_run_never_hangs(qtbot):
    s = Session()
    src, tgt, _ = demo_paths()
    s.load("source", src)
    s.load("target", tgt)
    s.options = replace(s.options, iters=200, k=40, k_start=10)
    w = StudioWindow(s)
    w.quiet_dialogs = True
    w.show()
    qtbot.waitExposed(w)
    w.start_run()
    qtbot.waitUntil(lambda: len(w.session.frames) >= 1, timeout=60000)
    engine = w.runner.engine
    t = time.perf_counter()
    w.close()
    qtbot.waitUntil(lambda: not engine.running, timeout=5000)  # the engine is gone with the window
    assert time.perf_counter() - t < 5


def test_export_to_a_folder_that_cannot_be_written(window, qtbot, tmp_path):
    _run_to_end(window, qtbot)
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    assert not window.export_map(blocker / "map.txt")
    assert "cannot write here" in window.status.text()
    assert window.export_frames(blocker / "frames") == 0
    assert "cannot write here" in window.status.text()
    assert blocker.read_text() == "not a folder"


def test_a_mesh_file_that_disappears_after_loading_still_runs(window, qtbot, tmp_path):
    import shutil

    src = tmp_path / "gone.off"
    shutil.copy(demo_paths()[0], src)
    assert window.load("source", src)
    src.unlink()  # the loaded mesh is in memory: the engine needs no file
    _run_to_end(window, qtbot)


def test_scripted_mode_exits_non_zero_with_one_line_when_the_engine_dies():
    """--run --quit-after-run, and the engine process killed as soon as it appears."""
    import psutil

    t = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "app.main", "--run", "--quit-after-run", "--iters", "30", "--k", "60"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    studio = psutil.Process(proc.pid)
    killed = False
    while not killed and proc.poll() is None and time.perf_counter() - t < 60:
        for child in studio.children(recursive=True):
            try:
                if "app.engine" in " ".join(child.cmdline()):
                    child.kill()
                    killed = True
            except psutil.Error:
                pass
        time.sleep(0.05)
    out, err = proc.communicate(timeout=60)
    assert killed, err
    assert proc.returncode == 1, err
    errors = [ln for ln in err.splitlines() if ln.startswith("icskm-studio: error:")]
    assert len(errors) == 1 and "SIGKILL" in errors[0], err
    assert time.perf_counter() - t < 90
