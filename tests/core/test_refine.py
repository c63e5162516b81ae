import numpy as np
import pytest

from icskm_core.icskm import Options
from icskm_core.mesh import Mesh
from icskm_core.pipeline import Phase, match, match_iter
from icskm_core.refine import bijective_refine, bijective_refine_iter, pullback_C
from icskm_core.shapes import bend, icosphere
from icskm_core.spectrum import compute_spectrum


@pytest.fixture(scope="module")
def pair():
    V, F = icosphere(3)
    r = 1 + 0.25 * np.sin(3 * V[:, 0] + 1) * np.cos(2 * V[:, 1]) + 0.15 * V[:, 2] ** 3  # no symmetry
    X = Mesh(V * r[:, None], F, name="x")
    Y = Mesh(bend(V * r[:, None], 0.6), F, name="y")  # same vertex order: the truth is the identity
    return X, Y, compute_spectrum(X, 40, cache=False), compute_spectrum(Y, 40, cache=False)


def test_pullback_of_the_identity_is_the_identity_matrix(pair):
    X, _, sx, _ = pair
    C = pullback_C(sx.evecs, sx.mass, sx.evecs[np.arange(X.n_vertices)])
    np.testing.assert_allclose(C, np.eye(sx.k), atol=1e-8)


@pytest.mark.parametrize("search", ["exact", "ivf"])
def test_the_true_self_map_is_a_fixed_point(pair, search):
    X, _, sx, _ = pair
    ident = np.arange(X.n_vertices)
    p_xy, p_yx = bijective_refine(sx.evecs, sx.evecs, sx.mass, sx.mass, ident, ident, k=30, iters=2, search=search)
    np.testing.assert_array_equal(p_xy, ident)
    np.testing.assert_array_equal(p_yx, ident)


def test_refinement_reduces_the_error_of_a_noisy_map(pair):
    X, Y, sx, sy = pair
    rng = np.random.default_rng(1)
    ident = np.arange(X.n_vertices)
    # a locally scrambled map: every vertex sent to a random vertex among its 30 nearest
    from scipy.spatial import cKDTree

    nbrs = cKDTree(Y.V).query(Y.V, 30)[1]
    noisy_xy = nbrs[ident, rng.integers(0, 30, X.n_vertices)]
    noisy_yx = nbrs[ident, rng.integers(0, 30, X.n_vertices)]
    err0 = np.linalg.norm(Y.V[noisy_xy] - Y.V, axis=1).mean()
    states = list(bijective_refine_iter(sx.evecs, sy.evecs, sx.mass, sy.mass, noisy_xy, noisy_yx, k=30, iters=3,
                                        search="exact"))
    assert [s.iteration for s in states] == [1, 2, 3]
    assert not states[-1].p2p_xy.flags.writeable
    err = np.linalg.norm(Y.V[states[-1].p2p_xy] - Y.V, axis=1).mean()
    err_back = np.linalg.norm(X.V[states[-1].p2p_yx] - X.V, axis=1).mean()
    assert err < 0.5 * err0
    assert err_back < 0.5 * err0


def test_refinement_checks_its_inputs(pair):
    X, _, sx, _ = pair
    with pytest.raises(ValueError, match="search"):
        next(bijective_refine_iter(sx.evecs, sx.evecs, sx.mass, sx.mass, np.arange(X.n_vertices), np.arange(X.n_vertices), search="kd"))
    with pytest.raises(ValueError, match="one entry per vertex"):
        next(bijective_refine_iter(sx.evecs, sx.evecs, sx.mass, sx.mass, np.arange(5), np.arange(X.n_vertices)))
    with pytest.raises(ValueError, match="polish"):
        Options(polish=-1)


def test_match_polishes_when_asked(pair):
    X, Y, sx, sy = pair
    lm = np.array([[i, i] for i in (0, 40, 200, 400, 600)])
    o = Options(k=30, iters=8, samples=300, k_start=6, beta=1.0, polish=2)
    events = list(match_iter(X, Y, o, landmarks=lm, init="landmarks", spectra=(sx, sy)))
    names = [e.name for e in events if isinstance(e, Phase)]
    assert names == ["init", "maps", "polish", "polish"]
    res = match(X, Y, o, landmarks=lm, init="landmarks", spectra=(sx, sy))
    assert "polish" in res.timings and res.timings["polish"] > 0
    last = events[-1].payload
    np.testing.assert_array_equal(res.p2p_xy, last.p2p_xy)
    np.testing.assert_array_equal(res.p2p_yx, last.p2p_yx)
    plain = match(X, Y, Options(k=30, iters=8, samples=300, k_start=6, beta=1.0), landmarks=lm, init="landmarks", spectra=(sx, sy))
    assert "polish" not in plain.timings
    err = lambda p: np.linalg.norm(Y.V[p] - Y.V, axis=1).mean()  # noqa: E731
    assert err(res.p2p_xy) <= err(plain.p2p_xy) + 1e-12
