"""The confidence (issue 15): high on the truth, low on a mirrored, an end-for-end and a scrambled map;
in the result and on the CLI's last line."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from icskm_core import read_mesh
from icskm_core.confidence import LOW, UNSURE, IsometryProbe, map_confidence
from icskm_core.orientation import OrientationProbe

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def demo():
    X = read_mesh(ROOT / "assets/demo_source.off")
    Y = read_mesh(ROOT / "assets/demo_target.off")  # same vertex order: the truth is the identity
    return X, Y, IsometryProbe(X, Y), OrientationProbe(X)


def _conf(demo, p2p):
    X, Y, iso, ori = demo
    return map_confidence(X, Y, p2p, isometry=iso, orientation=ori)


def test_the_truth_is_trusted(demo):
    X = demo[0]
    c = _conf(demo, np.arange(X.n_vertices))
    assert c.value >= 0.8 and not c.low, c
    assert set(c.parts) == {"isometry", "orientation"}


def test_a_mirror_image_is_not(demo):
    X, Y = demo[:2]
    mirror = cKDTree(Y.V).query(Y.V * [-1, 1, 1])[1]  # the demo figure's symmetry: x -> -x
    c = _conf(demo, mirror[np.arange(X.n_vertices)])
    assert c.low and c.parts["orientation"] < 0.2 and c.parts["isometry"] > 0.5, c  # distances kept, orientation not


def test_a_folded_map_is_not(demo):
    """The upper half of the figure laid onto the lower half: distances across the fold are torn."""
    X, Y = demo[:2]
    z0 = np.median(Y.V[:, 2])
    folded = Y.V.copy()
    up = folded[:, 2] > z0
    folded[up, 2] = 2 * z0 - folded[up, 2]
    c = _conf(demo, cKDTree(Y.V).query(folded)[1])
    assert c.low and c.parts["isometry"] < 0.8, c


def test_a_scrambled_map_is_not(demo):
    X, Y = demo[:2]
    c = _conf(demo, np.random.default_rng(0).integers(0, Y.n_vertices, X.n_vertices))
    assert c.low and c.value < 0.2, c


def test_confidence_is_in_the_result_and_the_cli_line(tmp_path, capsys):
    from icskm_core.cli import main

    src, tgt = ROOT / "assets/demo_source.off", ROOT / "assets/demo_target.off"
    rep = tmp_path / "r.json"
    assert main(["match", str(src), str(tgt), "-o", str(tmp_path / "m.txt"), "--k", "40", "--iters", "8",
                 "--report", str(rep), "--no-cache"]) == 0
    last = capsys.readouterr().err.strip().splitlines()[-1]
    # the demo star is symmetric: without landmarks its runner-up start ends in another map as good, and says so
    assert last.removeprefix("icskm: warning: ").startswith("confidence ") and "isometry" in last and "orientation" in last
    import json

    c = json.loads(rep.read_text())["confidence"]
    assert 0 <= c["value"] <= 1 and c["low"] == (c["value"] < LOW)


def test_adaptive_effort_runs_more_only_when_unsure(demo, monkeypatch):
    """max_runs: a confident first run ends the match; low ones get more runs (fresh starts), and the
    most confident is kept; a warm start is never run again (it would start from the same map)."""
    from dataclasses import replace

    import icskm_core.pipeline as P
    from icskm_core import PRESETS, compute_spectrum
    from icskm_core.confidence import Confidence

    X, Y = demo[:2]
    o = replace(PRESETS["default"], k=30, iters=4, samples=300, k_start=10, max_runs=3, other_way=False)
    real = P._init.automatic_start

    inits = {}

    def no_runner_up(*a, **k):  # the demo star's init finds one: here only the low-confidence rule is tested
        if not inits:  # solved once: here only how many runs are made matters, not where they start
            start, info = real(*a, **k)
            inits["start"] = replace(start, alternatives=()), info
        return inits["start"]

    monkeypatch.setattr(P._init, "automatic_start", no_runner_up)
    spectra = (compute_spectrum(X, o.k, cache=False), compute_spectrum(Y, o.k, cache=False))  # solved once

    def runs(init, values):
        calls = iter(values)
        monkeypatch.setattr(P, "map_confidence", lambda *a, **k: Confidence(next(calls), {"isometry": 1.0, "orientation": 1.0}))
        events = list(P.match_iter(X, Y, o, init=init, spectra=spectra, parallel=False))
        names = [e.name for e in events if isinstance(e, P.Phase)]
        return names, events[-1].confidence

    names, conf = runs("auto", [0.9])
    assert names.count("candidate") == 1 and "select" not in names and not conf.low
    names, conf = runs("auto", [0.2, 0.3, 0.1])  # unsure three times: three runs, the best of them kept
    assert names.count("candidate") == 3 and names.count("restart") == 2 and conf.value == 0.3
    names, conf = runs("auto", [0.2, 0.85])  # the second run is sure: no third
    assert names.count("candidate") == 2 and conf.value == 0.85
    # not low (no flag) but unsure: an automatic start is worth another run, a landmark start keeps its rule
    assert LOW <= 0.75 < UNSURE
    names, conf = runs("auto", [0.75, 0.1, 0.2])  # (under the old rule, flag = effort, one run)
    assert names.count("candidate") == 3 and conf.value == 0.75 and not conf.low
    n = min(X.n_vertices, Y.n_vertices)
    lm = np.stack([np.arange(0, n, n // 5)[:5]] * 2, 1)
    monkeypatch.setattr(P, "map_confidence", lambda *a, **k: Confidence(0.75, {"isometry": 1.0, "orientation": 1.0}))
    events = list(P.match_iter(X, Y, o, landmarks=lm, init="landmarks", spectra=spectra, parallel=False))
    names = [e.name for e in events if isinstance(e, P.Phase)]
    # two runs (the landmarks' own start, then the automatic start: landmark_auto), not low: no third; beside them
    # the landmark start's ZoomOut candidate and its descriptor map (scored too, never runs)
    assert o.landmark_auto
    assert names.count("restart") == 1 and names.count("candidate") == 2 + o.landmark_zoomout + (o.landmark_fit != "off")
    scrambled = np.random.default_rng(1).integers(0, Y.n_vertices, X.n_vertices)
    names, conf = runs(scrambled, [0.1, 0.2])  # the run and the map given refined; never a restart
    assert names.count("candidate") == 2 and "restart" not in names and conf.low and conf.value == 0.2


def test_two_confident_runs_that_disagree_are_low(demo, monkeypatch):
    """The init offers a runner-up start; both runs look confident but end in different maps: ambiguous, low."""
    from dataclasses import replace

    import icskm_core.pipeline as P
    from icskm_core import PRESETS
    from icskm_core.confidence import Confidence, map_agreement, with_agreement
    from icskm_core.init import Start

    X, Y = demo[:2]
    ident = np.arange(X.n_vertices)
    assert map_agreement(Y, ident, ident, ident) == 1.0
    c = with_agreement(Confidence(0.9, {"isometry": 0.9, "orientation": 1.0}), 0.5)
    assert c.value == pytest.approx(0.45) and c.parts["agreement"] == 0.5
    mirror = cKDTree(Y.V).query(Y.V * [-1, 1, 1])[1]
    start = Start(p2p=ident.copy(), alternatives=(Start(p2p=mirror[ident]),))
    monkeypatch.setattr(P._init, "automatic_start", lambda *a, **k: (start, {"alternatives": 1}))
    monkeypatch.setattr(P, "map_confidence", lambda *a, **k: Confidence(0.9, {"isometry": 0.9, "orientation": 1.0}))
    # max_runs 3: the runner-up is run (the other way is off: only the runs' agreement is tested)
    o = replace(PRESETS["default"], k=30, iters=2, samples=300, k_start=10, other_way=False)
    events = list(P.match_iter(X, Y, o, cache=False, parallel=False))
    names = [e.name for e in events if isinstance(e, P.Phase)]
    conf = events[-1].confidence
    assert names.count("candidate") == 2 and conf.low and conf.parts["agreement"] < 0.5, conf


@pytest.mark.parametrize("first, second", [(0.95, 0.85), (0.85, 0.95)])
def test_a_disagreeing_run_lowers_the_confidence_only_when_it_is_at_least_as_confident(demo, monkeypatch, first,
                                                                                         second):
    """Two confident runs that end in different maps (the chosen start and its mirror image): the map kept is
    marked ambiguous only when the other run is at least as confident.  A less confident rival (mesh027 ->
    david6, a right map at 0.91 beside a turned one at 0.75) left the right map at 0.05."""
    from dataclasses import replace

    import icskm_core.pipeline as P
    from icskm_core import PRESETS
    from icskm_core.confidence import Confidence
    from icskm_core.init import Start

    X, Y = demo[:2]
    ident = np.arange(X.n_vertices)
    mirror = cKDTree(Y.V).query(Y.V * [-1, 1, 1])[1]
    start = Start(p2p=ident.copy(), alternatives=(Start(p2p=mirror[ident]),))
    monkeypatch.setattr(P._init, "automatic_start", lambda *a, **k: (start, {"alternatives": 1}))
    values = iter([first, second])  # the runs are scored in order: the start's, then the runner-up's
    monkeypatch.setattr(P, "map_confidence", lambda *a, **k: (lambda v: Confidence(v, {"isometry": v, "orientation": 1.0}))(
        next(values)))
    # both runs above UNSURE: the runner-up is run (it always is), no fresh start after it; the other way is off
    o = replace(PRESETS["default"], k=30, iters=2, samples=300, k_start=10, other_way=False)
    events = list(P.match_iter(X, Y, o, cache=False, parallel=False))
    scored = {e.run: e.confidence.value for e in events if isinstance(e, P.RunScored)}
    kept = next(e for e in events if isinstance(e, P.RunSelected)).run
    conf = events[-1].confidence
    assert sorted(scored) == [0, 1] and scored[kept] == pytest.approx(conf.parts["isometry"])
    if scored[1 - kept] >= scored[kept]:
        assert conf.low and conf.parts["agreement"] < 0.5, conf
    else:
        assert "agreement" not in conf.parts and conf.value == pytest.approx(scored[kept]), conf


def test_keep_run_weighs_rival_runs_by_their_descriptors():
    """Runs that agree: the ranking keeps the lower residual.  A confident run whose map disagrees with the
    ranking's first (a body and its turned copy) is weighed against it by the descriptor distance; an
    unsure run never is; nor is a mirrored one, which the ranking puts last anyway."""
    from icskm_core.confidence import Confidence
    from icskm_core.pipeline import RIVALS, keep_run, run_rank_key

    def key(value, residual, orientation=0.9):
        return run_rank_key(Confidence(value), orientation, residual)

    agree = lambda a, b: 1.0  # noqa: E731
    apart = lambda a, b: 0.05  # noqa: E731
    assert RIVALS > 0.05
    # residual 4.0 < 5.0: the first by the ranking; its descriptors worse, but the maps agree: kept
    assert keep_run([key(0.9, 4.0), key(0.9, 5.0)], [0.30, 0.23], agree) == 0
    # the same runs, disagreeing: the descriptors decide
    assert keep_run([key(0.9, 4.0), key(0.9, 5.0)], [0.30, 0.23], apart) == 1
    # a rival that is low is no rival
    assert keep_run([key(0.9, 4.0), key(0.5, 5.0)], [0.30, 0.23], apart) == 0
    # every run low: the most confident, as before
    assert keep_run([key(0.3, 4.0), key(0.5, 5.0)], [0.30, 0.23], apart) == 1
    # three runs, the last a copy of the first: the two readings compared once each
    assert keep_run([key(0.9, 4.0), key(0.9, 5.0), key(0.9, 3.0)], [0.30, 0.23, 0.31],
                    lambda a, b: 1.0 if {a, b} == {0, 2} else 0.05) == 1


def test_landmark_runs_are_ranked_by_confidence_automatic_runs_by_residual():
    """``run_rank_key(by="confidence")`` (a landmark start's runs, ``pipeline.LANDMARK_RANK``) puts the more
    confident of two confident runs first, whatever their residuals; by residual (the automatic path) the
    smoother one.  Either way a confident run keeping orientation comes first, a mirrored one next and a low one
    last, and the residual of a run ranked by confidence is never computed."""
    from icskm_core.confidence import Confidence
    from icskm_core.pipeline import LANDMARK_RANK, keep_run, run_rank_key

    def never():
        raise AssertionError("the residual was computed")

    assert LANDMARK_RANK == "confidence"
    smooth, sure = (Confidence(0.83), 0.9, 4.0), (Confidence(0.91), 0.9, 5.0)
    by_residual = [run_rank_key(*smooth), run_rank_key(*sure)]
    by_confidence = [run_rank_key(c, o, None, never, by="confidence") for c, o, _ in (smooth, sure)]
    same = lambda a, b: 1.0  # noqa: E731
    assert keep_run(by_residual, [0.2, 0.2], same) == 0
    assert keep_run(by_confidence, [0.2, 0.2], same) == 1
    # by confidence too: confident (0.75), then mirrored (orientation -0.8, however confident), then low (0.5)
    keys = [run_rank_key(Confidence(0.95), -0.8, None, never, by="confidence"),
            run_rank_key(Confidence(0.5), 0.9, None, never, by="confidence"),
            run_rank_key(Confidence(0.75), 0.9, None, never, by="confidence")]
    assert sorted(range(3), key=lambda i: keys[i]) == [2, 0, 1]
    # unsure runs are ranked by confidence whatever ``by`` says: their residuals are never computed
    low = [run_rank_key(Confidence(0.3), 0.9, None, never), run_rank_key(Confidence(0.4), 0.9, None, never)]
    assert low[1] < low[0]
    with pytest.raises(ValueError, match="by must be one of"):
        run_rank_key(Confidence(0.9), 0.9, 1.0, by="smoothness")


def test_an_unsure_automatic_map_is_checked_the_other_way(demo, monkeypatch):
    """Options.other_way: the automatic start of this side gives the mirror image (its map is unsure), the other
    side's gives the truth; matched the other way and read back, that map disagrees with this one and is the more
    confident: it is kept, with its confidence, and the result carries both maps of it.  A confident map, a
    landmark start and ``other_way=False`` are never matched the other way."""
    from dataclasses import replace

    import icskm_core.pipeline as P
    from icskm_core import PRESETS, compute_spectrum
    from icskm_core.confidence import OTHER_WAY, map_agreement
    from icskm_core.init import Start

    X, Y = demo[:2]
    ident = np.arange(X.n_vertices)
    mirror = cKDTree(Y.V).query(Y.V * [-1, 1, 1])[1]  # the demo pair shares its vertex order: so do the mirrors

    def starts(wrong_side):
        def automatic_start(mesh_x, *a, **k):
            return Start(p2p=(mirror if mesh_x is wrong_side else ident).copy(), kind="signs"), {}
        return automatic_start

    o = replace(PRESETS["default"], k=30, iters=3, samples=300, k_start=10, max_runs=1)
    spectra = (compute_spectrum(X, o.k, cache=False), compute_spectrum(Y, o.k, cache=False))

    def run(options, wrong_side, **kw):
        monkeypatch.setattr(P._init, "automatic_start", starts(wrong_side))
        events = []
        res = P.match(X, Y, options, spectra=spectra, parallel=False, progress=events.append, **kw)
        return res, [e for e in events if isinstance(e, P.Phase) and e.name == "other way"]

    res, other = run(o, X)  # this side's start is the mirror image
    done = [e for e in other if isinstance(e, P.OtherWayDone)]
    assert len(done) == 1 and done[0].kept and done[0].agreement < P.RIVALS
    assert any(isinstance(e, P.OtherWayStep) for e in other)  # its iterations are reported, as phases
    assert res.init_info["other_way"]["kept"] and res.confidence.value == pytest.approx(done[0].confidence.value)
    near = lambda mesh, p2p: map_agreement(mesh, p2p, ident, ident)  # noqa: E731 (images within 0.1 sqrt(area))
    assert not res.confidence.low and near(Y, res.p2p_xy) > 0.9 and near(X, res.p2p_yx) > 0.9
    assert res.C.shape == (o.k, o.k)

    mirrored, other = run(replace(o, other_way=False), X)
    assert not other and mirrored.confidence.value < min(OTHER_WAY, res.confidence.value)
    assert near(Y, mirrored.p2p_xy) < 0.5

    sure, other = run(o, Y)  # this side's start is the truth: confident, one way only
    assert not other and sure.confidence.value >= OTHER_WAY and "other_way" not in sure.init_info

    lm = np.stack([np.arange(0, X.n_vertices, X.n_vertices // 5)[:5]] * 2, 1)
    mirrored_landmarks = np.stack([lm[:, 0], mirror[lm[:, 0]]], 1)  # a landmark start that reads as unsure
    _, other = run(replace(o, landmark_zoomout=False), X, landmarks=mirrored_landmarks, init="landmarks")
    assert not other


def test_the_isometry_probe_reads_its_source_fields_from_the_cache(demo, monkeypatch):
    """A mesh matched again costs no solver on its side: the source fields come from the on-disk cache,
    equal to the ones solved, and the probe scores maps as before."""
    import icskm_core.geodesic as G
    from icskm_core import cache

    X, Y, iso, _ = demo
    cache.clear()
    first = IsometryProbe(X, Y, cache=True)
    built = []
    real = G.DistanceSolver
    monkeypatch.setattr(G, "DistanceSolver", lambda V, F, *a, **kw: built.append(len(V)) or real(V, F, *a, **kw))
    again = IsometryProbe(X, Y, cache=True)
    assert built == [Y.n_vertices]  # the target's solver only
    np.testing.assert_array_equal(again._Dx, iso._Dx)
    np.testing.assert_array_equal(first._Dx, iso._Dx)
    p2p = np.roll(np.arange(X.n_vertices), 7)
    assert again.kept(p2p) == iso.kept(p2p)
    assert sum(f.name.startswith("fields-") for f in cache.cache_dir().glob("*.npz")) == 1
