import numpy as np
import pytest

from icskm_core import cache
from icskm_core.mesh import Mesh
from icskm_core.shapes import icosphere
from icskm_core.spectrum import compute_spectrum, eigenpairs, laplacian, residuals


@pytest.fixture(scope="module")
def sphere():
    return Mesh(*icosphere(4), name="sphere")  # 2562 vertices


def test_laplacian_identities(sphere):
    L, M = laplacian(sphere.V, sphere.F)
    assert abs(L - L.T).max() < 1e-12
    assert np.abs(L @ np.ones(sphere.n_vertices)).max() < 1e-9
    assert abs(M.diagonal().sum() - sphere.area) < 1e-9 * sphere.area
    x = np.random.default_rng(0).standard_normal(sphere.n_vertices)
    assert x @ (L @ x) > 0  # PSD, non-trivial


def test_sphere_spectrum_is_l_l_plus_1(sphere):
    spec = compute_spectrum(sphere, 25, cache=False)
    # unit area: radius^2 = 1 / (4 pi); unit-sphere eigenvalues l(l+1) with multiplicity 2l+1
    lam = spec.evals / (4 * np.pi)
    expected = np.concatenate([[l * (l + 1)] * (2 * l + 1) for l in range(5)])[:25]
    np.testing.assert_allclose(lam, expected, atol=0.02 * expected.max())
    assert spec.evals[0] == 0.0
    G = spec.evecs.T @ (spec.mass[:, None] * spec.evecs)
    np.testing.assert_allclose(G, np.eye(25), atol=1e-8)


def test_sliced_equals_single_window(sphere):
    L, M = laplacian(sphere.V / np.sqrt(sphere.area), sphere.F)
    w1, U1 = eigenpairs(L, M, 90, window=None)
    w2, U2 = eigenpairs(L, M, 90, window=25)
    np.testing.assert_allclose(w2, w1, rtol=1e-8, atol=1e-8)
    assert residuals(L, M, w2, U2).max() < 1e-8
    # same subspaces: projection of one basis onto the other is orthogonal
    Pm = U1.T @ (M @ U2)
    np.testing.assert_allclose(np.abs(np.linalg.svd(Pm, compute_uv=False)), 1.0, atol=1e-6)


def test_helper_process_gives_the_same_pairs(sphere):
    # the sphere's eigenvalues come in clusters of 2l+1: windows solved ahead must complete them, not duplicate them
    L, M = laplacian(sphere.V / np.sqrt(sphere.area), sphere.F)
    w1, U1 = eigenpairs(L, M, 121, window=30, workers=1)  # l <= 10: whole clusters
    w2, U2 = eigenpairs(L, M, 121, window=30, workers=2)
    np.testing.assert_allclose(w2, w1, rtol=1e-8, atol=1e-8)
    assert residuals(L, M, w2, U2).max() < 1e-8
    np.testing.assert_allclose(U2.T @ (M @ U2), np.eye(121), atol=1e-8)
    np.testing.assert_allclose(np.linalg.svd(U1.T @ (M @ U2), compute_uv=False), 1.0, atol=1e-6)


def test_a_failing_helper_costs_only_time(sphere, monkeypatch, caplog):
    import icskm_core.spectrum as spectrum

    def broken(self, args):
        raise RuntimeError("helper died")

    monkeypatch.setattr(spectrum.Helper, "_call", broken)
    L, M = laplacian(sphere.V / np.sqrt(sphere.area), sphere.F)
    w, U = eigenpairs(L, M, 120, window=30, workers=2)
    assert residuals(L, M, w, U).max() < 1e-8
    np.testing.assert_allclose(w, eigenpairs(L, M, 120, window=30, workers=1)[0], rtol=1e-8, atol=1e-8)
    assert "helper process failed" in caplog.text


def test_k_out_of_range(sphere):
    L, M = laplacian(sphere.V, sphere.F)
    with pytest.raises(ValueError, match="k must be"):
        eigenpairs(L, M, sphere.n_vertices)


def test_cache_roundtrip_and_corruption(sphere):
    cache.clear()
    a = compute_spectrum(sphere, 12)
    assert not a.from_cache
    b = compute_spectrum(sphere, 12)
    assert b.from_cache
    np.testing.assert_array_equal(a.evecs, b.evecs)
    # corrupt the entry: it must be detected, deleted and recomputed
    (entry,) = list(cache.cache_dir().glob("*.npz"))
    data = bytearray(entry.read_bytes())
    data[len(data) // 2 : len(data) // 2 + 64] = b"\0" * 64
    entry.write_bytes(bytes(data))
    c = compute_spectrum(sphere, 12)
    assert not c.from_cache
    np.testing.assert_allclose(c.evals, a.evals)
    assert compute_spectrum(sphere, 12).from_cache


def test_truncated_cache_entry_is_a_miss(sphere):
    cache.clear()
    compute_spectrum(sphere, 8)
    (entry,) = list(cache.cache_dir().glob("*.npz"))
    entry.write_bytes(entry.read_bytes()[:100])
    assert not compute_spectrum(sphere, 8).from_cache


def test_two_large_spectra_solved_in_worker_processes_equal_the_serial_ones(monkeypatch, caplog):
    import logging

    from icskm_core import spectrum as S
    from icskm_core.mesh import Mesh
    from icskm_core.shapes import bend, icosphere

    V, F = icosphere(4)  # 2562 vertices: lower the threshold rather than pay for big meshes
    monkeypatch.setattr(S, "PARALLEL_MIN_VERTICES", 1000)
    A, B = Mesh(V, F, name="a"), Mesh(bend(V, 0.7), F, name="b")
    with caplog.at_level(logging.INFO, logger="icskm_core.spectrum"):
        par = S.compute_spectra([A, B], 12, cache=False)
    assert "solved in 2 processes" in caplog.text
    ser = [S.compute_spectrum(m, 12, cache=False) for m in (A, B)]
    for p, s in zip(par, ser):
        np.testing.assert_allclose(p.evals, s.evals, rtol=1e-8, atol=1e-10)
        # eigenvectors up to sign (and rotation within the sphere's degenerate clusters): compare spans
        G = p.evecs.T @ (s.mass[:, None] * s.evecs)
        np.testing.assert_allclose(np.linalg.svd(G, compute_uv=False), 1.0, atol=1e-6)


def test_spectra_side_by_side_from_a_script_without_a_main_guard(tmp_path):
    # a spawned worker would import this script again and break (BrokenProcessPool): the helper is a plain subprocess
    import subprocess
    import sys

    script = tmp_path / "unguarded.py"
    script.write_text(
        "import icskm_core.spectrum as S\n"
        "from icskm_core.mesh import Mesh\n"
        "from icskm_core.shapes import icosphere\n"
        "S.PARALLEL_MIN_VERTICES = 100\n"
        "a, b = Mesh(*icosphere(3), name='a'), Mesh(*icosphere(3, radius=2.0), name='b')\n"
        "print('RUN')\n"
        "sa, sb = S.compute_spectra([a, b], 12, cache=False)\n"
        "print('OK', abs(sa.evals - sb.evals).max() < 1e-6)\n")
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.count("RUN") == 1 and "OK True" in r.stdout, r.stdout
