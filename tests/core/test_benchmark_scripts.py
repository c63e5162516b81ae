"""Benchmark scripts whose output the docs quote: the stress set's truth (exact when a mesh is rewritten to
itself, near when remeshed) and the confidence-resolution study of effort_policy.py."""

import sys

import numpy as np
import pytest

from tests.conftest import ROOT

sys.path.insert(0, str(ROOT / "benchmarks"))
import effort_policy  # noqa: E402
import stress_set  # noqa: E402


def test_the_truth_is_exact_on_a_mesh_rewritten_to_itself(blob_pair):
    X, _ = blob_pair
    assert np.array_equal(stress_set.truth_through_nearest(X.V, X.V), np.arange(X.n_vertices))
    # the same mesh with its vertices renumbered: the truth is the renumbering
    order = np.random.default_rng(0).permutation(X.n_vertices)  # new vertex r is old vertex order[r]
    truth = stress_set.truth_through_nearest(X.V, X.V[order])
    assert np.array_equal(order[truth], np.arange(X.n_vertices))


def test_a_remeshed_target_has_its_own_triangulation_and_a_near_truth(blob_pair):
    pytest.importorskip("gpytoolbox")
    _, Y = blob_pair
    V2, F2, truth = stress_set.make_variant(Y.V, Y.F, "remeshed", np.random.default_rng(0))
    assert len(V2) != len(Y.V) or not np.array_equal(F2, Y.F)
    edge = stress_set.mean_edge(Y.V, Y.F)
    gap = np.linalg.norm(V2[truth] - Y.V, axis=1)
    assert gap.max() < edge, (gap.max(), edge)  # every original vertex has a remeshed vertex within an edge
    assert 0.5 < len(V2) / len(Y.V) < 2.0, (len(V2), len(Y.V))  # about the same resolution


def test_both_remeshed_gives_the_source_its_own_triangulation_and_the_truth_goes_through_both(blob_pair, tmp_path):
    pytest.importorskip("gpytoolbox")
    from icskm_core import read_mesh
    from icskm_core.io import read_map
    from icskm_core.mesh import write_off

    X, Y = blob_pair
    write_off(tmp_path / "x.off", X.V, X.F)
    write_off(tmp_path / "y.off", Y.V, Y.F)
    folder = stress_set.variant_folder(tmp_path / "stress", tmp_path, "x", "y", "both")
    X2, Y2 = read_mesh(folder / "source.off"), read_mesh(folder / "target.off")
    truth = np.asarray(read_map(folder / "truth.txt"))
    assert len(truth) == X2.n_vertices and not (len(X2.V) == len(X.V) and np.array_equal(X2.F, X.F))
    # source vertex j stands for its nearest original vertex o; o's partner (the same vertex of the bent copy)
    # has a remeshed target vertex within an edge, and that vertex is truth[j]
    o = stress_set.truth_through_nearest(X2.V, X.V)
    edge = stress_set.mean_edge(Y.V, Y.F)
    gap = np.linalg.norm(Y2.V[truth] - Y.V[o], axis=1)
    assert gap.max() < edge, (gap.max(), edge)


def _rows(pairs):
    """Effort rows of two runs each, the second agreeing with the first: (class, confidences, % within 0.05)."""
    return [{"class": c, "runs_scored": [
        {"confidence": {"value": c0}, "within_0.05": a0, "agree_with": []},
        {"confidence": {"value": c1}, "within_0.05": a1, "agree_with": [0.9]}]} for c, (c0, c1), (a0, a1) in pairs]


def test_the_confidence_resolution_is_the_smallest_difference_that_ranks_maps():
    # from 0.05 on the more confident run is the more accurate; below it, the less confident one
    pairs = [(c, (0.80, 0.80 + d), (90.0, 90.0 + (1 if d >= 0.05 else -1))) for c in ("cat", "dog", "horse")
             for d in (0.005, 0.015, 0.03, 0.045, 0.05, 0.06, 0.1)]
    pairs.append(("cat", (0.8, 0.9), (90.0, 90.0)))  # equal accuracy: not counted
    pairs.append(("dog", (0.8, 0.9), (10.0, 95.0)))
    t = effort_policy.confidence_ties(_rows(pairs))
    assert t["pairs"] == 22 and t["all"] == 0.05, t
    assert [r["difference"] for r in t["loco"]] == [0.05, 0.05, 0.05]
    assert all(r["above_right"] == 1.0 and r["below_right"] == 0.0 for r in t["loco"]), t["loco"]
    # rivals (agreement below RIVALS) are not two readings of one map: left out
    rivals = _rows([("cat", (0.8, 0.9), (10.0, 95.0))])
    rivals[0]["runs_scored"][1]["agree_with"] = [0.1]
    assert effort_policy.confidence_ties(rivals)["pairs"] == 0


