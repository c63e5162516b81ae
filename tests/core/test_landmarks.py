"""Landmarks are constraints (issue 19): exact in both maps under every preset, drawn in every search,
and inconsistent pairs reported."""

from dataclasses import replace

import numpy as np
import pytest

from icskm_core import PRESETS
from icskm_core.anchors import inconsistent_landmarks, landmark_anchors
from icskm_core.mesh import Mesh
from icskm_core.pipeline import match
from icskm_core.shapes import bend


@pytest.fixture(scope="module")
def pair(blob_pair):
    return blob_pair


def _small(preset):
    return replace(PRESETS[preset], k=30, iters=6, samples=300, k_start=min(10, PRESETS[preset].k_start or 30),
                   polish=min(PRESETS[preset].polish, 1), restarts=min(PRESETS[preset].restarts, 2))


@pytest.mark.parametrize("preset", sorted(PRESETS))
@pytest.mark.parametrize("init", ["landmarks", "auto"])
def test_every_landmark_maps_to_its_partner_both_ways(pair, preset, init):
    X, Y = pair
    rng = np.random.default_rng(3)
    src = rng.choice(X.n_vertices, 12, replace=False)
    # partners deliberately off the truth: pinned means pinned, whatever the spectrum says
    tgt = (src + 7) % Y.n_vertices
    lm = np.stack([src, tgt], 1)
    res = match(X, Y, _small(preset), landmarks=lm, init=init, cache=False, parallel=False)
    np.testing.assert_array_equal(res.p2p_xy[src], tgt)
    np.testing.assert_array_equal(res.p2p_yx[tgt], src)


def test_a_warm_start_keeps_its_landmarks_too(pair):
    X, Y = pair
    lm = np.array([[5, 9], [100, 100], [400, 401]])
    res = match(X, Y, _small("default"), landmarks=lm, init=np.zeros(X.n_vertices, np.int64), cache=False, parallel=False)
    np.testing.assert_array_equal(res.p2p_xy[lm[:, 0]], lm[:, 1])


def test_the_features_draw_a_landmark_neighbourhood_to_its_partner(pair):
    """A map started wrong everywhere, with landmarks: the features pull the vertices near each landmark in."""
    X, Y = pair
    rng = np.random.default_rng(0)
    src = rng.choice(X.n_vertices, 20, replace=False)
    lm = np.stack([src, src], 1)
    near = np.unique(np.concatenate([np.argsort(np.linalg.norm(X.V - X.V[i], axis=1))[1:6] for i in src]))
    errs = {}
    for w in (0.0, 1.0):
        o = replace(_small("default"), landmark_weight=w, iters=3)
        res = match(X, Y, o, landmarks=lm, init=np.roll(np.arange(X.n_vertices), 57), cache=False, parallel=False)
        errs[w] = np.linalg.norm(Y.V[res.p2p_xy[near]] - Y.V[near], axis=1).mean()
    assert errs[1.0] < 0.5 * errs[0.0]


def test_a_swapped_pair_is_reported_and_true_pairs_are_not(pair):
    X, _ = pair
    Y = Mesh(bend(X.V, 0.3), X.F)  # nearly isometric: the check's premise
    from icskm_core.geodesic import farthest_point_sampling

    pts = farthest_point_sampling(X.V, 10)
    good = np.stack([pts, pts], 1)
    check = inconsistent_landmarks(landmark_anchors(X, Y, good))
    assert not check.suspect.any(), check.misfit
    bad = good.copy()
    bad[[2, 7], 1] = bad[[7, 2], 1]  # two targets swapped
    check = inconsistent_landmarks(landmark_anchors(X, Y, bad))
    assert set(np.flatnonzero(check.suspect)) == {2, 7}
    assert "landmark 3" in check.messages()[0]


def test_the_check_is_reported_in_the_result(pair):
    X, _ = pair
    Y = Mesh(bend(X.V, 0.3), X.F)
    from icskm_core.geodesic import farthest_point_sampling

    pts = farthest_point_sampling(X.V, 8)
    lm = np.stack([pts, pts], 1)
    lm[[0, 5], 1] = lm[[5, 0], 1]
    res = match(X, Y, _small("default"), landmarks=lm, init="landmarks", cache=False, parallel=False)
    assert res.init_info["landmarks"]["inconsistent"] == [0, 5]


