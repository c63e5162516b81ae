import numpy as np
import pytest

from icskm_core.errors import MeshError
from icskm_core.mesh import Mesh, read_mesh, write_off
from icskm_core.shapes import icosphere


def _off(path, V, F, extra=""):
    lines = ["OFF", f"{len(V)} {len(F)} 0"] + [" ".join(map(str, v)) for v in V] + [f"{len(f)} " + " ".join(map(str, f)) for f in F]
    path.write_text("\n".join(lines) + "\n" + extra)
    return path


TRI = (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float), [[0, 1, 2], [1, 3, 2]])


def test_off_roundtrip_keeps_vertex_order(tmp_path):
    V, F = icosphere(1)
    write_off(tmp_path / "s.off", V, F)
    m = read_mesh(tmp_path / "s.off")
    np.testing.assert_allclose(m.V, V, rtol=1e-8)
    np.testing.assert_array_equal(m.F, F)


@pytest.mark.parametrize("ext", ["obj", "ply", "stl"])
def test_meshio_formats(tmp_path, ext):
    import meshio

    V, F = icosphere(1)
    p = tmp_path / f"s.{ext}"
    meshio.write(p, meshio.Mesh(V, [("triangle", F)]))
    m = read_mesh(p)
    assert m.n_faces == len(F)
    assert abs(m.area - Mesh(V, F).area) < 1e-6


def test_polygons_are_fan_triangulated(tmp_path):
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 1.5, 0]], float)
    m = read_mesh(_off(tmp_path / "q.off", V, [[0, 1, 2, 3], [3, 2, 4]]))
    assert m.n_faces == 3
    assert abs(m.area - (1 + 0.25)) < 1e-12


@pytest.mark.parametrize("content, message", [
    ("", "empty"),
    ("OFF\n4 2 0\n0 0 0\n1 0 0\n", "truncated"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n", "truncated"),
    ("OFF\n3 1 0\n0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n", "NaN"),
    ("OFF\n3 1 0\n0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n", "NaN"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "out of range"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "out of range"),
    ("OFF\nx y z\n", "header"),
    ("OFF\n1 1 0\n0 0 0\n3 0 0 0\n", "at least 3 vertices"),
    ("OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "no faces"),
    ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "malformed"),
])
def test_bad_off_files(tmp_path, content, message):
    p = tmp_path / "bad.off"
    p.write_text(content)
    with pytest.raises(MeshError, match=message) as exc:
        read_mesh(p)
    assert "bad.off" in str(exc.value)


def test_binary_garbage_and_missing_files(tmp_path):
    rng = np.random.default_rng(0)
    for ext in ("off", "obj", "ply", "stl"):
        p = tmp_path / f"g.{ext}"
        p.write_bytes(rng.integers(0, 256, 2000, dtype=np.uint8).tobytes())
        with pytest.raises(MeshError):
            read_mesh(p)
    with pytest.raises(MeshError, match="no such file"):
        read_mesh(tmp_path / "missing.off")
    (tmp_path / "x.vtk").write_text("# vtk DataFile Version 2.0\n")
    with pytest.raises(MeshError, match="unsupported"):
        read_mesh(tmp_path / "x.vtk")
    with pytest.raises(MeshError, match="folder"):
        (tmp_path / "d.off").mkdir()
        read_mesh(tmp_path / "d.off")


def test_topology_report_finds_defects():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5], [3, 0, 0], [4, 0, 0], [3, 1, 0], [0, 0, 1]], float)
    F = np.array([[0, 1, 2], [0, 1, 2], [4, 5, 6], [0, 1, 7], [0, 0, 1]])
    rep = Mesh(V, F).report
    assert rep.n_unreferenced == 1  # vertex 3
    assert rep.n_duplicate_faces == 1
    assert rep.n_components == 2
    assert rep.n_nonmanifold_edges == 1  # edge 0-1 in three faces
    assert rep.n_degenerate_faces == 1
    assert len(rep.warnings) == 5


def test_clean_sphere_has_no_warnings():
    assert Mesh(*icosphere(2)).report.warnings == []


def test_mesh_arrays_are_read_only():
    m = Mesh(*icosphere(1))
    with pytest.raises(ValueError):
        m.V[0, 0] = 1.0


def test_array_validation_messages():
    V, F = icosphere(1)
    with pytest.raises(MeshError, match=r"\(n, 3\)"):
        Mesh(V[:, :2], F)
    with pytest.raises(MeshError, match=r"\(m, 3\)"):
        Mesh(V, np.zeros((3, 4), int))
    with pytest.raises(MeshError, match="integers"):
        Mesh(V, F + 0.5)


def test_fast_off_path_agrees_with_the_line_parser_and_steps_aside_for_odd_layouts(tmp_path):
    from icskm_core import mesh as M
    from icskm_core import readers as R
    from icskm_core.errors import MeshError
    from icskm_core.shapes import icosphere

    V, F = icosphere(2)
    body = "".join(f"{x:.17g} {y:.17g} {z:.17g}\n" for x, y, z in V) + "".join(f"3 {a} {b} {c}\n" for a, b, c in F)
    text = f"OFF\n{len(V)} {len(F)} 0\n" + body
    fast = R._parse_off_fast(text)
    assert fast is not None
    slow = R.parse_off(f"OFF\n# a comment sends this to the line parser\n{len(V)} {len(F)} 0\n{body}".encode(), "x.off")
    np.testing.assert_array_equal(fast[0], slow.V)
    np.testing.assert_array_equal(fast[1], slow.F)
    np.testing.assert_array_equal(fast[0], V)
    # same token count, wrong layout: a 4-value vertex line and a face missing an index
    bad = "OFF\n3 1 0\n0 0 0 9\n1 0 0\n0 1\n3 0 1 2\n"
    assert R._parse_off_fast(bad) is None
    p = tmp_path / "bad.off"
    p.write_text(bad)
    with pytest.raises(MeshError, match="vertex 2"):
        M.read_mesh(p)


def test_row_keys_find_what_unique_rows_find():
    """The topology checks count faces and edges through one int64 key per row: the same first
    occurrences and counts as ``np.unique(rows, axis=0)``, and the rows themselves where keys would overflow."""
    from icskm_core.validation import _row_keys

    rng = np.random.default_rng(0)
    for n, width in ((4, 3), (60, 2), (100_000, 3)):
        R = rng.integers(0, n, size=(5000, width))
        R = np.vstack([R, R[rng.integers(0, len(R), 800)]])  # repeated rows
        want = np.unique(R, axis=0, return_index=True, return_counts=True)
        got = np.unique(_row_keys(R, n), axis=0, return_index=True, return_counts=True)
        np.testing.assert_array_equal(got[1], want[1])
        np.testing.assert_array_equal(got[2], want[2])
    big = np.array([[3, 1, 2], [3, 1, 2]])
    np.testing.assert_array_equal(_row_keys(big, 2**22), big)  # (2^22)^3 > 2^63: no key