def test_the_agreement_replay_counts_only_rivals_at_least_as_confident():
    """The engine's agreement rule, replayed: a disagreeing runner-up less confident than the kept run leaves a
    right map unflagged; counted anyway (the rule before), it flags it; one more confident flags the map."""
    def row(cls, c_kept, c_rival, right):
        q = lambda run, c, up, agree: {"run": run, "runner_up": up, "residual": 1.0 + run, "orientation": 0.9,  # noqa: E731
                                       "confidence": {"value": c}, "within_0.05": 95.0 if right else 10.0,
                                       "within_0.025": 50.0, "seconds": 1.0, "wks": 0.3 + 0.1 * run,
                                       "agree_with": agree}
        return {"class": cls, "set": "x", "runs_scored": [q(0, c_kept, False, []), q(1, c_rival, True, [0.05])]}

    rows = [row("cat", 0.9, 0.85, True), row("dog", 0.9, 0.85, True), row("horse", 0.85, 0.95, False)]
    a = effort_policy.agreement_study(rows, 0.8)
    assert a["per_margin"]["0.0"] == {"silent": 0, "right_flagged": 0, "right": 2, "wrong": 1}, a["per_margin"]
    assert a["per_margin"]["inf"]["right_flagged"] == 2
    assert a["per_margin"]["-inf"]["silent"] == 1  # no agreement part: the wrong map is silent
    assert {c: v["margin"] for c, v in a["loco"].items()} == {"cat": 0.0, "dog": 0.0, "horse": 0.0}


def _lc_row(source, conf_run, desc_run, run, conf_zo, desc_zo, zo):
    cand = lambda c, d, w: {"confidence": c, "descriptor_distance": d,  # noqa: E731
                            "summary": {"within_0.05": w, "within_0.025": w - 10}}
    return {"source": source, "candidates": {"run": cand(conf_run, desc_run, run), "zoomout": cand(conf_zo, desc_zo, zo)}}


def test_the_zoomout_keep_rule_is_replayed_and_chosen_on_the_other_classes():
    import landmark_counts

    rows = [  # humans: ZoomOut right, far more confident, descriptors as well kept
        _lc_row("mesh001", 0.90, 0.250, 96.0, 0.98, 0.252, 99.5), _lc_row("mesh007", 0.85, 0.30, 92.0, 0.96, 0.30, 97.0),
        _lc_row("david0", 0.90, 0.20, 95.0, 0.97, 0.20, 99.0),
        # a cat: ZoomOut wrong yet more confident; its descriptors say so.  A dog: a little more confident, wrong
        _lc_row("cat0", 0.84, 0.32, 94.0, 0.91, 0.57, 81.0), _lc_row("dog0", 0.82, 0.30, 96.0, 0.83, 0.29, 90.0)]
    z = landmark_counts.zoomout_rules(rows)
    assert z["pooled"]["0.0/inf"][0] == pytest.approx((99.5 + 97 + 99 + 81 + 90) / 5)  # confidence alone, no margin
    assert z["pooled"]["inf/inf"][0] == pytest.approx((96 + 92 + 95 + 94 + 96) / 5)  # never kept
    # chosen on the others: a margin that leaves the dog's run (0.02 to 0.06: ties to the largest) and a slack
    # that keeps mesh001's descriptors (0.8 % worse: 0.02 is the smallest)
    assert z["loco"]["cat"]["rule"] == [0.06, 0.02]
    assert z["loco"]["cat"]["chosen"][0] == 94.0 and z["loco"]["cat"]["kept"] == 0
    # the humans chosen on the others (david, cat, dog): no slack needed there, so mesh001's ZoomOut is refused
    assert z["loco"]["mesh"]["rule"] == [0.06, 0.0]
    assert z["loco"]["mesh"]["chosen"][0] == pytest.approx((96 + 97) / 2)
    assert z["loco"]["mesh"]["off"][0] == pytest.approx((96 + 92) / 2)


