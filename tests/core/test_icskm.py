from dataclasses import replace

import numpy as np
import pytest

from icskm_core.icskm import Options, iterate, kernel_weights, penalty, run, solve_C
from icskm_core.kernels import Kernel, normalised_block, parse_kernel
from icskm_core.mesh import Mesh
from icskm_core.shapes import bend, icosphere
from icskm_core.spectrum import compute_spectrum


def _explicit_AB(P, Q, g_x, g_y):
    """The paper's m^2-row constraint matrices, built literally."""
    kX, kY = normalised_block(P, g_x), normalised_block(Q, g_y)
    m = len(P)
    A = np.concatenate([kX[s][:, None] * P[s][None, :] for s in range(m)])
    B = np.concatenate([kY[s][:, None] * Q[s][None, :] for s in range(m)])
    return A, B


def test_normal_equation_reduction_matches_explicit_constraints():
    rng = np.random.default_rng(3)
    m, k = 12, 6
    P, Q = rng.standard_normal((m, k)), rng.standard_normal((m, k))
    evals = np.concatenate([[0.0], np.sort(rng.uniform(1, 20, k - 1))])
    g = Kernel("gps").filter(evals)
    A, B = _explicit_AB(P, Q, g, g)
    w, u, dist = kernel_weights(P, Q, g, g)
    np.testing.assert_allclose(Q.T @ (Q * w[:, None]), B.T @ B, rtol=1e-10)
    np.testing.assert_allclose(Q.T @ (P * u[:, None]), B.T @ A, rtol=1e-10)
    kX, kY = normalised_block(P, g), normalised_block(Q, g)
    assert dist == pytest.approx(np.mean((kX - kY) ** 2), rel=1e-9)
    # and the regularised solution equals a direct least-squares solve per column
    W2 = penalty(evals, evals, np.diag(B.T @ B))
    C = solve_C(B.T @ B, B.T @ A, W2, 0.1)
    for j in range(k):
        Aj = np.concatenate([B, np.diag(np.sqrt(0.1 * W2[:, j]))])
        bj = np.concatenate([A[:, j], np.zeros(k)])
        np.testing.assert_allclose(C[:, j], np.linalg.lstsq(Aj, bj, rcond=None)[0], rtol=1e-6, atol=1e-9)


def test_penalty_handles_constant_function():
    evals = np.array([0.0, 2.0, 5.0])
    W2 = penalty(evals, evals, np.ones(3))
    assert np.all(np.isfinite(W2))
    assert W2[0, 0] == 0 and W2[1, 1] == 0 and W2[0, 1] > 0 and W2[1, 0] > 0


def test_kernels():
    assert parse_kernel("gps") == Kernel("gps")
    assert parse_kernel("heat:0.01") == Kernel("heat", 0.01)
    for bad in ("heat", "heat:x", "heat:-1", "wave"):
        with pytest.raises(ValueError):
            parse_kernel(bad)
    g = Kernel("gps").filter(np.array([0.0, 2.0]))
    assert g[0] == 0 and g[1] == 0.5


@pytest.fixture(scope="module")
def sphere_pair():
    V, F = icosphere(3)
    X = Mesh(V, F, name="x")
    Y = Mesh(bend(V * [2.0, 1.0, 1.0], 0.8), F, name="y")  # same vertex order
    return X, Y, compute_spectrum(X, 40, cache=False), compute_spectrum(Y, 40, cache=False)


def test_self_map_from_identity_stays_identity(sphere_pair):
    X, _, sx, _ = sphere_pair
    o = Options(k=30, iters=5, samples=300)
    res = run(sx.evecs, sx.evecs, sx.evals, sx.evals, np.arange(X.n_vertices), o)
    np.testing.assert_array_equal(res.p2p_xy, np.arange(X.n_vertices))
    np.testing.assert_array_equal(res.p2p_yx, np.arange(X.n_vertices))


def test_generator_yields_every_iteration_and_cancels(sphere_pair):
    X, Y, sx, sy = sphere_pair
    o = Options(k=20, iters=6, samples=200, k_start=5)
    gen = iterate(sx.evecs, sy.evecs, sx.evals, sy.evals, np.arange(X.n_vertices), o)
    states = [next(gen) for _ in range(3)]
    gen.close()  # cancelling is just stopping the iteration
    assert [s.iteration for s in states] == [1, 2, 3]
    assert [s.k for s in states] == [5, 8, 11]
    assert states[0].C.shape == (5, 5) and not states[0].C.flags.writeable
    assert states[-1].p2p_xy.shape == (X.n_vertices,)


@pytest.fixture(scope="module")
def blob():
    V, F = icosphere(3)
    r = 1 + 0.25 * np.sin(3 * V[:, 0] + 1) * np.cos(2 * V[:, 1]) + 0.15 * V[:, 2] ** 3  # no symmetry
    X = Mesh(V * r[:, None], F, name="blob")
    s = compute_spectrum(X, 40, cache=False)
    return X, X, s, s


@pytest.mark.parametrize("method", ["icskm", "icp"])
def test_refinement_repairs_a_scrambled_self_map(blob, method):
    X, Y, sx, sy = blob
    rng = np.random.default_rng(0)
    p0 = np.arange(X.n_vertices)
    noisy = rng.random(X.n_vertices) < 0.3
    p0[noisy] = rng.integers(0, Y.n_vertices, noisy.sum())
    o = Options(k=30, iters=10, samples=400, method=method, k_start=8, beta=1.0, orientation_filter=True)
    res = run(sx.evecs, sy.evecs, sx.evals, sy.evals, p0, o, F_x=X.F, V_y=Y.V, N_y=Y.vertex_normals)
    err = np.linalg.norm(Y.V[res.p2p_xy] - Y.V[np.arange(X.n_vertices)], axis=1)
    err0 = np.linalg.norm(Y.V[p0] - Y.V, axis=1)
    assert err.mean() < 0.25 * err0.mean()