def test_landmarks_on_a_map_wrong_everywhere_run_their_own_start(pair, monkeypatch):
    """The studio's loop on a map wrong everywhere (SCAPE: a body turned front to back): landmarks placed on it
    are pinned, but cannot pull the rest of it round.  With 3 or more, the landmarks' own start runs beside the
    warm start, and the ranking keeps the right map."""
    import icskm_core.pipeline as P
    from icskm_core.geodesic import farthest_point_sampling

    X, Y = pair  # one triangulation bent: the truth is the identity
    src = farthest_point_sampling(X.V, 5)
    lm = np.stack([src, src], 1)
    wrong = np.roll(np.arange(X.n_vertices), 57)

    def error(res):
        return np.median(np.linalg.norm(Y.V[res.p2p_xy] - Y.V, axis=1)) / np.sqrt(Y.area)

    res = match(X, Y, _small("default"), landmarks=lm, init=wrong, cache=False, parallel=False)
    runs = res.init_info["restarts"]  # the warm run, the landmarks' run, the map given refined
    assert [r["kind"] for r in runs] == ["run", "run", "map given, refined"], runs
    assert res.init_info["kept_run"] == 1, runs
    np.testing.assert_array_equal(res.p2p_xy[src], src)
    monkeypatch.setattr(P._Matcher, "_warm_alternatives", lambda self: 0)  # the warm start alone, as before
    alone = match(X, Y, _small("default"), landmarks=lm, init=wrong, cache=False, parallel=False)
    assert error(res) < 0.2 * error(alone), (error(res), error(alone))  # measured: 0.04 against 0.37 sqrt(area)


