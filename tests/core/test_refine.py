from dataclasses import replace

import numpy as np
import pytest

from icskm_core.icskm import Options
from icskm_core.pipeline import Phase, RunScored, RunSelected, match, match_iter
from icskm_core.refine import bijective_refine, bijective_refine_iter, pullback_C, pullback_residual
from icskm_core.spectrum import compute_spectrum


@pytest.fixture(scope="module")
def pair(blob_pair):
    X, Y = blob_pair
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
    assert names == ["anchors", "init", "maps", "polish", "polish", "confidence"]
    res = match(X, Y, o, landmarks=lm, init="landmarks", spectra=(sx, sy))
    assert "polish" in res.timings and res.timings["polish"] > 0
    last = events[-2].state
    np.testing.assert_array_equal(res.p2p_xy, last.p2p_xy)
    np.testing.assert_array_equal(res.p2p_yx, last.p2p_yx)
    plain = match(X, Y, Options(k=30, iters=8, samples=300, k_start=6, beta=1.0), landmarks=lm, init="landmarks", spectra=(sx, sy))
    assert "polish" not in plain.timings
    err = lambda p: np.linalg.norm(Y.V[p] - Y.V, axis=1).mean()  # noqa: E731
    assert err(res.p2p_xy) <= err(plain.p2p_xy) + 1e-12


def test_pullback_residual_is_zero_for_the_identity_and_grows_as_the_map_tears(pair):
    X, _, sx, _ = pair
    ident = np.arange(X.n_vertices)
    score = lambda p: pullback_residual(sx.evecs, sx.evecs, sx.mass, sx.mass, p, p, k=20)  # noqa: E731
    assert score(ident) < 1e-10
    rng = np.random.default_rng(0)
    scores = []
    for frac in (0.02, 0.1, 0.3):
        p = ident.copy()
        moved = rng.choice(X.n_vertices, int(frac * X.n_vertices), replace=False)
        p[moved] = rng.permutation(moved)  # those vertices land anywhere among themselves: a torn map
        scores.append(score(p))
    assert scores[0] > 1e-3 and scores[0] < scores[1] < scores[2]


def test_restarts_after_a_landmark_start_keep_the_most_confident_run(pair):
    """After a landmark start the confident runs are ranked by confidence (``pipeline.LANDMARK_RANK``); the
    automatic path's ranking by the pullback residual is ``test_keep_run_weighs_rival_runs_by_their_descriptors``'s."""
    X, Y, sx, sy = pair
    lm = np.array([[i, i] for i in (0, 40, 200, 400, 600)])
    base = Options(k=30, iters=6, samples=150, k_start=6, beta=1.0, seed=3)
    o = replace(base, restarts=3)
    events = list(match_iter(X, Y, o, landmarks=lm, init="landmarks", spectra=(sx, sy)))
    names = [e.name for e in events if isinstance(e, Phase)]
    # the landmarks' start first, then fresh automatic inits (the landmarks still in every sample)
    assert names == (["anchors", "init", "restart", "candidate"] + ["reinit", "restart", "candidate"] * 2
                     + ["select", "confidence"])
    cands = [{"run": e.run, "score": e.score, "orientation": e.orientation, "confidence": e.confidence}
             for e in events if isinstance(e, RunScored)]
    values = [c["confidence"].value for c in cands]
    kept = next(e.run for e in events if isinstance(e, RunSelected))
    # confident first, then orientation (a bent blob: every run keeps it), then the highest confidence
    assert all(not c["confidence"].low and c["orientation"] > 0.5 for c in cands) and values[kept] == max(values)
    assert max(values) > min(values)  # the runs differ in confidence: the choice is not vacuous
    res = match(X, Y, o, landmarks=lm, init="landmarks", spectra=(sx, sy))
    assert res.init_info["kept_run"] == kept
    assert [r["seed"] for r in res.init_info["restarts"]] == [3, 4, 5]
    assert len(res.history) == 18 and [h["run"] for h in res.history[::6]] == [0, 1, 2]
    # the kept run is the single run with its seed and start, and its maps are the result
    single = match(X, Y, replace(base, seed=3 + kept), landmarks=lm, init="landmarks" if kept == 0 else "auto",
                   spectra=(sx, sy))
    np.testing.assert_array_equal(res.p2p_xy, single.p2p_xy)
    np.testing.assert_array_equal(res.p2p_yx, single.p2p_yx)
    np.testing.assert_allclose(res.C, single.C)
    scores = [c["score"] for c in cands]
    assert pullback_residual(sx.evecs, sy.evecs, sx.mass, sy.mass, res.p2p_xy, res.p2p_yx) == pytest.approx(scores[kept])
    with pytest.raises(ValueError, match="restarts"):
        Options(restarts=0)


def test_runs_start_from_the_alternatives_then_the_chosen_start_again():
    from icskm_core.init import Start

    a, b, c = (Start(C=np.eye(3) * v) for v in (1.0, 2.0, 3.0))
    s = Start(C=a.C, alternatives=(b, c))
    runs = s.runs(5)
    assert [r.C[0, 0] for r in runs] == [1.0, 2.0, 3.0, 1.0, 1.0]
    assert all(r.alternatives == () for r in runs)
    assert [r.C[0, 0] for r in Start(C=a.C).runs(2)] == [1.0, 1.0]


def test_automatic_restarts_use_the_runner_ups_then_fresh_inits(pair):
    X, Y, sx, sy = pair
    o = Options(k=30, iters=4, samples=150, k_start=6, beta=1.0, restarts=3)
    events = list(match_iter(X, Y, o, init="auto", spectra=(sx, sy)))
    init = next(e for e in events if isinstance(e, Phase) and e.name == "init")
    n_alt = len(init.start.alternatives)
    reinits = [e for e in events if isinstance(e, Phase) and e.name == "reinit"]
    assert len(reinits) == max(0, 2 - n_alt)
    assert [e.detail.split("seed ")[1].rstrip(")") for e in reinits] == [str(r) for r in range(1 + n_alt, 3)]
    assert sum(isinstance(e, Phase) and e.name == "candidate" for e in events) == 3
