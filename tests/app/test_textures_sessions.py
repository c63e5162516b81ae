"""Issue 16 under Xvfb: image textures, the quality view, exports that open elsewhere, sessions, other tools'
landmark files; driven by key presses and clicks where a user would use them."""

import os

import numpy as np
import pytest

pytestmark = pytest.mark.gui

if not os.environ.get("DISPLAY"):
    pytest.skip("no X display (run the suite through scripts/test, which starts Xvfb)", allow_module_level=True)

from qtpy import QtCore  # noqa: E402

from app.window import StudioWindow  # noqa: E402
from icskm_core import texture as T  # noqa: E402
from tests.app.conftest import demo_session  # noqa: E402


def _run(w, qtbot):
    with qtbot.waitSignal(w.run_finished, timeout=60000):
        qtbot.mouseClick(w.run_button, QtCore.Qt.MouseButton.LeftButton)


def _key(w, qtbot, key):
    if not w.isActiveWindow():
        with qtbot.waitActive(w):  # keyboard shortcuts need an active window (no window manager under Xvfb)
            w.activateWindow()
    qtbot.keyClick(w.view_target.interactor, key)  # the focus in a 3D view: the shortcut still works


def test_checkerboard_transfer_is_clean_on_the_demo_pair(window, qtbot):
    w = window
    w.tabs.setCurrentWidget(w.run_panel)
    _key(w, qtbot, QtCore.Qt.Key.Key_C)  # View > Checkerboard texture
    assert w.session.texture.image == "checker" and w.session.texture_uv is not None
    _key(w, qtbot, QtCore.Qt.Key.Key_T)  # View > Texture view
    _run(w, qtbot)
    s = w.session
    image_poly = w.views.poly("target", "image")
    assert w.views.actors["target"]["image"].GetVisibility() and not w.views.actors["target"]["texture"].GetVisibility()
    # what the target shows is the source's coordinates pulled back through the map, per corner
    want = T.corner_uv(T.pull_back(s.texture_uv, s.p2p_yx), s.target.F, True)
    np.testing.assert_allclose(np.asarray(image_poly.active_texture_coordinates).reshape(-1, 3, 2), want)
    # whole cells: the target's torn-cell share is the source's own (the projection's poles), a wrong map's is not
    own = T.broken_cells(T.corner_uv(s.texture_uv, s.source.F, True))
    shown = T.broken_cells(want)
    wrong = T.broken_cells(T.corner_uv(T.pull_back(s.texture_uv, np.random.default_rng(0).permutation(len(s.p2p_yx))),
                                       s.target.F, True))
    assert shown <= own + 0.01 and wrong > 0.5, (own, shown, wrong)


def test_quality_view_and_the_truth_checkbox(window, qtbot):
    w = window
    s = w.session
    assert s.truth_by_order and s.ground_truth_known()  # the demo pair's files share their triangles
    _run(w, qtbot)
    _key(w, qtbot, QtCore.Qt.Key.Key_Q)
    assert s.colour_mode == "quality"
    np.testing.assert_allclose(w.views.poly("target", "scalar").point_data["error"], s.frames[-1].quality)
    assert "confidence" in w.view_panel.confidence.text()
    _key(w, qtbot, QtCore.Qt.Key.Key_E)
    assert s.colour_mode == "error"
    w.tabs.setCurrentWidget(w.view_panel)
    qtbot.waitExposed(w.view_panel.truth_box)
    qtbot.mouseClick(w.view_panel.truth_box, QtCore.Qt.MouseButton.LeftButton)  # "vertex order is not the truth"
    assert not s.ground_truth_known() and s.colour_mode == "quality" and not w.view_panel.modes["error"].isEnabled()
    _key(w, qtbot, QtCore.Qt.Key.Key_E)
    assert s.colour_mode == "quality" and "no ground truth" in w.last_error


def test_export_textured_obj_and_coloured_ply(window, qtbot, tmp_path):
    w = window
    assert not w.export_textured_obj(tmp_path / "x.obj") and "image texture" in w.last_error
    w.set_texture("uvgrid", "sphere")
    _run(w, qtbot)
    assert w.export_textured_obj(tmp_path / "t.obj")
    vt, faces = [], []
    for line in (tmp_path / "t.obj").read_text().splitlines():
        if line.startswith("vt "):
            vt.append([float(x) for x in line.split()[1:3]])
        elif line.startswith("f "):
            faces.append([[int(i) for i in c.split("/")] for c in line.split()[1:]])
    vt, faces = np.array(vt), np.array(faces)
    np.testing.assert_allclose(vt[faces[:, :, 1] - 1], w.views.target_corner_uv(), atol=1e-6)
    assert (tmp_path / "t.png").exists() and "map_Kd t.png" in (tmp_path / "t.mtl").read_text()
    assert w.export_colour_ply(tmp_path / "t.ply", "target")
    from icskm_core import read_mesh

    m = read_mesh(tmp_path / "t.ply")
    np.testing.assert_array_equal((255 * m.colors).round().astype(np.uint8), w.views.target_rgb())


