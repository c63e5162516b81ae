"""ZoomOut from a landmark start (icskm_core.zoomout) and its place among a landmark start's candidates."""

from dataclasses import replace

import numpy as np
import pytest

from icskm_core import PRESETS
from icskm_core.anchors import landmark_anchors
from icskm_core.icskm import map_from_C
from icskm_core.mesh import Mesh
from icskm_core.pipeline import ZOOMOUT_KIND, match
from icskm_core.refine import pullback_C
from icskm_core.spectrum import compute_spectra
from icskm_core.zoomout import zoomout_iter


@pytest.fixture(scope="module")
def renumbered(blob_pair):
    """The blob with its vertices renumbered: an exact isometry whose truth is a known permutation."""
    X, _ = blob_pair
    perm = np.random.default_rng(4).permutation(X.n_vertices)  # new vertex i is old vertex perm[i]
    inv = np.argsort(perm)
    return X, Mesh(X.V[perm], inv[X.F], name="x renumbered"), inv  # truth: source vertex v -> inv[v]


def test_zoomout_grows_k_step_by_step_and_mends_a_noisy_start(renumbered):
    X, Y, truth = renumbered
    sx, sy = compute_spectra([X, Y], 40, cache=False, parallel=False)
    # the truth's C at k0 = 10 (map_from_C's convention: Phi_y[truth] C ~ Phi_x), spoilt by noise
    C0 = pullback_C(sx.evecs[:, :10], sx.mass, sy.evecs[truth, :10]).T
    C0 = C0 + 0.4 * np.random.default_rng(0).standard_normal(C0.shape) / np.sqrt(10)
    start = map_from_C(C0, sx.evecs, sy.evecs)
    # every vertex sampled: on a 642-vertex blob a smaller sample estimates the projection too coarsely at k = 40
    steps = list(zoomout_iter(sx.evecs, sy.evecs, sx.mass, C0, k=40, step=5, samples=10_000))
    assert [s.k for s in steps] == [10, 15, 20, 25, 30, 35, 40]
    assert all(s.p2p_xy is None for s in steps[:-1])
    assert np.mean(start == truth) < 0.5  # measured 0.27
    assert np.mean(steps[-1].p2p_xy == truth) > 0.95  # measured 1.0


def test_zoomout_on_every_vertex_projects_exactly_and_keeps_the_truth(renumbered):
    """Below SAMPLES vertices every vertex is in the steps: from the truth's C each step's C is the truth's
    projection (no Monte-Carlo error), and the map stays the truth; a 300-vertex sample does not."""
    X, Y, truth = renumbered
    sx, sy = compute_spectra([X, Y], 40, cache=False, parallel=False)
    C_true = lambda k: pullback_C(sx.evecs[:, :k], sx.mass, sy.evecs[truth, :k]).T  # noqa: E731
    steps = list(zoomout_iter(sx.evecs, sy.evecs, sx.mass, C_true(10), k=40))
    for s in steps:
        np.testing.assert_allclose(s.C, C_true(s.k), atol=1e-8)
    np.testing.assert_array_equal(steps[-1].p2p_xy, truth)
    sampled = list(zoomout_iter(sx.evecs, sy.evecs, sx.mass, C_true(10), k=40, samples=300))
    assert np.abs(sampled[-1].C - C_true(40)).max() > 0.05


def test_zoomout_on_a_sample_weighs_it_by_voronoi_cells(renumbered):
    """On a sample of the source, each vertex's mass goes to its nearest sample vertex: from the truth's C the
    projection stays near the truth's, and the map with it, where the sample's own masses (a Monte-Carlo sum)
    drift.  The target is searched whole here, so the quadrature alone differs."""
    X, Y, truth = renumbered
    sx, sy = compute_spectra([X, Y], 40, cache=False, parallel=False)
    C_true = lambda k: pullback_C(sx.evecs[:, :k], sx.mass, sy.evecs[truth, :k]).T  # noqa: E731
    err, right = {}, {}
    for cells in (False, True):
        for seed in range(3):
            last = list(zoomout_iter(sx.evecs, sy.evecs, sx.mass, C_true(10), k=40, samples=300, seed=seed,
                                     V_x=X.V if cells else None, target_samples=Y.n_vertices))[-1]
            err[cells, seed] = np.abs(last.C - C_true(40)).max()
            right[cells, seed] = np.mean(last.p2p_xy == truth)
    for seed in range(3):  # measured: cells 0.086 to 0.091 (maps 99.7 to 100 % right), Monte-Carlo 0.162 to 0.234
        assert err[True, seed] < 0.6 * err[False, seed]
        assert right[True, seed] > 0.99
    assert min(right[False, s] for s in range(3)) < 0.95


