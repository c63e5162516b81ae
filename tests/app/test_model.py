"""The studio's Qt-free state (no display needed): landmarks, undo, truth, colour modes, frames, session files."""

import json
import os

import numpy as np
import pytest

from app.engine import frame_count, iteration_label
from app.model import Session, demo_paths
from app.state import Texture, same_triangulation
from app.sessions import read_session, save_session
from icskm_core import PRESETS
from icskm_core.errors import InputError, LandmarkError
from tests.app.conftest import demo_session


def test_picks_pair_in_order_and_every_edit_undoes():
    s = demo_session(landmarks=False)
    s.pick("source", 3)
    s.pick("source", 4)
    s.pick("target", 30)
    assert s.landmarks.pairs().tolist() == [[3, 30]] and s.landmarks.source == (3, 4)
    s.move("source", 0, 7)
    s.rename(0, "nose")
    s.delete(1)
    assert s.landmarks.source == (7,) and s.landmarks.name(0) == "nose"
    for _ in range(3):
        assert s.undo()
    assert s.landmarks.source == (3, 4) and s.landmarks.name(0) == "#1"
    assert s.redo() and s.landmarks.source == (7, 4)
    with pytest.raises(LandmarkError, match="not on the source"):
        s.pick("source", 10**6)


def test_repick_moves_the_selected_row_once():
    s = demo_session()
    s.set_repick(True)
    s.place("target", 33, selected=1)
    assert s.landmarks.target[1] == 33 and not s.repick
    n = s.landmarks.n_pairs
    s.place("target", 34, selected=1)  # re-pick ended: a new pick
    assert len(s.landmarks.target) == n + 1
    s.set_repick(True)
    with pytest.raises(LandmarkError, match="no target vertex"):
        s.place("target", 5, selected=99)


def test_landmark_autosave(tmp_path):
    auto = tmp_path / "autosave.json"
    s = demo_session(autosave=auto)
    s.pick("source", 5)
    s.pick("target", 5)
    assert [p["source"] for p in json.loads(auto.read_text())["pairs"]][-1] == 5


def test_the_truth_is_known_only_when_the_files_say_so_or_the_user_does(tmp_path):
    from icskm_core.io import write_map
    from icskm_core.mesh import Mesh

    s = demo_session()
    assert same_triangulation(s.source, s.target) and s.truth_by_order and s.ground_truth_known()
    ident = np.arange(s.source.n_vertices)
    assert all(np.array_equal(t, ident) for t in s.truth())
    s.set_colour_mode("error")
    s.set_truth_by_order(False)  # the user's word: vertex order is not the correspondence
    assert not s.ground_truth_known() and s.colour_mode == "quality"
    with pytest.raises(InputError, match="no ground truth"):
        s.set_colour_mode("error")
    perm = np.random.default_rng(0).permutation(s.target.n_vertices)
    write_map(tmp_path / "truth.txt", perm)
    s.load_truth(tmp_path / "truth.txt")
    xy, yx = s.truth()
    np.testing.assert_array_equal(xy, perm)
    np.testing.assert_array_equal(yx[perm], ident)  # a bijection's truth both ways
    # the same vertex count with other triangles: no truth by default
    flipped = Mesh(s.source.V, s.source.F[:, ::-1], name="flipped")
    s.set_mesh("target", flipped)
    assert not s.truth_by_order and not s.ground_truth_known()


def test_frame_labels_and_counts():
    o = PRESETS["thorough"]
    assert frame_count(o) == 3 * o.iters + 1 + o.polish
    assert iteration_label(o, 0, 1) == f"iteration 1/{o.iters} of run 1/3"
    d = PRESETS["default"]
    assert iteration_label(d, 0, 2) == f"iteration 2/{d.iters}"
    assert iteration_label(d, 1, 2) == f"iteration 2/{d.iters} of run 2"  # a run more than planned: no total


