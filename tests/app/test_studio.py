"""The studio under a virtual display (Xvfb): loading, picking, editing, runs, cancel, exports."""

import json
import os
from pathlib import Path
import threading
from dataclasses import replace

import numpy as np
import pytest

pytestmark = pytest.mark.gui

if not os.environ.get("DISPLAY"):
    pytest.skip("no X display (run the suite through scripts/test, which starts Xvfb)", allow_module_level=True)

from qtpy import QtCore, QtWidgets  # noqa: E402

from app.model import Session, demo_paths  # noqa: E402
from app.window import StudioWindow  # noqa: E402
from tests.app.conftest import demo_session  # noqa: E402


def _session(landmarks=True, autosave=None):
    return demo_session(landmarks, autosave)


def _run(window, qtbot, timeout=60000):
    with qtbot.waitSignal(window.run_finished, timeout=timeout):
        window.start_run()


def test_run_on_demo_pair_updates_every_iteration(window, qtbot):
    _run(window, qtbot)
    assert window.views.updates == 6 and len(window.session.frames) == 6
    p = window.session.p2p_xy
    assert (p == np.arange(len(p))).mean() > 0.5  # identical vertex order: the truth is the identity
    # the target's colours are the source texture pulled through the map, in the same array
    rgb = window.views.poly("target").point_data["rgb"]
    from app.colours import position_colours

    np.testing.assert_array_equal(rgb, position_colours(window.session.source.V)[window.session.p2p_yx])
    assert max(window.views.update_seconds) < 0.5
    x, y = window.energy.data()  # the energy plot holds one point per iteration
    np.testing.assert_array_equal(x, [f.iteration for f in window.session.frames])
    np.testing.assert_allclose(y, [max(f.distortion, 1e-16) for f in window.session.frames])
    # the truth is known: the run ends with the protocol's geodesic figures for the final map
    from icskm_core.evaluate import ProtocolSamples, geodesic_errors, summarise

    X, Y = window.session.source, window.session.target
    pts = ProtocolSamples.for_mesh(X).points
    assert window.session.evaluation.summary == summarise(geodesic_errors(Y, p, pts, pts))
    assert "geodesic error at 1024 samples" in window.status.text() and "done" in window.status.text()


def test_polish_iterations_arrive_as_frames_after_the_iterations(window, qtbot):
    window.run_panel.polish.setValue(2)
    _run(window, qtbot)
    frames = window.session.frames
    assert [f.iteration for f in frames] == list(range(1, 9)) and window.progress.maximum() == 8
    assert "polish 2/2" in window.status.text() and "done" in window.status.text()
    np.testing.assert_array_equal(window.session.p2p_yx, frames[-1].p2p_yx)
    rgb = window.views.poly("target").point_data["rgb"]
    from app.colours import position_colours

    np.testing.assert_array_equal(rgb, position_colours(window.session.source.V)[frames[-1].p2p_yx])


def test_restarts_arrive_as_frames_and_the_kept_run_is_shown(window, qtbot):
    window.run_panel.restarts.setValue(2)
    window.run_panel.polish.setValue(1)
    _run(window, qtbot)
    frames = window.session.frames
    # 2 runs of 6 iterations, the kept run's maps, 1 polish iteration
    assert [f.iteration for f in frames] == list(range(1, 15)) and window.progress.maximum() == 14
    assert "polish 1/1" in window.status.text() and "done" in window.status.text()
    kept = frames[12]
    assert any(np.array_equal(kept.p2p_xy, frames[i].p2p_xy) for i in (5, 11))  # the last map of one of the runs
    np.testing.assert_array_equal(window.session.p2p_yx, frames[-1].p2p_yx)


