import numpy as np

from icskm_core.nn import nearest, nearest_both, nearest_ivf


def _brute(Q, P):
    return np.argmin(((Q[:, None, :] - P[None, :, :]) ** 2).sum(-1), axis=1)


def test_exact_search_matches_brute_force():
    rng = np.random.default_rng(0)
    Q, P = rng.standard_normal((300, 12)), rng.standard_normal((500, 12))
    np.testing.assert_array_equal(nearest(Q, P), _brute(Q, P))
    xy, yx = nearest_both(Q, P)
    np.testing.assert_array_equal(xy, _brute(Q, P))
    np.testing.assert_array_equal(yx, _brute(P, Q))
    Q0 = Q.copy()
    nearest(Q, P)
    np.testing.assert_array_equal(Q, Q0)  # inputs are not modified


def test_exact_search_across_many_blocks_matches_brute_force():
    """Against 20,000 points a block holds only the floor of query rows: 200 queries span four blocks, and
    the nearest source row of each point (nearest_both's other direction) is the best over all of them."""
    from icskm_core.nn import _MIN_ROWS, _block_rows

    rng = np.random.default_rng(2)
    Q, P = rng.standard_normal((200, 8)), rng.standard_normal((20000, 8))
    assert _block_rows(len(P)) == _MIN_ROWS < len(Q)
    np.testing.assert_array_equal(nearest(Q, P), _brute(Q, P))
    xy, yx = nearest_both(Q, P)
    np.testing.assert_array_equal(xy, _brute(Q, P))
    np.testing.assert_array_equal(yx, np.concatenate([_brute(P[a:a + 2000], Q) for a in range(0, len(P), 2000)]))


def test_inverted_file_search_on_a_surface_like_embedding():
    # points on a smooth 2-manifold embedded in 40 dimensions, queries near them: like a spectral embedding
    rng = np.random.default_rng(1)
    uv = rng.uniform(0, 1, (20000, 2))
    freqs = rng.integers(1, 6, (40, 2))
    emb = lambda t: np.cos(2 * np.pi * t @ freqs.T) / np.sqrt(40)  # noqa: E731
    P = emb(uv)
    Q = emb(rng.uniform(0, 1, (3000, 2))) + 0.01 * rng.standard_normal((3000, 40))
    exact = nearest(Q, P)
    approx = nearest_ivf(Q, P)
    assert np.mean(approx == exact) > 0.99
    # where it differs, the neighbour found is nearly as close
    d = lambda idx: np.linalg.norm(Q - P[idx], axis=1)  # noqa: E731
    assert np.all(d(approx) <= d(exact) * 1.5 + 1e-9)
    # small inputs fall back to the exact search
    np.testing.assert_array_equal(nearest_ivf(Q[:50], P[:100]), nearest(Q[:50], P[:100]))


def test_the_probed_cells_are_the_set_argpartition_gives_ties_and_nans_included():
    """The inverted file's cells per query come from the n-th smallest value (np.partition) where no tie
    sits there, from np.argpartition where one does: the same set either way, so the same neighbours."""
    from icskm_core.nn import _smallest

    rng = np.random.default_rng(1)
    for trial in range(12):
        D = rng.standard_normal((300, 61)).astype(np.float32)
        if trial % 3 == 1:
            D = np.round(D, 1)  # many ties, at the n-th value too
        if trial % 3 == 2:
            D[rng.random(D.shape) < 0.02] = np.nan
        for n in (1, 4, 12, 60):
            got = _smallest(D, n)
            assert got.shape == (300, n)
            np.testing.assert_array_equal(np.sort(got, axis=1),
                                          np.sort(np.argpartition(D, n - 1, axis=1)[:, :n], axis=1))


def test_exact_search_on_a_spectral_like_embedding_is_nearest_to_float32_precision():
    """Near ties are real in spectral embeddings: every neighbour found (both ways) is the float64 nearest,
    or within float32 rounding of it."""
    rng = np.random.default_rng(3)
    uv = rng.uniform(0, 1, (6000, 2))
    freqs = rng.integers(1, 6, (30, 2))
    emb = lambda t: np.cos(2 * np.pi * t @ freqs.T) / np.sqrt(30)  # noqa: E731
    P, Q = emb(uv), emb(rng.uniform(0, 1, (1500, 2))) + 0.001 * rng.standard_normal((1500, 30))

    def close_enough(A, B, found):
        D = (A ** 2).sum(1)[:, None] + (B ** 2).sum(1)[None, :] - 2 * A @ B.T  # float64: exact enough here
        best, got = D.min(axis=1), D[np.arange(len(A)), found]
        scale = (A ** 2).sum(1) + (B ** 2).sum(1).max()  # the size of the terms the float32 sum rounds
        return np.all(got - best <= 1e-6 * scale)

    assert close_enough(Q, P, nearest(Q, P))
    xy, yx = nearest_both(Q, P)
    assert close_enough(Q, P, xy) and close_enough(P, Q, yx)
