"""Image textures through a map, and the files that take them to other tools."""

import numpy as np
import pytest

from icskm_core import texture as T
from icskm_core.cli import main
from icskm_core.io import write_map
from icskm_core.mesh import read_mesh, write_off
from icskm_core.shapes import icosphere


@pytest.fixture(scope="module")
def sphere():
    V, F = icosphere(3)
    return V * np.array([1.0, 1.0, 2.5]), F  # longer along z: the main axis


def test_builtin_images():
    c = T.checkerboard(64, 8)
    assert c.shape == (64, 64, 3) and c.dtype == np.uint8
    assert c[0, 0, 0] != c[0, 8, 0] and c[0, 0, 0] == c[8, 8, 0]  # cells alternate
    g = T.uv_grid(128)
    assert g.shape == (128, 128, 3) and len(np.unique(g.reshape(-1, 3), axis=0)) > 32  # a colour per cell


@pytest.mark.parametrize("how", ["view", "cylinder", "sphere"])
def test_projections_cover_the_unit_square(sphere, how):
    V, F = sphere
    uv = T.project_uv(V, how)
    assert uv.shape == (len(V), 2) and uv.min() >= 0 and uv.max() <= 1 + 1e-9
    assert max(np.ptp(uv[:, 0]), np.ptp(uv[:, 1])) > 0.99 and min(np.ptp(uv[:, 0]), np.ptp(uv[:, 1])) > 0.3


def test_file_coordinates_need_a_file_that_has_them(sphere):
    V, _ = sphere
    with pytest.raises(ValueError, match="no texture coordinates"):
        T.project_uv(V, "file")
    np.testing.assert_array_equal(T.project_uv(V, "file", uv=V[:, :2]), V[:, :2])


def test_the_wrap_of_a_periodic_projection_is_mended(sphere):
    V, F = sphere
    uv = T.project_uv(V, "cylinder")
    raw = T.broken_cells(T.corner_uv(uv, F, periodic=False))
    mended = T.broken_cells(T.corner_uv(uv, F, periodic=True))
    assert raw > 2 * mended  # the seam tore a whole column of cells; mended, only the poles' few remain
    C = T.corner_uv(uv, F, periodic=True)
    assert np.all(np.abs(C[:, :, 0] - C[:, :1, 0]) <= 0.5 + 1e-12)


def test_a_right_map_keeps_the_cells_whole_and_a_wrong_one_tears_them(sphere):
    V, F = sphere
    uv = T.project_uv(V, "sphere")
    ident = T.broken_cells(T.corner_uv(T.pull_back(uv, np.arange(len(V))), F, True))
    wrong = T.broken_cells(T.corner_uv(T.pull_back(uv, np.random.default_rng(0).permutation(len(V))), F, True))
    assert ident < 0.05 and wrong > 0.5


def _parse_obj(path):
    vt, faces, mtl = [], [], None
    for line in path.read_text().splitlines():
        if line.startswith("vt "):
            vt.append([float(x) for x in line.split()[1:3]])
        elif line.startswith("f "):
            faces.append([[int(i) for i in c.split("/")] for c in line.split()[1:]])
        elif line.startswith("mtllib"):
            mtl = line.split()[1]
    return np.array(vt), np.array(faces), mtl


def test_textured_obj_opens_elsewhere_with_its_coordinates(sphere, tmp_path):
    V, F = sphere
    p2p_yx = np.random.default_rng(1).integers(0, len(V), len(V))
    C = T.corner_uv(T.pull_back(T.project_uv(V, "sphere"), p2p_yx), F, True)
    files = T.write_textured_obj(tmp_path / "t.obj", V, F, C, T.checkerboard(), normals=V / np.linalg.norm(V, axis=1)[:, None])
    assert [f.name for f in files] == ["t.obj", "t.mtl", "t.png"] and all(f.exists() for f in files)
    vt, faces, mtl = _parse_obj(tmp_path / "t.obj")
    assert mtl == "t.mtl" and "map_Kd t.png" in (tmp_path / "t.mtl").read_text()
    np.testing.assert_array_equal(faces[:, :, 0] - 1, F)  # positions: the mesh's own vertices
    np.testing.assert_allclose(vt[faces[:, :, 1] - 1], C, atol=1e-6)  # texture: the map's pull-back, per corner
    m = read_mesh(tmp_path / "t.obj")  # and the project's reader opens it too
    assert m.n_vertices == len(V) and m.uv is not None


def test_coloured_ply_reads_back(sphere, tmp_path):
    V, F = sphere
    rgb = (np.arange(len(V) * 3) % 256).astype(np.uint8).reshape(-1, 3)
    T.write_colour_ply(tmp_path / "c.ply", V, F, rgb)
    m = read_mesh(tmp_path / "c.ply")
    np.testing.assert_array_equal(m.F, F)
    np.testing.assert_array_equal((255 * m.colors).round().astype(np.uint8), rgb)


def test_cli_texture(sphere, tmp_path, capsys):
    V, F = sphere
    write_off(tmp_path / "a.off", V, F)
    write_map(tmp_path / "m.txt", np.arange(len(V)))
    assert main(["texture", str(tmp_path / "a.off"), str(tmp_path / "a.off"), str(tmp_path / "m.txt"), "--uv", "sphere",
                 "-o", str(tmp_path / "out.obj")]) == 0
    vt, faces, _ = _parse_obj(tmp_path / "out.obj")
    uv = T.project_uv(read_mesh(tmp_path / "a.off").V, "sphere")  # the coordinates of the file as read
    np.testing.assert_allclose(vt[faces[:, :, 1] - 1], T.corner_uv(uv, F, True), atol=1e-6)
    assert main(["texture", str(tmp_path / "a.off"), str(tmp_path / "a.off"), str(tmp_path / "m.txt"),
                 "--image", str(tmp_path / "missing.png"), "-o", str(tmp_path / "x.obj")]) == 2
    err = capsys.readouterr().err
    assert err.count("icskm: error:") == 1 and "no such file" in err and not (tmp_path / "x.obj").exists()
