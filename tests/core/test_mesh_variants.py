"""Every file variant the readers accept reads to the plain file's arrays (issue 18)."""

from __future__ import annotations

import numpy as np
import pytest

from icskm_core.errors import MeshError
from icskm_core.mesh import read_mesh
from tests.corpus.make_variants import REFUSED, write_variants


def _check_corpus(V, F, folder):
    carries = write_variants(V, F, folder)
    assert len(carries) >= 18
    for name, extra in carries.items():
        m = read_mesh(folder / name)
        tol = 1e-6 * max(1.0, float(np.abs(V).max())) if "binary" in name else 0.0  # float32 values
        np.testing.assert_allclose(m.V, V, atol=tol, rtol=0, err_msg=name)
        np.testing.assert_array_equal(m.F, F, err_msg=name)
        for attr in ("colors", "uv"):
            want, got = extra.get(attr), getattr(m, attr)
            if want is None:
                assert got is None, f"{name}: unexpected {attr}"
            else:
                assert got is not None, f"{name}: {attr} dropped"
                np.testing.assert_allclose(got, want, atol=1e-6, err_msg=f"{name} {attr}")


def test_variants_of_a_sphere_read_as_the_plain_file(tmp_path):
    from icskm_core.shapes import icosphere

    V, F = icosphere(2)
    _check_corpus(np.asarray(V), np.asarray(F), tmp_path)


@pytest.mark.data
def test_variants_of_a_development_mesh_read_as_the_plain_file(tmp_path, data):
    plain = read_mesh(data / "tosca" / "meshes" / "wolf0.off")
    _check_corpus(plain.V, plain.F, tmp_path)


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_other_dimensions_are_refused_by_name(tmp_path, name):
    p = tmp_path / name
    p.write_bytes(REFUSED[name])
    with pytest.raises(MeshError, match="other than 3 dimensions"):
        read_mesh(p)


@pytest.mark.parametrize("content, problem", [
    (b"COFF\n3 1 0\n0 0 0 1 0\n1 0 0\n0 1 0\n3 0 1 2\n", None),  # colours of mixed width: ignored, mesh read
    (b"NOFF\n3 1 0\n0 0 0 0 0\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n", "vertex 0: fewer than 6 values"),
    (b"OFF BINARY\n\x00\x00\x00\x03", "truncated before the counts"),
    (b"OFF BINARY\n\x00\x00\x00\x03\x00\x00\x00\x01\x00\x00\x00\x00" + b"\x00" * 20, "truncated"),
    (b"XOFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "unknown OFF header"),
])
def test_malformed_variants_give_one_clear_message(tmp_path, content, problem):
    p = tmp_path / "m.off"
    p.write_bytes(content)
    if problem is None:
        m = read_mesh(p)
        assert m.colors is None and m.n_faces == 1
    else:
        with pytest.raises(MeshError, match=problem):
            read_mesh(p)


def test_the_script_writes_the_corpus(tmp_path):
    from icskm_core.mesh import write_off
    from icskm_core.shapes import icosphere
    from tests.corpus.make_variants import main

    V, F = icosphere(1)
    write_off(tmp_path / "s.off", V, F)
    assert main([str(tmp_path / "s.off"), str(tmp_path / "out")]) == 0
    assert len(list((tmp_path / "out").iterdir())) >= 20