def test_options_are_validated():
    with pytest.raises(ValueError, match="method"):
        Options(method="magic")
    with pytest.raises(ValueError, match="beta"):
        Options(beta=-1)
    with pytest.raises(ValueError, match="k_start"):
        Options(k=10, k_start=20)
    with pytest.raises(ValueError, match="iters"):
        Options(iters=0)


def test_iterate_checks_its_inputs(sphere_pair):
    X, Y, sx, sy = sphere_pair
    with pytest.raises(ValueError, match="spectra hold only"):
        next(iterate(sx.evecs, sy.evecs, sx.evals, sy.evals, np.arange(X.n_vertices), Options(k=100)))
    with pytest.raises(ValueError, match="p2p_init"):
        next(iterate(sx.evecs, sy.evecs, sx.evals, sy.evals, np.arange(5), Options(k=10)))
    with pytest.raises(ValueError, match="orientation"):
        next(iterate(sx.evecs, sy.evecs, sx.evals, sy.evals, np.arange(X.n_vertices), Options(k=10, orientation_filter=True)))


def test_per_vertex_distortion_is_zero_for_the_true_map_and_finds_a_bad_region(blob):
    from icskm_core.distortion import per_vertex_distortion

    X, _, sx, _ = blob
    ident = np.arange(X.n_vertices)
    anchors = np.arange(0, X.n_vertices, 7)
    d_self = per_vertex_distortion(sx.evecs, sx.evecs, sx.evals, sx.evals, ident, anchors)
    assert np.allclose(d_self, 0, atol=1e-20)
    bad = ident.copy()
    region = np.flatnonzero(X.V[:, 0] > 0.6)
    bad[region] = np.random.default_rng(0).permutation(region)  # scramble one cap
    d_bad = per_vertex_distortion(sx.evecs, sx.evecs, sx.evals, sx.evals, bad, anchors)
    assert np.median(d_bad[region]) > 10 * np.median(d_bad[np.setdiff1d(ident, region)]) + 1e-12


def test_landmark_functional_map_starts_near_the_truth(blob):
    from icskm_core.icskm import map_from_C
    from icskm_core.init import landmark_fmap

    X, Y, sx, sy = blob
    Yb = Mesh(bend(X.V, 0.5), X.F, name="bent")  # same vertex order: the truth is the identity
    syb = compute_spectrum(Yb, 40, cache=False)
    lm = np.array([[i, i] for i in (0, 100, 300, 500, 640)])
    C = landmark_fmap(X, Yb, sx, syb, lm, k0=12)
    assert C.shape == (12, 12)
    p2p = map_from_C(C, sx.evecs, syb.evecs)
    err = np.linalg.norm(Yb.V[p2p] - Yb.V, axis=1)
    rand = np.linalg.norm(Yb.V[np.random.default_rng(0).permutation(X.n_vertices)] - Yb.V, axis=1)
    assert err.mean() < 0.3 * rand.mean()
    with pytest.raises(ValueError, match="at least 3"):
        landmark_fmap(X, Yb, sx, syb, lm[:2])


def test_area_sampling_draws_by_vertex_area(blob):
    """Samples follow ``mass_x``: with all the area on the half of the vertices where the
    initial map is right, one iteration recovers the identity; drawn uniformly, the
    scrambled half spoils the fit."""
    X, Y, sx, sy = blob
    rng = np.random.default_rng(1)
    n = X.n_vertices
    bad = rng.random(n) < 0.5
    p0 = np.arange(n)
    p0[bad] = rng.permutation(np.flatnonzero(bad))  # scrambled among themselves
    mass = np.where(bad, 0.0, 1.0)
    o = Options(k=20, iters=1, samples=300, beta=0.0)

    def wrong(options):
        res = run(sx.evecs, sy.evecs, sx.evals, sy.evals, p0, options, mass_x=mass)
        return np.mean(res.p2p_xy != np.arange(n))

    assert wrong(replace(o, sampling="area")) < 0.02
    assert wrong(o) > 0.08  # measured 0.16 (area: 0)
    # more samples asked for than vertices with area (unreferenced vertices have none): all of those
    assert wrong(replace(o, sampling="area", samples=10 * n)) < 0.02
    with pytest.raises(ValueError, match="mass_x"):
        next(iterate(sx.evecs, sy.evecs, sx.evals, sy.evals, p0, replace(o, sampling="area")))
    with pytest.raises(ValueError, match="sampling"):
        Options(sampling="poisson")


def test_both_maps_of_a_state_reuse_the_dense_map_already_searched(sphere_pair, monkeypatch):
    """With the inverted file, ``maps()`` after ``p2p_xy`` searches the way back only, and gives what one
    pass over both ways gives."""
    import icskm_core.icskm as ic

    X, Y, sx, sy = sphere_pair
    o = Options(k=20, iters=3, samples=200, k_start=10, dense_nn="ivf")
    *_, last = iterate(sx.evecs, sy.evecs, sx.evals, sy.evals, np.arange(X.n_vertices), o)
    want = ic.maps_from_C(last.C, sx.evecs, sy.evecs, method="ivf")
    xy = last.p2p_xy
    searched = []
    real = ic.nearest_ivf
    monkeypatch.setattr(ic, "nearest_ivf", lambda Q, P, **kw: searched.append(len(Q)) or real(Q, P, **kw))
    got = last.maps()
    assert searched == [Y.n_vertices]  # the way back, not the way there again
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])
    assert got[0] is not xy and got[0].flags.writeable  # the caller's to change, as before