def test_zoomout_keeps_the_landmarks(renumbered):
    X, Y, truth = renumbered
    sx, sy = compute_spectra([X, Y], 30, cache=False, parallel=False)
    src = np.array([3, 200, 555])
    lm = np.stack([src, (truth[src] + 11) % Y.n_vertices], 1)  # off the truth: pinned means pinned
    a = landmark_anchors(X, Y, lm)
    C0 = np.eye(10)
    p = list(zoomout_iter(sx.evecs, sy.evecs, sx.mass, C0, k=30, samples=300, anchors=a))[-1].p2p_xy
    np.testing.assert_array_equal(p[src], lm[:, 1])


@pytest.mark.parametrize("margin, slack, kept", [(-1.0, float("inf"), "zoomout"), (1.0, float("inf"), "run"),
                                                  (-1.0, -1.0, "run")])
def test_a_landmark_start_keeps_zoomout_only_when_clearly_more_confident_and_as_descriptive(
        blob_pair, monkeypatch, margin, slack, kept):
    """The ZoomOut candidate is scored like a run and kept only with ZOOMOUT_MARGIN more confidence and a
    descriptor distance within ZOOMOUT_SLACK of the run's: either test alone can refuse it."""
    import icskm_core.pipeline as P

    monkeypatch.setattr(P, "ZOOMOUT_MARGIN", margin)
    monkeypatch.setattr(P, "ZOOMOUT_SLACK", slack)
    X, Y = blob_pair
    src = np.random.default_rng(5).choice(X.n_vertices, 6, replace=False)
    lm = np.stack([src, src], 1)
    # one run; the descriptor map off (its own test below)
    o = replace(PRESETS["default"], k=30, iters=6, samples=300, max_runs=1, landmark_auto=False, landmark_fit="off")
    assert o.landmark_zoomout
    events = []
    res = match(X, Y, o, landmarks=lm, init="landmarks", cache=False, parallel=False, progress=events.append)
    rows = res.init_info["restarts"]
    assert [r["kind"] for r in rows] == ["run", ZOOMOUT_KIND], rows
    assert any(getattr(e, "name", None) == "zoomout" for e in events)
    refined = [e.state.p2p_xy for e in events if isinstance(e, P.PolishStep) and e.name == "refine"][-1]
    if kept == "zoomout":
        assert res.init_info["kept_run"] == 1
        np.testing.assert_array_equal(res.p2p_xy, refined)
    else:
        assert res.init_info.get("kept_run", 0) == 0
        last_run_state = [e for e in events if isinstance(e, P.IterationState)][-1]
        np.testing.assert_array_equal(res.p2p_xy, last_run_state.p2p_xy)
    np.testing.assert_array_equal(res.p2p_xy[src], src)
    np.testing.assert_array_equal(res.p2p_yx[src], src)