def test_a_session_saved_closed_and_reopened(qtbot, tmp_path):
    w = StudioWindow(demo_session())
    w.quiet_dialogs = True
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    w.set_texture("checker", "view")
    _run(w, qtbot)
    w.session.rename(0, "crown")
    w.view_source.camera.azimuth = 30
    w.cameras.follow(w.view_source, w.view_target)
    path = tmp_path / "s.icskm"
    assert w.save_session(path)
    saved = {"landmarks": w.session.landmarks, "p2p_xy": w.session.p2p_xy.copy(), "uv": w.session.texture_uv.copy(),
             "cams": w.cameras.state(), "conf": w.session.confidence.value}
    w.close()

    from app.model import Session

    w2 = StudioWindow(Session())
    w2.quiet_dialogs = True
    qtbot.addWidget(w2)
    w2.show()
    qtbot.waitExposed(w2)
    qtbot.wait(50)  # the first fit of the views has run: the session's cameras come after it
    assert w2.open_session(path)
    s = w2.session
    assert s.landmarks == saved["landmarks"] and s.landmarks.name(0) == "crown"
    np.testing.assert_array_equal(s.p2p_xy, saved["p2p_xy"])
    np.testing.assert_array_equal(s.texture_uv, saved["uv"])
    assert s.texture.image == "checker" and s.confidence.value == pytest.approx(saved["conf"])
    for side in ("source", "target"):
        np.testing.assert_allclose(w2.cameras.state()[side]["position"], saved["cams"][side]["position"])
    assert w2.views.actors["target"]["image"].GetVisibility()
    w2.close()


def test_a_session_whose_mesh_changed_gives_a_clear_message(qtbot, tmp_path):
    import shutil

    from app.model import demo_paths
    from app.sessions import save_session

    src, tgt, lm = demo_paths()
    for p in (src, tgt):
        shutil.copy(p, tmp_path / p.name)
    s = demo_session(landmarks=False)
    s.load("source", tmp_path / src.name)
    s.load("target", tmp_path / tgt.name)
    save_session(tmp_path / "s.icskm", s)
    with open(tmp_path / tgt.name, "a") as f:
        f.write("# edited\n")
    w = StudioWindow(demo_session())
    w.quiet_dialogs = True
    qtbot.addWidget(w)
    before = w.session.target
    assert not w.open_session(tmp_path / "s.icskm")
    assert "changed on disk" in w.last_error and w.session.target is before  # nothing half-applied
    (tmp_path / tgt.name).unlink()
    assert not w.open_session(tmp_path / "s.icskm") and "not there any more" in w.last_error
    w.close()


def test_landmarks_from_meshlab_and_slicer_files(window, tmp_path):
    s = window.session
    s.save_points(tmp_path / "lm_source.pp")
    s.save_points(tmp_path / "lm_source.mrk.json")
    pairs, names = s.landmark_array(), [s.landmarks.name(i) for i in range(s.landmarks.n_pairs)]
    for suffix in (".pp", ".mrk.json"):
        s.clear_landmarks()
        assert window.load_landmarks(tmp_path / f"lm_source{suffix}", tmp_path / f"lm_target{suffix}")
        np.testing.assert_array_equal(s.landmark_array(), pairs)
        assert [s.landmarks.name(i) for i in range(len(pairs))] == names
    assert not window.load_landmarks(tmp_path / "lm_source.pp") and "give the source's and the target's" in window.last_error


def test_scripted_mode_textures_views_and_sessions(tmp_path):
    import subprocess
    import sys

    shot, sess = tmp_path / "shot.png", tmp_path / "s.icskm"
    r = subprocess.run([sys.executable, "-m", "app.main", "--texture", "checker", "--uv", "sphere", "--view", "quality",
                        "--iters", "4", "--k", "30", "--quit-after-run", "--screenshot", str(shot), "--save-session", str(sess)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert shot.stat().st_size > 10_000 and sess.exists()
    r = subprocess.run([sys.executable, "-m", "app.main", str(sess), "--quit-after-load"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([sys.executable, "-m", "app.main", "--texture", str(tmp_path / "none.png"), "--quit-after-load"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count("icskm-studio: error:") == 1 and "no such file" in r.stderr


def test_a_textured_run_on_a_large_mesh_comes_back_textured(large_window, monkeypatch):
    """While a run draws the target's stand-in, the image's colours go to the stand-in; when the run ends
    the full textured mesh shows the last map."""
    import app.views

    w = large_window
    s = w.session
    V = s.source.V
    assert w.set_texture("checker", "sphere")
    monkeypatch.setattr(app.views, "RUN_FRAME_BUDGET", 0.0)  # every full frame is too slow: the stand-in
    w.views.run_lod(True)
    p = np.random.default_rng(0).permutation(len(V))
    s.set_result(p, p, 1, 1e-3)
    px, a = w.views.proxies["target"], w.views.actors["target"]
    assert px.actors["texture"].GetVisibility() and not a["image"].GetVisibility()
    np.testing.assert_array_equal(px.texture.point_data["rgb"], T.sample(w.views.image, s.texture_uv[p])[px.ids])
    w.views.run_lod(False)
    assert a["image"].GetVisibility() and not a["texture"].GetVisibility() and not px.actors["texture"].GetVisibility()
    np.testing.assert_allclose(np.asarray(w.views.poly("target", "image").active_texture_coordinates).reshape(-1, 3, 2),
                               w.views.target_corner_uv())
