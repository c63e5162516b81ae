"""Match the other way too? When an automatic map is unsure, the target matched to the source, read back.

A body turned front to back keeps its distances and its orientation, and
between two people the automatic start of one side can settle on that
reading while the other side's start, which reads the shapes afresh (its
own sign patterns, probes and runner-up starts), finds the right one.
This script measures, on every pair, what ``Options.other_way`` would do:

1. the pair is matched as ``default`` matches it with ``other_way`` off
   (the *forward* map and its final confidence, adaptive effort included);
2. if that confidence is below ``CAP`` (the largest threshold replayed),
   the pair is matched the other way (target -> source, the same options),
   and that match's ``p2p_yx`` is the *other* map, source -> target; both
   are scored by the engine's probes of the source (the seeds the engine
   uses) and compared with :func:`~icskm_core.pipeline.read_back`, the
   engine's own function;
3. both maps are scored against the truth: the protocol's % within 0.05
   on the development and stress pairs; on the two-people pairs
   (``cross_person.py``'s 16, both ways) the share of the 36 named points within 0.05
   and the median landmark error (*right* below ``cross_person.RIGHT``).

Then a threshold ``t`` is replayed: below ``t`` the other way is made and
kept by :func:`~icskm_core.pipeline.other_way_wins`.  For each class
(the two-people pairs are two classes, one per direction) ``t`` is chosen on the *other*
classes: the most right maps, then the fewest silent failures (wrong, not
flagged below ``LOW``), then the smallest ``t`` (the least time).

Rows: ``OUT/other_way/rows.jsonl`` (a re-run skips pairs done).

Usage: python benchmarks/other_way.py OUT_DIR [--sets tosca,scape,scape-extra,stress,cross] [--jobs 2]
       [--variants remeshed,coarse,fine,noisy]  (the stress set's; ``moved`` is ``remeshed`` turned and scaled)
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine, run_resumable, write_json  # noqa: E402

#: the other way is measured below this confidence (the largest threshold replayed)
CAP = 0.95
THRESHOLDS = (0.7, 0.75, 0.8, 0.85, 0.9, 0.95)
RIGHT_DENSE = 80.0  # % within 0.05: a right map (confidence_calibration.RIGHT)


def tasks(sets: list[str], out: Path, variants: tuple = ("remeshed", "coarse", "fine", "noisy")) -> list[dict]:
    from confidence_calibration import tasks_for
    from cross_person import pairs_drawn, shape_path

    dense = [s for s in sets if s != "cross"]
    keep = {f"stress-{v}" for v in variants}
    ts = ([t for t in tasks_for(dense, out, "default") if not t["set"].startswith("stress-") or t["set"] in keep]
          if dense else [])
    if "cross" in sets:  # both directions of each pair: each direction is a class of its own
        both = [p for s, t in pairs_drawn(16) for p in ((s, t), (t, s))]
        ts += [{"set": "cross", "key": f"{s}_to_{t}", "source": str(shape_path(s)), "target": str(shape_path(t)),
                "truth": None, "preset": "default", "class": cross_class(s), "names": [s, t]} for s, t in both]
    return ts


def cross_class(source: str) -> str:
    """The class of a two-people pair: its direction."""
    return "cross, SCAPE -> david" if source.startswith("mesh") else "cross, david -> SCAPE"


def _scorer(task, X, Y):
    """``score(p2p) -> {"within_0.05", "right", ...}`` for the task's kind of truth."""
    import numpy as np

    if task["set"] == "cross":
        from cross_person import RIGHT, landmark_fields, landmarks_of

        px, _ = landmarks_of(task["names"][0])
        py, _ = landmarks_of(task["names"][1])
        fields = landmark_fields(Y, py)

        def score(p2p):
            e = fields[np.asarray(p2p)[px], np.arange(len(px))]
            med = float(np.median(e))
            return {"within_0.05": float(100 * np.mean(e < 0.05)), "median": med, "right": med < RIGHT}
        return score

    from icskm_core.evaluate import ProtocolSamples, geodesic_errors, summarise
    from icskm_core.geodesic import DistanceSolver
    from icskm_core.io import read_map

    truth = np.arange(X.n_vertices) if task["truth"] is None else read_map(task["truth"], X.n_vertices, Y.n_vertices)
    pts = ProtocolSamples.for_mesh(X).points
    solver = DistanceSolver(Y.V, Y.F)

    def score(p2p):
        s = summarise(geodesic_errors(Y, p2p, truth[pts], pts, solver=solver))
        return {**s, "right": s["within_0.05"] >= RIGHT_DENSE}
    return score