def test_a_landmark_starts_zoomout_begins_at_the_run_kept(blob_pair, monkeypatch):
    """ZoomOut refines the run's map (ZOOMOUT_FROM "run"): its first C is the run's last map projected onto the
    first ZOOMOUT_K0 basis functions, not the landmarks' own start."""
    import icskm_core.pipeline as P

    X, Y = blob_pair
    src = np.random.default_rng(5).choice(X.n_vertices, 6, replace=False)
    o = replace(PRESETS["default"], k=30, iters=6, samples=300, max_runs=1, landmark_auto=False, landmark_fit="off")
    monkeypatch.setattr(P, "ZOOMOUT_K0", 12)
    seen = []
    real = P.zoomout_iter
    monkeypatch.setattr(P, "zoomout_iter", lambda *a, **kw: (seen.append(np.array(a[3])), real(*a, **kw))[1])
    events = []
    match(X, Y, o, landmarks=np.stack([src, src], 1), init="landmarks", cache=False, parallel=False,
          progress=events.append)
    run_map = [e for e in events if isinstance(e, P.IterationState)][-1].p2p_xy
    sx, sy = compute_spectra([X, Y], 30, cache=False, parallel=False)
    assert len(seen) == 1 and seen[0].shape == (12, 12)
    np.testing.assert_allclose(seen[0], pullback_C(sx.evecs[:, :12], sx.mass, sy.evecs[run_map, :12]).T, atol=1e-8)
    monkeypatch.setattr(P, "ZOOMOUT_FROM", "landmarks")
    match(X, Y, o, landmarks=np.stack([src, src], 1), init="landmarks", cache=False, parallel=False)
    assert seen[1].shape == (20, 20)  # the landmarks' own start (init.landmark_fmap, k0 = 20)


def test_the_paper_preset_has_no_zoomout_candidate(blob_pair):
    import icskm_core.pipeline as P

    X, Y = blob_pair
    src = np.random.default_rng(5).choice(X.n_vertices, 6, replace=False)
    o = replace(PRESETS["paper"], k=30, iters=4, samples=300)
    assert not o.landmark_zoomout and o.landmark_fit == "off"
    res = match(X, Y, o, landmarks=np.stack([src, src], 1), init="landmarks", cache=False, parallel=False)
    assert all(r["kind"] not in (ZOOMOUT_KIND, P.FIT_KIND) for r in res.init_info.get("restarts", []))


@pytest.mark.parametrize("margin", [float("-inf"), float("inf")])
def test_auto_zoomout_judges_zoomout_against_the_automatic_run(blob_pair, monkeypatch, margin):
    """With ``auto_zoomout`` an automatic start gets the ZoomOut candidate too: one ZoomOutJudged event hands over
    both maps, and the result is the one it says was kept (off by default: no event)."""
    import icskm_core.pipeline as P

    monkeypatch.setattr(P, "ZOOMOUT_MARGIN", margin)
    X, Y = blob_pair
    o = replace(PRESETS["default"], k=30, iters=6, samples=300, max_runs=1, other_way=False)
    assert not o.auto_zoomout
    events = []
    match(X, Y, o, cache=False, parallel=False, progress=events.append)
    assert not [e for e in events if isinstance(e, P.ZoomOutJudged)]
    events = []
    res = match(X, Y, replace(o, auto_zoomout=True), cache=False, parallel=False, progress=events.append)
    judged = [e for e in events if isinstance(e, P.ZoomOutJudged)]
    assert len(judged) == 1 and judged[0].kept == (margin < 0)
    run_state = [e for e in events if isinstance(e, P.IterationState)][-1]
    np.testing.assert_array_equal(judged[0].run_map, run_state.p2p_xy)
    assert judged[0].run_state is run_state
    np.testing.assert_array_equal(res.p2p_xy, judged[0].zoomout_maps[0] if judged[0].kept else run_state.p2p_xy)
    assert [r["kind"] for r in res.init_info["restarts"]] == ["run", ZOOMOUT_KIND]