def test_session_file_round_trip_without_a_display(tmp_path):
    s = demo_session()
    n = s.source.n_vertices
    p = np.random.default_rng(1).integers(0, n, n)
    s.set_result(p, p, 3, 0.25)
    s.texture = Texture("uvgrid", "sphere")
    s.texture_uv = np.random.default_rng(2).random((n, 2))
    s.preset = "accurate"
    save_session(tmp_path / "a.icskm", s, {"view_up": "+Y"})
    t = Session()
    saved = read_session(tmp_path / "a.icskm")
    saved.apply(t)
    assert t.landmarks == s.landmarks and t.preset == "accurate" and t.texture == s.texture
    np.testing.assert_array_equal(t.p2p_xy, p)
    np.testing.assert_array_equal(t.texture_uv, s.texture_uv)
    assert t.frames[-1].iteration == 3 and t.frames[-1].distortion == 0.25 and t.frames[-1].quality is not None
    assert t.options == s.options and saved.doc["cameras"] == {"view_up": "+Y"}


@pytest.mark.parametrize("content, message", [
    (b"not a zip", "not a session file"),
    (None, "newer studio"),
])
def test_bad_session_files_give_one_message(tmp_path, content, message):
    path = tmp_path / "bad.icskm"
    if content is None:
        save_session(path, demo_session())
        import zipfile

        with zipfile.ZipFile(path) as z:
            doc = json.loads(z.read("session.json"))
            arrays = z.read("arrays.npz")
        doc["version"] = 99
        with zipfile.ZipFile(path, "w") as z:
            z.writestr("session.json", json.dumps(doc))
            z.writestr("arrays.npz", arrays)
    else:
        path.write_bytes(content)
    with pytest.raises(InputError, match=message):
        read_session(path)


def test_a_crash_is_told_from_a_clean_exit(tmp_path):
    from app.autosave import LOCK, SESSION, Autosave

    class W:  # the window's part the autosave uses
        session = demo_session()

    a = Autosave(W(), tmp_path)
    assert not a.crashed_before()
    save_session(tmp_path / SESSION, W.session)
    (tmp_path / LOCK).write_text(str(os.getpid()))
    assert not a.crashed_before()  # this very studio holds the lock
    dead = os.fork()
    if dead == 0:
        os._exit(0)
    os.waitpid(dead, 0)
    (tmp_path / LOCK).write_text(str(dead))
    assert a.crashed_before()  # the studio that held it is gone, its autosave is there
    a.stop()
    assert not (tmp_path / LOCK).exists() and not a.crashed_before()


def test_demo_assets_exist():
    for p in demo_paths():
        assert p.exists()


def test_a_source_with_texture_coordinates_uses_them(tmp_path):
    from icskm_core.mesh import read_mesh

    s = demo_session(landmarks=False)
    assert s.texture.uv == "cylinder"
    V, F = np.asarray(s.source.V), np.asarray(s.source.F)
    lines = [f"v {x} {y} {z}" for x, y, z in V] + [f"vt {x % 1:.4f} {y % 1:.4f}" for x, y, _ in V]
    lines += [f"f {a + 1}/{a + 1} {b + 1}/{b + 1} {c + 1}/{c + 1}" for a, b, c in F]
    (tmp_path / "uv.obj").write_text("\n".join(lines) + "\n")
    assert read_mesh(tmp_path / "uv.obj").uv is not None
    s.load("source", tmp_path / "uv.obj")
    assert s.texture.uv == "file"
    s.load("source", demo_paths()[0])  # no coordinates in this file: back to a projection
    assert s.texture.uv == "cylinder"


def test_run_again_shows_the_map_refined_and_the_one_kept():
    """A warm start (Run again from the map shown): after the run, the map shown refined frame by frame, then the
    map kept as a frame of its own, so the last frame is the map the window keeps."""
    from app.engine import match_events
    from app.events import MapFrame
    from icskm_core.pipeline import REFINE_GIVEN

    s = demo_session()
    pairs = s.landmark_array()[:2]  # fewer than 3: no landmarks' run beside the warm one
    given = np.random.default_rng(0).integers(0, s.target.n_vertices, s.source.n_vertices)  # any map will do
    frames = [ev for ev in match_events(s.source, s.target, s.options, pairs, given) if isinstance(ev, MapFrame)]
    labels = [f.label for f in frames]
    assert len(frames) == s.options.iters + REFINE_GIVEN + 1, labels
    assert labels[s.options.iters:-1] == [f"refine {i}/{REFINE_GIVEN} (the map given)"
                                           for i in range(1, REFINE_GIVEN + 1)], labels
    assert labels[-1] in ("the best run kept", "the map given, refined, kept"), labels
    assert [f.frame for f in frames] == list(range(1, len(frames) + 1))