def test_the_zoomout_keep_rule_is_chosen_by_both_thresholds_unless_told():
    """By default a rule is scored by the mean of % within 0.025 and 0.05: a ZoomOut candidate a little less
    confident, 0.4 points behind at 0.05 and 6 ahead at 0.025, is kept by the rule chosen on the other classes
    (a negative margin); scored by 0.05 first, it is refused."""
    import landmark_counts

    def row(source, conf_run, run, conf_zo, zo):
        cand = lambda c, w: {"confidence": c, "descriptor_distance": 0.3,  # noqa: E731
                             "summary": {"within_0.05": w[1], "within_0.025": w[0]}}
        return {"source": source, "candidates": {"run": cand(conf_run, run), "zoomout": cand(conf_zo, zo)}}

    rows = [row("horse0", 0.950, (96.0, 99.0), 0.945, (98.0, 98.9)), row("dog0", 0.824, (69.0, 94.6), 0.818, (75.0, 94.2)),
            row("cat0", 0.84, (60.0, 93.4), 0.835, (66.0, 93.0))]
    both = landmark_counts.zoomout_rules(rows)
    assert both["loco"]["cat"]["rule"][0] == -0.01 and both["loco"]["cat"]["kept"] == 1
    assert both["loco"]["cat"]["chosen"] == pytest.approx((93.0, 66.0))
    first = landmark_counts.zoomout_rules(rows, by="0.05")
    assert first["loco"]["cat"]["rule"][0] > 0 and first["loco"]["cat"]["kept"] == 0
    with pytest.raises(ValueError):
        landmark_counts.zoomout_rules(rows, by="mean")


def test_the_other_way_replay_keeps_what_the_engine_keeps_and_chooses_t_on_the_other_classes():
    """other_way.py: below t the other way is made (its seconds count) and kept only by the engine's rule (it disagrees
    and is more confident); the threshold of each class is chosen on the others."""
    import other_way

    def row(cls, conf, right, other=None):
        r = {"set": "x", "key": f"{cls}{conf}{other}", "class": cls,
             "forward": {"within_0.05": 90.0 if right else 5.0, "right": right, "confidence": conf, "seconds": 10.0}}
        if other is not None:
            o_conf, o_right, agreement = other
            r["other"] = {"within_0.05": 90.0 if o_right else 5.0, "right": o_right, "confidence": o_conf,
                          "seconds": 10.0, "agreement": agreement}
        return r

    turned = row("a", 0.8, False, (0.9, True, 0.1))  # silent and wrong; the other reading right and more confident
    agree = row("b", 0.8, True, (0.9, True, 0.99))  # the same reading both ways: kept as it is
    weaker = row("b", 0.8, True, (0.75, False, 0.1))  # a less confident rival: never kept
    sure = row("c", 0.97, True)  # never made the other way
    assert other_way.replay(turned, 0.85)["kept"] == "other" and other_way.replay(turned, 0.8)["kept"] == "forward"
    assert other_way.replay(turned, 0.85)["seconds"] == 20.0 and other_way.replay(turned, 0.7)["seconds"] == 10.0
    assert other_way.replay(agree, 0.9)["kept"] == "forward" and other_way.replay(weaker, 0.9)["kept"] == "forward"
    t = other_way.tally([turned, agree, weaker, sure], 0.85)
    assert (t["right"], t["silent"], t["other_kept"]) == (4, 0, 1)
    assert other_way.tally([turned], 0.0)["silent"] == 1
    res = other_way.analyse([turned, agree, weaker, sure, row("d", 0.8, False, (0.9, True, 0.1))])
    # a gains only if another class shows the gain: d does; b and c gain nothing and get the smallest t that helps d
    assert res["loco"]["a"]["t"] == 0.85 and res["loco"]["a"]["right"] == 1 and res["chosen_on_all"] == 0.85
    assert res["loco"]["b"]["t"] == 0.85 and res["loco"]["b"]["right"] == 2