@pytest.mark.parametrize("margin", [float("-inf"), float("inf")])
def test_a_warm_start_with_landmarks_gets_zoomout_from_the_map_it_keeps(blob_pair, monkeypatch, margin):
    """The studio's loop (a map given, landmarks added): with ``warm_zoomout`` ZoomOut begins at the candidate
    the warm start keeps (the run, or the map given, refined) and is judged against it; the result is the map
    the event says was kept.  Off, or with no landmarks, there is no ZoomOut."""
    import icskm_core.pipeline as P

    monkeypatch.setattr(P, "ZOOMOUT_MARGIN", margin)
    X, Y = blob_pair
    o = replace(PRESETS["default"], k=30, iters=6, samples=300, max_runs=1, other_way=False, warm_zoomout=False)
    given = match(X, Y, o, cache=False, parallel=False).p2p_xy
    src = np.random.default_rng(3).choice(X.n_vertices, 4, replace=False)
    lm = np.stack([src, src], 1)
    for options, landmarks in ((o, lm), (replace(o, warm_zoomout=True), None)):
        events = []
        match(X, Y, options, landmarks=landmarks, init=given, cache=False, parallel=False, progress=events.append)
        assert not [e for e in events if isinstance(e, P.ZoomOutJudged)]
    events, starts = [], []
    real_start = P._Matcher._zoomout_start
    monkeypatch.setattr(P._Matcher, "_zoomout_start",
                        lambda self, start, run: starts.append(run[3].xy.copy()) or real_start(self, start, run))
    res = match(X, Y, replace(o, warm_zoomout=True), landmarks=lm, init=given, cache=False, parallel=False,
                progress=events.append)
    judged = [e for e in events if isinstance(e, P.ZoomOutJudged)]
    assert len(judged) == 1 and judged[0].kept == (margin < 0)
    np.testing.assert_array_equal(starts[0], judged[0].run_map)  # ZoomOut began at the candidate judged against
    np.testing.assert_array_equal(res.p2p_xy, judged[0].zoomout_maps[0] if judged[0].kept else judged[0].run_map)
    kinds = [r["kind"] for r in res.init_info["restarts"]]
    assert kinds[-1] == ZOOMOUT_KIND and P.GIVEN_KIND in kinds
    assert np.all(res.p2p_xy[src] == src)  # the landmarks still hold


@pytest.mark.parametrize("variant", ["landmarks", "wks"])
@pytest.mark.parametrize("margin, kept", [(-1.0, True), (1.0, False)])
def test_the_descriptor_map_is_a_third_candidate_judged_by_confidence(renumbered, monkeypatch, variant, margin, kept):
    """With ``landmark_fit`` a landmark start scores a third candidate after ZoomOut: ZoomOut from a 30 x 30 map
    fitted to the landmarks' descriptors (and the WKS), refined.  It is kept when its confidence is at least the
    kept candidate's plus FIT_MARGIN, its maps go through the landmarks both ways, and on an exact isometry it
    finds the truth."""
    import icskm_core.pipeline as P

    monkeypatch.setattr(P, "FIT_MARGIN", margin)
    X, Y, truth = renumbered
    src = np.random.default_rng(5).choice(X.n_vertices, 5, replace=False)
    lm = np.stack([src, truth[src]], 1)
    o = replace(PRESETS["default"], k=40, iters=6, samples=300, max_runs=1, landmark_auto=False, landmark_fit=variant)
    fits, seen = [], []
    real = P._init.landmark_fmap
    monkeypatch.setattr(P._init, "landmark_fmap", lambda *a, **kw: (seen.append(kw), real(*a, **kw))[1])
    res = match(X, Y, o, landmarks=lm, init="landmarks", cache=False, parallel=False,
                progress=lambda e: fits.append(e) if isinstance(e, P.FitJudged) else None)
    assert [r["kind"] for r in res.init_info["restarts"]] == ["run", ZOOMOUT_KIND, P.FIT_KIND]
    fit_call = [kw for kw in seen if kw.get("k0") == P.ZOOMOUT_K0]
    assert len(fit_call) == 1 and (fit_call[0]["extra"] is not None) == (variant == "wks")
    assert len(fits) == 1 and fits[0].kept == kept
    fit_xy, fit_yx = fits[0].fit_maps
    assert np.mean(fit_xy == truth) > 0.95
    np.testing.assert_array_equal(fit_xy[src], truth[src])
    np.testing.assert_array_equal(fit_yx[truth[src]], src)
    if kept:
        assert res.init_info["kept_run"] == 2
        np.testing.assert_array_equal(res.p2p_xy, fit_xy)
    else:
        assert res.init_info.get("kept_run", 0) != 2
    np.testing.assert_array_equal(res.p2p_xy[src], truth[src])
    np.testing.assert_array_equal(res.p2p_yx[truth[src]], src)


def test_every_preset_but_paper_has_the_descriptor_map():
    assert {n: o.landmark_fit for n, o in PRESETS.items()} == {"paper": "off", "default": "wks", "accurate": "wks",
                                                                "thorough": "wks"}


def test_landmark_fit_is_checked():
    with pytest.raises(ValueError, match="landmark_fit"):
        replace(PRESETS["default"], landmark_fit="pyfm")