def test_the_landmark_misfit_is_zero_for_the_truth_and_grows_with_the_error(pair):
    X, Y = pair  # one triangulation bent: the truth is the identity
    rng = np.random.default_rng(1)
    src = rng.choice(X.n_vertices, 10, replace=False)
    a = landmark_anchors(X, Y, np.stack([src, src], 1))
    rows = rng.choice(X.n_vertices, 300, replace=False)
    truth = np.arange(X.n_vertices)
    # a bend keeps geodesic distances only roughly: the truth's misfit is small, not 0
    near = np.array([np.argsort(np.linalg.norm(Y.V - Y.V[v], axis=1))[3] for v in range(Y.n_vertices)])
    far = np.roll(truth, X.n_vertices // 2)
    m = [a.misfit(p, rows) for p in (truth, near, far)]
    assert m[0] < m[1] < m[2], m  # measured: 0.025, 0.036, 0.21
    assert landmark_anchors(X, X, np.stack([src, src], 1)).misfit(truth, rows) == 0.0


@pytest.mark.parametrize("n_landmarks, agreement, kept", [(3, 0.2, "map given, refined"), (3, 0.9, "run"),
                                                          (2, 0.2, "run")])
def test_run_again_rivals_are_told_apart_by_the_landmarks_agreeing_maps_by_confidence(pair, monkeypatch, n_landmarks,
                                                                                     agreement, kept):
    """Run again from the map shown (the studio's loop): the run is re-solved from the map, coarse to fine, and
    may land elsewhere (SCAPE mesh021 -> mesh026: 94.8 % within 0.05, run again with one landmark 36.1 %, the
    torso turned).  The map given, refined, is a candidate of its own.  Here the given map is the truth and the
    runs are made poor on purpose (3 samples per iteration), but are said to be the more confident: if the two
    maps are rivals, the landmark misfit decides and the map given is kept; if they agree, confidence decides.
    With 2 landmarks the misfit is not evidence enough (distances to two points do not fix a point): confidence
    decides rivals too."""
    import icskm_core.pipeline as P
    from icskm_core.confidence import Confidence
    from icskm_core.pipeline import PolishStep, RunScored, RunSelected, match_iter

    X, Y = pair
    lm = np.array([[0, 0], [40, 40], [300, 300]])[:n_landmarks]
    poor = replace(_small("default"), samples=3)
    # the warm run, the landmarks' own run (3 landmarks or more), the map given refined, the end
    values = iter([0.9] * (n_landmarks - 1) + [0.5, 0.5])
    monkeypatch.setattr(P, "map_confidence", lambda *a, **k: Confidence(next(values), {"isometry": 1.0}))
    monkeypatch.setattr(P, "map_agreement", lambda *a, **k: agreement)
    events = list(match_iter(X, Y, poor, landmarks=lm, init=np.arange(X.n_vertices), cache=False, parallel=False))
    refine = [ev for ev in events if isinstance(ev, PolishStep) and ev.name == "refine"]
    selected = [ev for ev in events if isinstance(ev, RunSelected)]
    scored = [ev for ev in events if isinstance(ev, RunScored)]
    assert len(refine) == 3 and len(selected) == 1, [ev.name for ev in events]
    assert [ev.kind for ev in scored] == ["run"] * (n_landmarks - 1) + ["map given, refined"]
    # the truth, refined, keeps the distances to the landmarks best (measured 0.025 against 0.026 and 0.028)
    assert scored[-1].misfit < min(ev.misfit for ev in scored[:-1]), [ev.misfit for ev in scored]
    assert (selected[0].state is None) == (kept == "map given, refined")
    np.testing.assert_array_equal(selected[0].maps[0][lm[:, 0]], lm[:, 1])
    if kept == "map given, refined":
        error = np.median(np.linalg.norm(Y.V[selected[0].maps[0]] - Y.V, axis=1)) / np.sqrt(Y.area)
        assert error < 0.02, error


def test_the_map_given_refined_is_reported_as_the_run_kept(pair):
    X, Y = pair
    lm = np.array([[0, 0], [40, 40], [300, 300]])
    res = match(X, Y, replace(_small("default"), samples=3), landmarks=lm, init=np.arange(X.n_vertices), cache=False,
                parallel=False)
    rows = res.init_info["restarts"]
    assert [r["kind"] for r in rows] == ["run", "run", "map given, refined"], rows
    assert all(r["landmark_misfit"] is not None for r in rows)
    assert res.init_info["kept_run"] in (0, 1, 2) and res.C.shape == (_small("default").k,) * 2
    np.testing.assert_array_equal(res.p2p_xy[lm[:, 0]], lm[:, 1])


def test_a_landmark_start_runs_the_automatic_start_beside_its_own(pair, monkeypatch):
    """``Options.landmark_auto``: the automatic start, the landmarks pinned, is the landmark start's second run
    (whatever ``max_runs`` says), and the runs' ranking chooses: a landmarks' own start spoiled (its functional
    map with every sign turned) loses to it."""
    import icskm_core.pipeline as P
    from icskm_core.geodesic import farthest_point_sampling

    X, Y = pair  # one triangulation bent: the truth is the identity
    src = farthest_point_sampling(X.V, 5)
    lm = np.stack([src, src], 1)
    spoiled = P._Matcher._landmark_C
    monkeypatch.setattr(P._Matcher, "_landmark_C", lambda self: -spoiled(self))

    def error(res):
        return np.median(np.linalg.norm(Y.V[res.p2p_xy] - Y.V, axis=1)) / np.sqrt(Y.area)

    o = replace(_small("default"), max_runs=1, landmark_zoomout=False, landmark_auto=False)
    alone = match(X, Y, o, landmarks=lm, init="landmarks", cache=False, parallel=False)
    assert len(alone.init_info.get("restarts", [])) == 0  # one run, not scored
    seen = []
    both = match(X, Y, replace(o, landmark_auto=True), landmarks=lm, init="landmarks", cache=False, parallel=False,
                 progress=lambda ev: seen.append(ev))
    runs = both.init_info["restarts"]
    assert [r["kind"] for r in runs] == ["run", "run"], runs
    assert any(isinstance(ev, P.RunStarted) and "the automatic start" in ev.detail for ev in seen)
    np.testing.assert_array_equal(both.p2p_xy[src], src)
    np.testing.assert_array_equal(both.p2p_yx[src], src)
    assert error(both) < 0.5 * error(alone), (error(both), error(alone))
    # the run kept is the more confident one (pipeline.LANDMARK_RANK), not the one with the lower residual
    last, run = {}, [0]
    for ev in seen:
        if isinstance(ev, P.RunStarted):
            run[0] = ev.run
        elif isinstance(ev, P.IterationState):
            last[run[0]] = ev.p2p_xy
    surer = max(runs, key=lambda r: r["confidence"])["run"]
    np.testing.assert_array_equal(both.p2p_xy, last[surer])
    # with the ZoomOut candidate, it begins at the run the ranking kept: here the automatic start's
    seen, run = {}, [0]

    def watch(ev):
        if isinstance(ev, P.RunStarted):
            run[0] = ev.run
        elif isinstance(ev, P.IterationState):
            seen[run[0]] = ev.p2p_xy
        elif isinstance(ev, P.ZoomOutJudged):
            seen["zoomout from"] = ev.run_map

    match(X, Y, replace(o, landmark_auto=True, landmark_zoomout=True), landmarks=lm, init="landmarks", cache=False,
          parallel=False, progress=watch)
    np.testing.assert_array_equal(seen["zoomout from"], seen[1])
    assert not np.array_equal(seen[0], seen[1])