def test_the_zoomout_box_adds_the_candidate_to_a_run_from_the_map_shown(window, qtbot):
    """Ticked by a click, the panel's *ZoomOut candidate* box asks for ZoomOut after an automatic start and after
    a run from the map shown (the studio's loop); the second run, warm-started with the demo's landmarks, makes it."""
    _run(window, qtbot)  # from the demo's landmarks (the paper preset: no ZoomOut)
    box = window.run_panel.zoomout
    assert not box.isChecked() and not window.run_panel.options().warm_zoomout
    window.tabs.setCurrentWidget(window.run_panel)  # the Run tab, where the box is
    qtbot.waitUntil(box.isVisible)
    opt = QtWidgets.QStyleOptionButton()
    box.initStyleOption(opt)
    tick = box.style().subElementRect(QtWidgets.QStyle.SubElement.SE_CheckBoxIndicator, opt, box).center()
    qtbot.mouseClick(box, QtCore.Qt.MouseButton.LeftButton, pos=tick)  # on the box itself, as a user clicks
    o = window.run_panel.options()
    assert box.isChecked() and o.auto_zoomout and o.warm_zoomout
    seen, real = [], window.status.setText
    window.status.setText = lambda text: (seen.append(text), real(text))[1]
    _run(window, qtbot)
    assert any(t.startswith("zoomout: k ") for t in seen) and "done" in window.status.text()
    window.run_panel.preset.setCurrentText("default")
    assert not window.run_panel.zoomout.isChecked()  # a preset's own setting: off in every preset


def test_frame_labels():
    from app.engine import frame_count, iteration_label
    from icskm_core import Options

    o = Options(iters=3, restarts=2, polish=2)
    assert frame_count(o) == 9
    assert [iteration_label(o, r, i) for r, i in ((0, 1), (1, 1), (2, 3))] == [
        "iteration 1/3 of run 1/2", "iteration 1/3 of run 2/2", "iteration 3/3 of run 3"]
    assert iteration_label(Options(iters=3), 0, 2) == "iteration 2/3" and frame_count(Options(iters=3, polish=1)) == 4


def test_presets_set_what_the_panel_does_not_show(window):
    from icskm_core import PRESETS

    window.preset.setCurrentText("accurate")
    o = window.options_from_panel()
    assert window.run_panel.polish.value() == PRESETS["accurate"].polish > 0
    assert (o.sampling, o.dense_nn, o.nn_points) == (PRESETS["accurate"].sampling, "ivf", PRESETS["accurate"].nn_points)
    window.preset.setCurrentText("paper")
    o = window.options_from_panel()
    assert o == PRESETS["paper"]


def test_replay_slider_and_error_map(window, qtbot):
    _run(window, qtbot)
    assert window.slider.isEnabled() and window.slider.maximum() == 5
    window.slider.setValue(0)
    np.testing.assert_array_equal(window.session.p2p_yx, window.session.frames[0].p2p_yx)
    window.set_colour_mode("error")
    err = window.views.poly("target", "scalar").point_data["error"]
    np.testing.assert_allclose(err, window.session.error_per_target_vertex())
    assert window.views.actors["target"]["scalar"].GetVisibility() and not window.views.actors["target"]["texture"].GetVisibility()
    # the map is a geodesic error: at least the Euclidean one, close to the heat-method distance
    from icskm_core.geodesic import DistanceSolver

    X = window.session.source
    p = window.session.p2p_yx
    euclid = np.linalg.norm(X.V[p] - X.V, axis=1) / np.sqrt(X.area)
    assert np.all(err >= euclid - 1e-9) and err.max() > 0
    some = np.random.default_rng(0).choice(len(p), 60, replace=False)
    heat = DistanceSolver(X.V, X.F).between(p[some], some) / np.sqrt(X.area)
    assert np.median(np.abs(err[some] - heat)) < 0.01
    window.slider.setValue(5)
    assert not np.array_equal(window.views.poly("target", "scalar").point_data["error"], window.session.frames[0].error)