def test_auto_zoomout_replays_the_keep_rule_leave_one_class_out():
    """benchmarks/auto_zoomout.py: a class is scored with the rule chosen on the others.  ZoomOut is better
    wherever it is more confident, worse where it is less: every class chooses a rule that keeps it only then."""
    import auto_zoomout

    def row(cls, i, zo_better):
        s = lambda a: {"within_0.025": a, "within_0.05": a}  # noqa: E731
        c = {"run": {"summary": s(80.0), "confidence": 0.9, "descriptor_distance": 1.0},
             "zoomout": {"summary": s(90.0 if zo_better else 60.0), "confidence": 0.95 if zo_better else 0.85,
                         "descriptor_distance": 1.0}, "kept": zo_better}
        return {"set": "tosca", "key": f"{cls}{i}", "source": f"/m/{cls}{i}.off", "class": cls, "other_way": False,
                "candidates": c}

    rows = [row(c, i, i % 2 == 0) for c in ("cat", "dog", "horse") for i in range(4)]
    out = auto_zoomout.analyse(rows)
    assert out["rows"] == 12 and set(out["loco"]) == {"cat", "dog", "horse"}
    for c, v in out["loco"].items():
        assert v["kept"] == 2, (c, v)  # the two pairs where ZoomOut is both better and more confident
        assert v["chosen"] == (85.0, 85.0) and v["without"] == (80.0, 80.0)
    assert out["pooled"]["-inf/inf"] == (75.0, 75.0)  # kept always: half the pairs lose 20 points


def test_the_kept_candidate_is_read_from_its_run_number_not_its_place():
    """After two runs the ZoomOut candidate is the third scored one: a script that took run 1 to be ZoomOut
    mislabelled a map from the second run (``cross_person.py --landmarks``, adaptive effort)."""
    from _common import kept_kind

    restarts = [{"run": 0, "kind": "run"}, {"run": 1, "kind": "run"}, {"run": 2, "kind": "zoomout, refined"}]
    assert kept_kind({"restarts": restarts, "kept_run": 2}) == "zoomout, refined"
    assert kept_kind({"restarts": restarts, "kept_run": 1}) == "run"
    assert kept_kind({"restarts": restarts[:1] + [{"run": 1, "kind": "zoomout, refined"}], "kept_run": 1}) == "zoomout, refined"
    assert kept_kind({}) == "run"  # a single run: nothing scored


def test_the_landmark_figure_replays_the_engines_keep_rules(tmp_path):
    """landmark_figure.py: each cell gives the candidate the engine's own margins keep (ZoomOut unless the run is more
    confident by more than -ZOOMOUT_MARGIN; the descriptor map when FIT_MARGIN more confident than that one), a row
    without candidates its own map, a later row of a cell replaces an earlier one, and stress variants are left out."""
    import json

    import landmark_figure
    from icskm_core.pipeline import FIT_MARGIN, ZOOMOUT_MARGIN

    s = lambda w: {"within_0.025": w - 10, "within_0.05": w}  # noqa: E731
    cand = lambda c, w: {"confidence": c, "descriptor_distance": 0.3, "summary": s(w)}  # noqa: E731
    run, zo_close = cand(0.90, 90.0), cand(0.90 + ZOOMOUT_MARGIN / 2, 95.0)  # ZoomOut a little less sure: kept
    rows = [
        {"source": "cat0", "target": "cat1", "count": 5, "method": "icskm", "summary": s(1.0),
         "candidates": {"run": run, "zoomout": zo_close, "fit": cand(zo_close["confidence"] + FIT_MARGIN / 2, 99.0)}},
        {"source": "cat0", "target": "cat1", "count": 10, "method": "icskm", "summary": s(1.0),
         "candidates": {"run": run, "zoomout": cand(0.90 + 2 * ZOOMOUT_MARGIN, 95.0),  # far less sure: the run
                        "fit": cand(0.90 + FIT_MARGIN, 97.0)}},  # as sure as the margin asks: kept
        {"source": "cat0", "target": "cat1", "count": 20, "method": "icskm", "summary": s(50.0)},
        {"source": "cat0", "target": "cat1", "count": 20, "method": "icskm", "summary": s(80.0)},  # a later row
        {"source": "cat0", "target": "cat1", "count": 20, "method": "icskm", "summary": s(5.0), "variant": "coarse"},
        {"source": "cat0", "target": "cat1", "count": 5, "method": "pyfm-zoomout", "summary": s(93.0)}]
    f = tmp_path / "rows.jsonl"
    f.write_text("\n".join(json.dumps(r) for r in rows))
    icskm, pyfm = landmark_figure.cells([str(f)])
    assert {k: v["within_0.05"] for k, v in icskm.items()} == {("cat0", "cat1", 5): 95.0, ("cat0", "cat1", 10): 97.0,
                                                                ("cat0", "cat1", 20): 80.0}
    assert pyfm == {("cat0", "cat1", 5): s(93.0)}