def run_one(task: dict) -> dict:
    from threadpoolctl import threadpool_limits

    from icskm_core import PRESETS, read_mesh
    from icskm_core.confidence import IsometryProbe
    from icskm_core.orientation import OrientationProbe
    from icskm_core.pipeline import match, read_back

    with threadpool_limits(1):
        X, Y = read_mesh(task["source"]), read_mesh(task["target"])
        o = replace(PRESETS[task["preset"]], other_way=False)
        score = _scorer(task, X, Y)
        t = time.perf_counter()
        f = match(X, Y, o, parallel=False, inverse=False)
        row = {**task, "forward": {**score(f.p2p_xy), "confidence": f.confidence.value,
                                   "seconds": time.perf_counter() - t}}
        if f.confidence.value < CAP:
            t = time.perf_counter()
            r = match(Y, X, o, parallel=False, inverse=True)
            seconds = time.perf_counter() - t
            iso, probe = IsometryProbe(X, Y, seed=o.seed), OrientationProbe(X, seed=o.seed)  # the engine's probes
            other = r.p2p_yx
            conf, agreement = read_back(X, Y, f.p2p_xy, other, iso, probe)
            row["other"] = {**score(other), "confidence": conf.value, "own_confidence": r.confidence.value,
                            "seconds": seconds, "agreement": agreement}
    return row


def replay(row: dict, t: float) -> dict:
    """What ``other_way`` with threshold ``t`` returns for the row: the map kept's figures and confidence, and the
    seconds spent."""
    from icskm_core.pipeline import other_way_wins

    f, o = row["forward"], row.get("other")
    seconds = f["seconds"]
    if o is not None and f["confidence"] < t:
        seconds += o["seconds"]
        if other_way_wins(f["confidence"], o["confidence"], o["agreement"]):
            return {**o, "seconds": seconds, "kept": "other"}
    return {**f, "seconds": seconds, "kept": "forward"}


def tally(rows: list[dict], t: float) -> dict:
    import numpy as np

    from icskm_core.confidence import LOW

    got = [replay(r, t) for r in rows]
    right = [g for g in got if g["right"]]
    wrong = [g for g in got if not g["right"]]
    return {"pairs": len(got), "within_0.05": float(np.mean([g["within_0.05"] for g in got])), "right": len(right),
            "right_flagged": sum(g["confidence"] < LOW for g in right), "wrong": len(wrong),
            "silent": sum(g["confidence"] >= LOW for g in wrong), "other_kept": sum(g["kept"] == "other" for g in got),
            "seconds": float(np.mean([g["seconds"] for g in got]))}


def criterion(a: dict, t: float) -> tuple:
    """How thresholds are compared (higher is better): the most right maps, then the fewest silent ones, then the
    smallest threshold (the least time)."""
    return (a["right"], -a["silent"], -t)


def analyse(rows: list[dict]) -> dict:
    from icskm_core.confidence import OTHER_WAY

    grid = (0.0,) + THRESHOLDS  # 0: never the other way (the engine before)
    out = {"per_set": {s: {str(t): tally([r for r in rows if r["set"] == s], t) for t in grid}
                       for s in sorted({r["set"] for r in rows})},
           "all": {str(t): tally(rows, t) for t in grid}, "loco": {}, "shipped": OTHER_WAY}
    out["chosen_on_all"] = max(grid, key=lambda t: criterion(out["all"][str(t)], t))
    for c in sorted({r["class"] for r in rows}):
        others = [r for r in rows if r["class"] != c]

        best = max(grid, key=lambda t: criterion(tally(others, t), t))
        out["loco"][c] = {"t": best, **tally([r for r in rows if r["class"] == c], best),
                          "never": tally([r for r in rows if r["class"] == c], 0.0)}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--sets", default="tosca,scape,scape-extra,stress,cross")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--variants", default="remeshed,coarse,fine,noisy", help="the stress set's variants run")
    a = ap.parse_args()
    out = Path(a.out) / "other_way"
    out.mkdir(parents=True, exist_ok=True)
    done = run_resumable(run_one, tasks(a.sets.split(","), Path(a.out), tuple(a.variants.split(","))), a.jobs, out / "rows.jsonl", lambda r: r["key"],
                         lambda r: f"{r['key']}: forward {r['forward']['within_0.05']:.1f} ({r['forward']['confidence']:.2f})"
                                   + (f", other way {r['other']['within_0.05']:.1f} ({r['other']['confidence']:.2f}, "
                                      f"agreement {r['other']['agreement']:.2f})" if "other" in r else ""))
    res = analyse(list(done.values()))
    write_json(out / "summary.json", {"machine": machine(), **res})
    for c, v in res["loco"].items():
        print(f"{c}: t {v['t']}: right {v['right']} (never {v['never']['right']}), silent {v['silent']} "
              f"(never {v['never']['silent']}), right flagged {v['right_flagged']}, {v['seconds']:.0f} s per pair")


if __name__ == "__main__":
    main()