def test_pick_by_simulated_right_click(window, qtbot):
    window.session.clear_landmarks()
    for view in (window.view_source, window.view_target):
        w, h = view.window_size
        view.iren._mouse_right_button_click(w // 2, h // 2)
    lm = window.session.landmarks
    assert len(lm.source) == 1 and len(lm.target) == 1
    assert window.table.rowCount() == 1 and window.table.item(0, 1).text() == str(lm.source[0])
    # the pick snapped to a vertex of the surface under the cursor
    assert 0 <= lm.source[0] < window.session.source.n_vertices


def test_landmark_edits_undo_redo_save_load(window, tmp_path):
    s = window.session
    n0 = s.landmarks.n_pairs
    window.pick_point("source", s.source.V[10])
    window.pick_point("target", s.target.V[10] + 1e-4)  # snaps to the nearest vertex
    assert s.landmarks.n_pairs == n0 + 1 and s.landmarks.source[-1] == 10 and s.landmarks.target[-1] == 10
    s.rename(n0, "knee")
    assert window.table.item(n0, 3).text() == "knee"
    s.delete(0)
    assert s.landmarks.n_pairs == n0
    s.undo()
    assert s.landmarks.n_pairs == n0 + 1
    s.redo()
    assert s.landmarks.n_pairs == n0
    path = tmp_path / "lm.json"
    s.save_landmarks(path)
    doc = json.loads(path.read_text())
    assert doc["format"] == "icskm-landmarks" and len(doc["pairs"]) == n0 and "source_xyz" in doc["pairs"][0]
    s.clear_landmarks()
    assert window.load_landmarks(path) and s.landmarks.n_pairs == n0
    assert s.landmarks.name(n0 - 1) == "knee"


def test_repick_moves_the_selected_landmark(window):
    s = window.session
    window.table.selectRow(1)
    window.landmarks.buttons["Re-pick"].setChecked(True)
    n = s.landmarks.n_pairs
    window.pick_point("target", s.target.V[33])
    assert s.landmarks.n_pairs == n and s.landmarks.target[1] == 33
    assert not window.landmarks.buttons["Re-pick"].isChecked()
    s.undo()
    assert s.landmarks.target[1] != 33


def test_quality_map_without_ground_truth(qtbot, tmp_path):
    import sys

    sys.path.insert(0, str(demo_paths()[0].parent))
    from make_demo import figure

    from icskm_core.mesh import write_off
    from icskm_core.shapes import bend

    V, F = figure(3)  # the same figure, another triangulation: no ground truth
    write_off(tmp_path / "other.off", bend(V, 0.9, axis=2, up=1), F)
    s = Session()
    s.load("source", demo_paths()[0])
    s.load("target", tmp_path / "other.off")
    assert not s.ground_truth_known()  # other triangles: vertex order is not the correspondence
    s.options = replace(s.options, iters=4, k=30, k_start=10)
    w = StudioWindow(s)
    w.quiet_dialogs = True
    qtbot.addWidget(w)
    w.show()
    assert not w.set_colour_mode("error") and "no ground truth" in w.last_error  # said, not faked
    assert not w.view_panel.modes["error"].isEnabled()
    w.tabs.setCurrentWidget(w.view_panel)
    qtbot.waitExposed(w.view_panel.modes["quality"])
    qtbot.mouseClick(w.view_panel.modes["quality"], QtCore.Qt.MouseButton.LeftButton)  # a real click
    assert s.colour_mode == "quality"
    with qtbot.waitSignal(w.run_finished, timeout=60000):
        w.start_run()
    d = w.views.poly("target", "scalar").point_data["error"]
    assert len(s.frames) == 4 and np.all(np.isfinite(d)) and d.max() > 0
    np.testing.assert_allclose(d, s.frames[-1].quality)
    assert all(f.error is None for f in s.frames)
    assert w.views.actors["target"]["scalar"].GetVisibility()
    w.close()


def test_pid_import_and_bad_landmarks(window, tmp_path):
    (tmp_path / "a.pid").write_text("1 0 0\n2 0 0\n3 0 0\n")
    (tmp_path / "b.pid").write_text("1 0 0\n2 0 0\n3 0 0\n")
    assert window.load_landmarks(tmp_path / "a.pid", tmp_path / "b.pid")
    assert window.session.landmarks.pairs().tolist() == [[1, 1], [2, 2], [3, 3]]
    before = window.session.landmarks
    (tmp_path / "bad.txt").write_text("0 999999\n")
    assert not window.load_landmarks(tmp_path / "bad.txt")
    assert window.session.landmarks is before and "999999" in window.last_error


def test_bad_file_keeps_session(window, tmp_path):
    bad = tmp_path / "bad.off"
    bad.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n")
    before, lm = window.session.source, window.session.landmarks
    assert not window.load("source", bad)
    assert window.session.source is before and window.session.landmarks is lm
    assert "out of range" in window.last_error


@pytest.mark.parametrize("name, content", [
    ("empty.off", b""), ("garbage.ply", bytes(range(256)) * 8), ("nan.off", b"OFF\n3 1 0\n0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n"),
    ("negative.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"), ("tiny.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
])
def test_bad_inputs_give_a_message_and_keep_the_session(window, tmp_path, name, content):
    (tmp_path / name).write_bytes(content)
    before = (window.session.source, window.session.target, window.session.landmarks)
    for side in ("source", "target"):
        ok = window.load(side, tmp_path / name)
        if name == "tiny.off":  # readable; refused when a run needs its spectrum
            assert ok
            continue
        assert not ok and name in window.last_error
        assert (window.session.source, window.session.target, window.session.landmarks) == before


def _projected_box(view, V):
    """The bounding box of ``V`` on screen, as fractions of the view: (x0, y0, x1, y1)."""
    ren = view.renderer
    lo, hi = V.min(0), V.max(0)
    pts = []
    for c in np.array(np.meshgrid(*zip(lo, hi))).T.reshape(-1, 3):
        ren.SetWorldPoint(*c, 1.0)
        ren.WorldToDisplay()
        pts.append(ren.GetDisplayPoint()[:2])
    pts = np.array(pts) / np.array(ren.GetSize())
    return (*pts.min(0), *pts.max(0))


def _fitted(view, V) -> bool:
    x0, y0, x1, y1 = _projected_box(view, V)
    return -0.05 <= x0 and x1 <= 1.05 and -0.05 <= y0 and y1 <= 1.05 and max(x1 - x0, y1 - y0) > 0.4


def test_the_views_get_the_room_and_each_fits_its_mesh(window, qtbot):
    """Issue 16: views >= 70 % of the width; each view frames its own mesh; linked views move together and stay
    fitted; R resets, F9 hides and shows the panels (real key presses)."""
    w = window
    assert w.view_source.interactor.width() + w.view_target.interactor.width() >= 0.7 * w.width()
    s = w.session
    from icskm_core.mesh import Mesh

    s.set_mesh("target", Mesh(np.asarray(s.source.V) * 40 + 300, s.source.F, name="big"))  # another size and place
    assert _fitted(w.view_source, s.source.V) and _fitted(w.view_target, s.target.V)
    # a camera turned in the source view: the target turns with it, and stays framed
    ir = w.view_source.iren.interactor
    fitted = w.view_source.camera_position
    ir.SetEventInformation(5, 5)  # a corner: away from every landmark marker, so the drag turns the camera
    ir.InvokeEvent("LeftButtonPressEvent")
    for x in range(5, 60, 10):
        ir.SetEventInformation(x, 5)
        ir.InvokeEvent("MouseMoveEvent")
    ir.InvokeEvent("LeftButtonReleaseEvent")
    assert w.view_source.camera_position != fitted
    d_s = np.subtract(w.view_source.camera.focal_point, w.view_source.camera.position)
    d_t = np.subtract(w.view_target.camera.focal_point, w.view_target.camera.position)
    assert np.allclose(d_s / np.linalg.norm(d_s), d_t / np.linalg.norm(d_t), atol=1e-6)
    assert _fitted(w.view_target, s.target.V)
    with qtbot.waitActive(w):  # keyboard shortcuts need an active window (no window manager under Xvfb)
        w.activateWindow()
    qtbot.keyClick(w.view_source.interactor, QtCore.Qt.Key.Key_R)  # typed while a view has the focus
    assert np.allclose(w.view_source.camera.position, fitted.position) and _fitted(w.view_source, s.source.V)
    qtbot.keyClick(w, QtCore.Qt.Key.Key_F9)
    assert not w.panels.isVisible()
    qtbot.keyClick(w, QtCore.Qt.Key.Key_F9)
    assert w.panels.isVisible()
    w.view_panel.link_box.setChecked(False)  # unlinked: the views move alone
    t_before = w.view_target.camera_position
    w.view_source.camera.Azimuth(30)
    w.view_source.iren.interactor.InvokeEvent("InteractionEvent")
    assert w.view_target.camera_position == t_before


def test_the_first_view_looks_at_a_figure_upright_and_from_the_front():
    from app.camera import guess_view

    rng = np.random.default_rng(0)
    u = rng.normal(size=(3000, 3))
    torso = u / np.linalg.norm(u, axis=1, keepdims=True) * [0.3, 0.1, 0.5] + [0, 0, 0.5]  # an ellipsoid's surface
    legs = np.concatenate([rng.uniform([x - 0.05, -0.05, -1.0], [x + 0.05, 0.05, 0.0], (800, 3)) for x in (-0.2, 0.2)])
    head = rng.normal([0, 0, 1.25], 0.1, (500, 3))
    body = np.concatenate([torso, legs, head])  # standing on two feet along z, thin along y
    front, up = guess_view(body)
    assert np.allclose(up, [0, 0, 1]) and abs(front[1]) > 0.99
    lying = body[:, [2, 1, 0]]  # the same figure with x up (SCAPE's files)
    assert np.allclose(guess_view(lying)[1], [1, 0, 0])
    upside_down = body * [1, 1, -1]
    assert np.allclose(guess_view(upside_down)[1], [0, 0, -1])
    assert np.allclose(guess_view(body, up="+Y")[1], [0, 1, 0])


def test_cancel_keeps_last_map_and_restart_20_times(window, qtbot):
    window.session.options = replace(window.session.options, iters=200)
    window.run_panel.show_options(window.session.options)
    threads_before = threading.active_count()
    for _ in range(20):
        with qtbot.waitSignal(window.run_finished, timeout=60000):
            window.start_run()
            qtbot.waitUntil(lambda: len(window.session.frames) >= 1, timeout=30000)
            window.cancel_run()
        frames = window.session.frames
        assert 1 <= len(frames) < 200
        np.testing.assert_array_equal(window.session.p2p_yx, frames[-1].p2p_yx)  # the last complete map stays shown
        assert "cancelled" in window.status.text()
        window.session.p2p_xy = None  # next run starts afresh rather than warm
    qtbot.wait(200)
    assert threading.active_count() <= threads_before + 1


def test_frames_export(window, qtbot, tmp_path):
    window.frames_dir = tmp_path / "frames"
    _run(window, qtbot)
    assert sorted(p.name for p in window.frames_dir.iterdir()) == [f"frame_{i:03d}.png" for i in range(1, 7)]
    n = window.export_frames(tmp_path / "replay")
    assert n == 6 and len(list((tmp_path / "replay").glob("*.png"))) == 6
    from PIL import Image

    with Image.open(tmp_path / "replay" / "iterations.gif") as gif:
        assert gif.n_frames == 6


def test_symmetry_mode_and_mirror_landmark(window, qtbot):
    with qtbot.waitSignal(window.symmetry_finished, timeout=120000):
        window.start_symmetry()
    sym = window.session.symmetry
    assert sym is not None and sym.orientation < -0.9
    window.table.selectRow(0)
    n = len(window.session.landmarks.source)
    window.mirror_selected()
    lm = window.session.landmarks
    assert len(lm.source) == n + 1 and lm.source[-1] == sym.p2p[lm.source[0]]


def test_scripted_mode_exit_codes(tmp_path):
    """As a user runs it: its own process (an app.exec() / quit() inside the test process left every later
    event loop returning at once, so any run after it timed out)."""
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[2]
    shot = tmp_path / "shot.png"
    p = subprocess.run([sys.executable, "-m", "app.main", "--quit-after-load", "--screenshot", str(shot)], cwd=root,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert shot.stat().st_size > 1000
    bad = tmp_path / "bad.off"
    bad.write_text("not a mesh")
    p = subprocess.run([sys.executable, "-m", "app.main", str(bad), str(bad), "--quit-after-load"], cwd=root,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "icskm-studio: error:" in p.stderr


def test_large_meshes_turn_as_coarse_stand_ins(large_window, monkeypatch):
    """Meshes over app.lod.LOD_MIN_TRIANGLES are drawn as a clustered copy while a camera moves."""
    w = large_window
    s = w.session
    V, F = s.source.V, s.source.F
    px = w.views.proxies["target"]
    assert 5_000 < px.n_triangles < len(F) // 2
    # a new map: the stand-in takes the colours of its nearest full vertices
    p = np.random.default_rng(0).permutation(len(V))
    s.set_result(p, p, 1, 1e-3)
    full = w.views.poly("target").point_data["rgb"]
    np.testing.assert_array_equal(px.texture.point_data["rgb"], full[px.ids])
    # a drag in the source view (simulated mouse events): both views draw the stand-ins meanwhile, then the full meshes
    during = []
    ir = w.view_source.iren.interactor
    ir.AddObserver("InteractionEvent", lambda *_: during.append(
        (w.views.actors["target"]["texture"].GetVisibility(), px.actors["texture"].GetVisibility(),
         px.actors["error"].GetVisibility(), w.views.proxies["source"].actors["texture"].GetVisibility())))
    ir.SetEventInformation(200, 200)
    ir.InvokeEvent("LeftButtonPressEvent")
    for x in range(200, 260, 10):
        ir.SetEventInformation(x, 200)
        ir.InvokeEvent("MouseMoveEvent")
    ir.InvokeEvent("LeftButtonReleaseEvent")
    assert during and all(d == (False, True, False, True) for d in during)
    assert w.views.actors["target"]["texture"].GetVisibility() and not px.actors["texture"].GetVisibility()
    w.set_colour_mode("error")
    w.view_target.iren.interactor.InvokeEvent("StartInteractionEvent")
    assert px.actors["error"].GetVisibility() and not px.actors["texture"].GetVisibility()
    np.testing.assert_allclose(px.error.point_data["error"], w.views.poly("target", "scalar").point_data["error"][px.ids])
    w.view_target.iren.interactor.InvokeEvent("EndInteractionEvent")
    assert w.views.actors["target"]["scalar"].GetVisibility() and not px.actors["error"].GetVisibility()
    # a run: with full frames over the budget its updates draw the stand-in, the full mesh comes back at the end
    import app.views as window_module

    for budget, coarse in ((1e9, False), (0.0, True)):
        monkeypatch.setattr(window_module, "RUN_FRAME_BUDGET", budget)
        w.views.run_lod(True)
        assert (w.views.run_stand_in is not None) == coarse
        assert px.actors["error"].GetVisibility() == coarse and w.views.actors["target"]["scalar"].GetVisibility() != coarse
        q = np.random.default_rng(1).permutation(len(V))
        s.set_result(q, q, 2, 1e-3)
        np.testing.assert_allclose(px.error.point_data["error"], w.views.poly("target", "scalar").point_data["error"][px.ids])
        w.set_colour_mode("texture")  # the mode can change mid-run: the stand-in follows
        assert px.actors["texture"].GetVisibility() == coarse and not px.actors["error"].GetVisibility()
        w.set_colour_mode("error")
        w.views.run_lod(False)
        assert w.views.actors["target"]["scalar"].GetVisibility() and not px.actors["error"].GetVisibility()
    w.close()


def test_drag_a_landmark_along_the_surface(window, qtbot):
    s = window.session
    s.clear_landmarks()
    view = window.view_source
    w, h = view.window_size
    view.iren._mouse_right_button_click(w // 2, h // 2)  # a landmark where the surface faces the camera (no partner yet)
    drag = window.drags["source"]
    start = s.landmarks.source[0]
    x0, y0 = drag._display(s.source.V[start])[:2].round().astype(int)
    # somewhere else on the surface, a few pixels away
    x1, y1 = next((x0 + dx, y0 + dy) for dx, dy in ((0, 25), (0, -25), (25, 0), (-25, 0))
                  if drag.pick(x0 + dx, y0 + dy) is not None)
    expected = window.snap("source", drag.pick(x1, y1))
    assert expected != start
    camera = view.camera_position
    ir = view.iren.interactor
    ir.SetEventInformation(int(x0), int(y0))
    ir.InvokeEvent("LeftButtonPressEvent")
    for t in np.linspace(0, 1, 6):
        ir.SetEventInformation(int(round(x0 + t * (x1 - x0))), int(round(y0 + t * (y1 - y0))))
        ir.InvokeEvent("MouseMoveEvent")
        assert drag.row == 0  # held while the button is down
    ir.InvokeEvent("LeftButtonReleaseEvent")
    assert s.landmarks.source[0] == expected and drag.row is None
    assert view.camera_position == camera  # the drag moved the landmark, not the camera
    assert window.landmarks.selected_row() == 0
    assert s.undo() and s.landmarks.source[0] == start  # one undo step for the whole drag
    window.table.clearSelection()
    ir.SetEventInformation(int(x0), int(y0))  # a press and release in place selects the landmark
    ir.InvokeEvent("LeftButtonPressEvent")
    ir.InvokeEvent("LeftButtonReleaseEvent")
    assert window.landmarks.selected_row() == 0 and s.landmarks.source[0] == start
    # a press away from every landmark turns the camera as before
    far = (5, 5)
    ir.SetEventInformation(*far)
    ir.InvokeEvent("LeftButtonPressEvent")
    for x in range(5, 60, 10):
        ir.SetEventInformation(x, 5)
        ir.InvokeEvent("MouseMoveEvent")
    ir.InvokeEvent("LeftButtonReleaseEvent")
    assert view.camera_position != camera and s.landmarks.source[0] == start
    # another source mesh: picks land on it (the old mesh's locator is let go)
    s.load("source", demo_paths()[1])
    hit = drag.pick(w // 2, h // 2)
    assert hit is not None and np.linalg.norm(s.source.V - hit, axis=1).min() < 0.05 * np.ptp(s.source.V)
    assert [m for m, _ in drag._locators.values()] == [window.views.poly("source")]


def test_a_source_with_vertex_colours_is_its_own_texture(window, qtbot, tmp_path):
    """A COFF source (issue 18): its colours are shown, and a run carries them to the target."""
    from tests.corpus.make_variants import write_variants

    src = window.session.source
    carries = write_variants(src.V, src.F, tmp_path)
    assert window.load("source", tmp_path / "coff_bytes.off")
    want = (255 * carries["coff_bytes.off"]["colors"]).round().astype(np.uint8)
    np.testing.assert_array_equal(window.views.poly("source").point_data["rgb"], want)
    _run(window, qtbot)
    np.testing.assert_array_equal(window.views.poly("target").point_data["rgb"], want[window.session.p2p_yx])


def test_landmarks_at_odds_with_the_others_are_marked_in_the_table(window, qtbot, tmp_path):
    """A swapped pair (issue 19): after a run its two rows are marked, with the reason as a tooltip."""
    from icskm_core.geodesic import farthest_point_sampling

    pts = farthest_point_sampling(window.session.source.V, 10)
    tgt = pts.copy()
    tgt[[2, 7]] = tgt[[7, 2]]
    f = tmp_path / "lm.txt"
    f.write_text("".join(f"{i} {j}\n" for i, j in zip(pts, tgt)))
    assert window.load_landmarks(f)
    _run(window, qtbot)
    marked = [r for r in range(window.table.rowCount()) if window.table.item(r, 1).toolTip()]
    assert marked == [2, 7]
    assert "swapped pair" in window.table.item(2, 1).toolTip()
    window.session.delete(0)  # an edit: the check no longer applies
    assert not any(window.table.item(r, 1).toolTip() for r in range(window.table.rowCount()))
