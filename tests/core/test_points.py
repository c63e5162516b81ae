"""Landmarks from other tools: MeshLab's PickedPoints .pp, 3D Slicer's markups .mrk.json."""

import json

import numpy as np
import pytest

from icskm_core.errors import LandmarkError
from icskm_core.mesh import Mesh
from icskm_core.points import read_pairs, read_points, write_pair, write_points
from icskm_core.shapes import icosphere


@pytest.fixture(scope="module")
def mesh():
    V, F = icosphere(3)
    return Mesh(V, F, name="ball")


@pytest.mark.parametrize("name", ["p.pp", "p.mrk.json"])
def test_points_round_trip_with_names(mesh, tmp_path, name):
    ids = [3, 50, 300, 641]
    write_points(tmp_path / name, mesh, ids, ["nose", "", "left hand", "tail"])
    got, names = read_points(tmp_path / name, mesh)
    assert got.tolist() == ids and names == ["nose", "F-2", "left hand", "tail"]


def test_slicer_positions_snap_and_ras_is_converted(mesh, tmp_path):
    p = np.asarray(mesh.V)[[7, 99]] + 1e-3  # near, not on, the vertices
    doc = {"markups": [{"type": "Fiducial", "coordinateSystem": "RAS",
                        "controlPoints": [{"label": "a", "position": list(p[0] * [-1, -1, 1])},
                                          {"label": "b", "position": list(p[1] * [-1, -1, 1])},
                                          {"label": "undefined", "position": []}]}]}
    (tmp_path / "r.mrk.json").write_text(json.dumps(doc))
    ids, names = read_points(tmp_path / "r.mrk.json", mesh)
    assert ids.tolist() == [7, 99] and names == ["a", "b"]


def test_meshlab_file_as_meshlab_writes_it(mesh, tmp_path):
    v = np.asarray(mesh.V)
    (tmp_path / "m.pp").write_text(
        '<!DOCTYPE PickedPoints>\n<PickedPoints>\n <DocumentData>\n  <DateTime time="10:00:00" date="2026-01-01"/>\n'
        '  <User name="me"/>\n  <DataFileName name="ball.ply"/>\n  <templateName name=""/>\n </DocumentData>\n'
        f' <point x="{v[5, 0]}" y="{v[5, 1]}" z="{v[5, 2]}" active="1" name="1"/>\n'
        f' <point x="{v[6, 0]}" y="{v[6, 1]}" z="{v[6, 2]}" active="0" name="off"/>\n'
        f' <point x="{v[9, 0]}" y="{v[9, 1]}" z="{v[9, 2]}" active="1" name="2"/>\n</PickedPoints>\n')
    ids, names = read_points(tmp_path / "m.pp", mesh)
    assert ids.tolist() == [5, 9] and names == ["1", "2"]  # inactive points are skipped


def test_a_pair_of_files_makes_landmark_pairs(mesh, tmp_path):
    pairs = np.array([[1, 2], [30, 40], [500, 600]])
    write_pair(tmp_path / "lm_source.mrk.json", None, mesh, mesh, pairs, ["a", "b", "c"])
    assert (tmp_path / "lm_target.mrk.json").exists()
    got, names = read_pairs(tmp_path / "lm_source.mrk.json", tmp_path / "lm_target.mrk.json", mesh, mesh)
    assert got.tolist() == pairs.tolist() and names == ["a", "b", "c"]
    with pytest.raises(LandmarkError, match="give the source's and the target's"):
        read_pairs(tmp_path / "lm_source.mrk.json", None, mesh, mesh)


@pytest.mark.parametrize("name, text, message", [
    ("bad.pp", "<PickedPoints><point x='a'/></PickedPoints>", "numeric"),
    ("bad.pp", "not xml", "PickedPoints"),
    ("bad.mrk.json", "{}", "markups"),
    ("empty.pp", "<PickedPoints></PickedPoints>", "no points"),
    ("x.txt", "1 2 3", ".pp or 3D Slicer"),
])
def test_bad_point_files_give_one_clear_message(mesh, tmp_path, name, text, message):
    (tmp_path / name).write_text(text)
    with pytest.raises(LandmarkError, match=message):
        read_points(tmp_path / name, mesh)
