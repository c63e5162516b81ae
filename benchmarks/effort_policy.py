"""When should the automatic path make another run, and which run should it keep?

Adaptive effort (``Options.max_runs``) makes more runs only while the best
run is unsure.  This script measures every run a pair would get, so that
the rule can be chosen offline and leave one class out:

1. every pair of the development set and of the stress set is matched with
   the preset's planned runs raised to ``--runs`` (default 3, the
   ``default`` preset's budget), so the runs and their seeds are exactly the
   ones an adaptive match would make, in the same order; per run the row
   holds the engine's own scores (confidence and its parts, pullback
   residual, orientation), whether it started from a runner-up of the
   automatic init, its seconds, its % within 0.025 / 0.05 against the
   truth (the truth is never shown to the engine), its descriptor distance
   (:mod:`icskm_core.descriptors`, at the engine's 3000 comparison vertices)
   and its agreement with every earlier run's map;
2. a rule = a threshold ``unsure``: after each run, go on while the best
   run's confidence is below it (the init's runner-up starts always run,
   as in the engine); keep the run the engine's ranking keeps
   (:func:`icskm_core.pipeline.run_rank_key` on the stored scores:
   confident first, then orientation kept, then the lowest pullback
   residual; among unsure runs the most confident), or, with
   ``rank="confidence"``, the most confident run.  For each class,
   ``unsure`` is chosen on the *other* classes as the smallest threshold
   whose mean % within 0.05 there is within ``--slack`` points of the best
   threshold's (effort costs time: a higher threshold must earn its runs),
   and scored on this class;
3. which run to keep, and what the user is told (:func:`flag_study`), at the
   shipped ``UNSURE``: per ranking rule (``engine``: the pipeline's
   :func:`~icskm_core.pipeline.keep_run`; ``residual``: the ranking alone,
   the rule before it; ``confidence``; ``wks``: the descriptor distance
   alone) the % within 0.05, the wrong maps, the *silent* ones (wrong and
   not flagged: the final confidence, with the agreement of the other
   confident runs as the engine computes it, at or above ``LOW``) and the
   right maps flagged; and the rule each class would get, chosen on the
   other classes.

Rows: ``OUT/effort/rows_<label>.jsonl`` (a re-run skips pairs done); the
stress set's ``moved`` variant is left out (it is ``remeshed`` turned and
scaled: an intrinsic method gives the same runs).

Usage: python benchmarks/effort_policy.py OUT_DIR [--runs 3] [--jobs 2] [--sets tosca,scape,stress] [--slack 0.1]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine, read_rows, run_rows, write_json  # noqa: E402
from confidence_calibration import RIGHT, tasks_for  # noqa: E402

UNSURE = tuple(round(0.7 + 0.025 * i, 3) for i in range(11))  # 0.7 (= LOW: the rule shipped before) ... 0.95


def run_one(task: dict) -> dict:
    import numpy as np
    from threadpoolctl import threadpool_limits

    from icskm_core import PRESETS, read_mesh
    from icskm_core.evaluate import ProtocolSamples, geodesic_errors, summarise
    from icskm_core.geodesic import DistanceSolver
    from icskm_core.icskm import IterationState
    from icskm_core.io import read_map
    from icskm_core.confidence import map_agreement
    from icskm_core.pipeline import InitDone, RunScored, SpectrumReady, match_iter
    from icskm_core.descriptors import wks

    with threadpool_limits(1):
        X, Y = read_mesh(task["source"]), read_mesh(task["target"])
        o = replace(PRESETS[task["preset"]], restarts=task["runs"], max_runs=task["runs"])
        truth = np.arange(X.n_vertices) if task["truth"] is None else read_map(task["truth"], X.n_vertices, Y.n_vertices)
        pts = ProtocolSamples.for_mesh(X).points
        solver = DistanceSolver(Y.V, Y.F)
        runs, maps, spectra, last, n_alt, init, t = [], [], {}, None, 0, {}, time.perf_counter()
        rows = np.random.default_rng(0).choice(X.n_vertices, min(3000, X.n_vertices), replace=False)
        for ev in match_iter(X, Y, o, parallel=False, confidence=False):
            if isinstance(ev, SpectrumReady):
                spectra[ev.side] = ev.spectrum
            elif isinstance(ev, IterationState):
                last = ev
            elif isinstance(ev, InitDone) and ev.name == "init":
                n_alt = len(ev.start.alternatives)
                init = {"kinds": [ev.start.kind] + [a.kind for a in ev.start.alternatives],
                        "mirrors_turned_around": ev.info.get("mirrors_turned_around", 0),
                        "mirrored_by_target_symmetry": ev.info.get("mirrored_by_target_symmetry", False)}
                Wx, Wy = (wks(spectra[side].evals, spectra[side].evecs) for side in ("source", "target"))
            elif isinstance(ev, RunScored):
                s = summarise(geodesic_errors(Y, last.p2p_xy, truth[pts], pts, solver=solver))
                now = time.perf_counter()
                p2p = np.asarray(last.p2p_xy)
                # study cues, not used by the engine: descriptor agreement (WKS, lower is better) and the
                # agreement of this run's map with each earlier run's
                runs.append({"run": ev.run, "runner_up": 1 <= ev.run <= n_alt, "residual": ev.score,
                             "orientation": ev.orientation, "confidence": ev.confidence.as_dict(),
                             "within_0.025": s["within_0.025"], "within_0.05": s["within_0.05"], "seconds": now - t,
                             "wks": float(np.mean(np.linalg.norm(Wx[rows] - Wy[p2p[rows]], axis=1))),
                             "agree_with": [map_agreement(Y, p2p, m, rows) for m in maps]})
                maps.append(p2p)
                t = now
        runs_truth = float(np.mean(np.linalg.norm(Wx[rows] - Wy[truth[rows]], axis=1)))
    return {**task, "runs_scored": runs, "truth_wks": runs_truth, "init": init}


def _engine_key(q: dict):
    from icskm_core.confidence import Confidence
    from icskm_core.pipeline import run_rank_key

    return run_rank_key(Confidence(q["confidence"]["value"]), q["orientation"], q["residual"])


def _wks_key(q: dict):
    """Confident first, then orientation kept, then the lower descriptor (WKS) distance."""
    from icskm_core.confidence import LOW
    from icskm_core.orientation import CONFIDENT

    return (q["confidence"]["value"] < LOW, q["orientation"] < CONFIDENT,
            q["wks"] if q["confidence"]["value"] >= LOW else -q["confidence"]["value"])


RANKS = {"engine": None, "residual": _engine_key, "confidence": lambda q: -q["confidence"]["value"], "wks": _wks_key}


def _agreement(runs: list, a: dict, b: dict) -> float:
    return runs[a["run"]]["agree_with"][b["run"]] if b["run"] < a["run"] else runs[b["run"]]["agree_with"][a["run"]]


def _keep(runs: list) -> dict:
    """The engine's choice (:func:`icskm_core.pipeline.keep_run`): the ranking's first, unless a confident run
    disagrees with it; then the lower descriptor distance among them."""
    from icskm_core.pipeline import keep_run

    return runs[keep_run([_engine_key(q) for q in runs], [q["wks"] for q in runs],
                         lambda a, b: _agreement(runs, runs[a], runs[b]))]


def replay(row: dict, unsure: float, rank: str = "engine") -> tuple[dict, int]:
    """The run an adaptive match with threshold ``unsure`` keeps, and how many runs it made."""
    key = RANKS[rank]
    made, best = [], None
    for r in row["runs_scored"]:
        if made and best["confidence"]["value"] >= unsure and not r["runner_up"]:
            break
        made.append(r)
        best = _keep(made) if rank == "engine" else min(made, key=key)
    return best, len(made)


#: the agreement rule replayed: another confident run counts when its confidence is at least the kept run's minus
#: the margin (0: the engine's rule, a rival at least as confident; inf: every confident run, the rule before stop 19;
#: -inf: none, no agreement part)
AGREE_MARGINS = (float("-inf"), 0.0, 0.05, 0.1, 0.2, float("inf"))


def final_confidence(row: dict, kept: dict, n: int, agree: str = "init", margin: float = 0.0) -> float:
    """The kept run's confidence as the engine reports it: times its agreement with every other confident run
    among the ``n`` made that is at least as confident (``margin`` 0; see :data:`AGREE_MARGINS`)
    (``agree="init"``: the init's start and its runner-ups only, as the engine does; ``"all"``: every confident
    run, fresh inits too)."""
    from icskm_core.confidence import LOW
    from icskm_core.pipeline import is_rival

    runs = row["runs_scored"][:n]
    value = kept["confidence"]["value"]
    if value < LOW:
        return value
    k = kept["run"]
    others = [q for q in runs if q["run"] != k and q["confidence"]["value"] >= LOW
              and (agree == "all" or q["run"] == 0 or q["runner_up"]) and is_rival(q["confidence"]["value"], value, margin)]
    if not others:
        return value
    a = min(_agreement(runs, kept, q) for q in others)
    return value * a


def flag_study(rows: list[dict], unsure: float) -> dict:
    """Which run to keep and what the user is told, at ``unsure``: per ranking rule and agreement rule, the %
    within 0.05, the wrong maps (< RIGHT), the silent ones (wrong, not flagged) and the right maps flagged; and
    the ranking rule chosen leave one class out (on the other classes' mean % within 0.05)."""
    import numpy as np

    from icskm_core.confidence import LOW

    def score(rs, rank, agree):
        out = {"within_0.05": 0.0, "within_0.025": 0.0, "wrong": 0, "silent": 0, "right_flagged": 0, "right": 0}
        for r in rs:
            kept, n = replay(r, unsure, rank)
            low = final_confidence(r, kept, n, agree) < LOW
            wrong = kept["within_0.05"] < RIGHT
            out["within_0.05"] += kept["within_0.05"] / len(rs)
            out["within_0.025"] += kept["within_0.025"] / len(rs)
            out["wrong"] += wrong
            out["silent"] += wrong and not low
            out["right"] += not wrong
            out["right_flagged"] += (not wrong) and low
        return out

    variants = [(rank, agree) for rank in RANKS for agree in ("init", "all")]
    sets = sorted({r["set"] for r in rows})
    study = {f"{rank}/{agree}": {"all": score(rows, rank, agree),
                                 **{s: score([r for r in rows if r["set"] == s], rank, agree) for s in sets}}
             for rank, agree in variants}
    loco = {}
    for cls in sorted({r["class"] for r in rows}):
        others = [r for r in rows if r["class"] != cls]
        pick = max(RANKS, key=lambda rank: (score(others, rank, "init")["within_0.05"], rank == "residual"))
        loco[cls] = {"rank": pick, **score([r for r in rows if r["class"] == cls], pick, "init")}
    # where the rules part: the pairs whose kept run differs from the ranking alone's, per class
    parted = {}
    for r in rows:
        a, _ = replay(r, unsure, "residual")
        for rank in RANKS:
            b, _ = replay(r, unsure, rank)
            if b["run"] != a["run"]:
                d = parted.setdefault(rank, {}).setdefault(r["class"], {"pairs": 0, "better": 0, "worse": 0})
                d["pairs"] += 1
                d["better"] += (b["within_0.05"] >= RIGHT) > (a["within_0.05"] >= RIGHT)
                d["worse"] += (b["within_0.05"] >= RIGHT) < (a["within_0.05"] >= RIGHT)
    wks_right = [q["wks"] for r in rows for q in r["runs_scored"] if q["within_0.05"] >= RIGHT]
    wks_wrong = [q["wks"] for r in rows for q in r["runs_scored"] if q["within_0.05"] < RIGHT]
    return {"unsure": unsure, "variants": study, "loco_rank": loco, "parted": parted,
            "wks_runs": {"right_median": float(np.median(wks_right)), "wrong_median": float(np.median(wks_wrong)) if wks_wrong else None}}


def agreement_study(rows: list[dict], unsure: float) -> dict:
    """What the agreement part does to the flags, at ``unsure`` with the engine's choice of run: per margin of
    :data:`AGREE_MARGINS`, the wrong maps not flagged (*silent*) and the right maps flagged; and leave one class
    out, the margin that minimises 2 x silent + right flagged on the *other* classes (ties to the larger margin:
    the rule before is the largest), scored on the class."""
    from icskm_core.confidence import LOW

    def score(rs, margin):
        out = {"silent": 0, "right_flagged": 0, "right": 0, "wrong": 0}
        for r in rs:
            kept, n = replay(r, unsure)
            low = final_confidence(r, kept, n, margin=margin) < LOW
            wrong = kept["within_0.05"] < RIGHT
            out["wrong"] += wrong
            out["right"] += not wrong
            out["silent"] += wrong and not low
            out["right_flagged"] += (not wrong) and low
        return out

    cost = lambda s: 2 * s["silent"] + s["right_flagged"]  # noqa: E731
    loco = {}
    for cls in sorted({r["class"] for r in rows}):
        others = [r for r in rows if r["class"] != cls]
        m = min(AGREE_MARGINS, key=lambda m: (cost(score(others, m)), -m))
        loco[cls] = {"margin": m, **score([r for r in rows if r["class"] == cls], m)}
    return {"per_margin": {str(m): score(rows, m) for m in AGREE_MARGINS}, "loco": loco}


def analyse(rows: list[dict], slack: float, rank: str = "engine") -> dict:
    import numpy as np

    def score(rs, u):
        kept = [replay(r, u, rank) for r in rs]
        return {"within_0.05": float(np.mean([k["within_0.05"] for k, _ in kept])),
                "within_0.025": float(np.mean([k["within_0.025"] for k, _ in kept])),
                "runs": float(np.mean([n for _, n in kept])),
                "wrong": int(sum(k["within_0.05"] < RIGHT for k, _ in kept)),
                "seconds": float(np.mean([sum(q["seconds"] for q in r["runs_scored"][:n]) for r, (_, n) in zip(rs, kept)]))}

    def choose(rs):
        table = {u: score(rs, u) for u in UNSURE}
        top = max(v["within_0.05"] for v in table.values())
        return min(u for u in UNSURE if table[u]["within_0.05"] >= top - slack)

    out = {"per_threshold": {str(u): score(rows, u) for u in UNSURE}, "loco": {}}
    for cls in sorted({r["class"] for r in rows}):
        mine = [r for r in rows if r["class"] == cls]
        u = choose([r for r in rows if r["class"] != cls])
        out["loco"][cls] = {"unsure": u, "pairs": len(mine), **score(mine, u), "shipped_before": score(mine, UNSURE[0])}
    out["chosen_on_all"] = choose(rows)
    out["per_set"] = {s: {str(u): score(rs, u) for u in UNSURE}
                      for s in sorted({r["set"] for r in rows}) for rs in [[r for r in rows if r["set"] == s]]}
    return out


#: the confidence differences tried as the smallest that ranks two maps (:func:`confidence_ties`)
RANKING_GRID = (0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.08)


def confidence_ties(rows: list[dict], level: float = 0.8) -> dict:
    """When does confidence tell two maps of one reading apart?  Over every two runs of a pair whose maps agree
    (``map_agreement`` >= ``RIVALS``) and whose % within 0.05 differ: how often the more confident is the more
    accurate, by the size of the confidence difference (``bins``); and, leave one class out, the smallest
    difference of :data:`RANKING_GRID` from which the more confident is the more accurate at least ``level`` of the
    time on the other classes, scored on the class (``loco``).  A warm start keeps the more confident of two
    agreeing maps (``pipeline._Matcher._given_kept``): this is how far that rule can be trusted."""
    import numpy as np

    from icskm_core.pipeline import RIVALS

    pairs = []
    for r in rows:
        runs = r["runs_scored"]
        for j, b in enumerate(runs):
            for i, agree in enumerate(b.get("agree_with") or []):
                if agree is not None and agree >= RIVALS and b["within_0.05"] != runs[i]["within_0.05"]:
                    pairs.append((r["class"], b["confidence"]["value"] - runs[i]["confidence"]["value"],
                                  b["within_0.05"] - runs[i]["within_0.05"]))

    def right(ps):
        return [bool(np.sign(dc) == np.sign(da)) for _, dc, da in ps]

    def smallest(ps):
        return next((t for t in RANKING_GRID if (sel := right([p for p in ps if abs(p[1]) >= t]))
                     and np.mean(sel) >= level), None)

    edges = (0.0, 0.01, 0.02, 0.04, 0.08, 1.0)
    bins = [{"from": lo, "to": hi, "n": len(sel := right([p for p in pairs if lo <= abs(p[1]) < hi])),
             "right": float(np.mean(sel)) if sel else None} for lo, hi in zip(edges, edges[1:])]
    loco = []
    for c in sorted({p[0] for p in pairs}):
        t = smallest([p for p in pairs if p[0] != c])
        mine = [p for p in pairs if p[0] == c]
        above, below = right([p for p in mine if abs(p[1]) >= t]), right([p for p in mine if abs(p[1]) < t])
        loco.append({"class": c, "pairs": len(mine), "difference": t, "above": len(above),
                     "above_right": float(np.mean(above)) if above else None, "below": len(below),
                     "below_right": float(np.mean(below)) if below else None})
    return {"pairs": len(pairs), "level": level, "bins": bins, "loco": loco, "all": smallest(pairs)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--sets", default="tosca,scape,stress")
    ap.add_argument("--preset", default="default")
    ap.add_argument("--slack", type=float, default=0.1)
    ap.add_argument("--analyse-only", action="store_true")
    a = ap.parse_args()
    out = Path(a.out)
    folder = out / "effort"
    folder.mkdir(parents=True, exist_ok=True)
    label = f"{a.preset}_runs-{a.runs}"
    rows_file = folder / f"rows_{label}.jsonl"
    done = read_rows(rows_file, lambda r: r["key"])
    tasks = [dict(t, runs=a.runs) for t in tasks_for(a.sets.split(","), out, a.preset) if t["set"] != "stress-moved"]
    todo = [] if a.analyse_only else [t for t in tasks if t["key"] not in done]
    print(f"{len(tasks)} pairs, {len(todo)} to run", file=sys.stderr)
    run_rows(run_one, todo, a.jobs, rows_file, done, lambda r: r["key"], lambda r: f"{r['key']}: " + ", ".join(
        f"{q['within_0.05']:.1f}@{q['confidence']['value']:.2f}" for q in r["runs_scored"]))
    rows = [done[t["key"]] for t in tasks if t["key"] in done]
    from icskm_core.confidence import UNSURE as shipped

    result = {rank: analyse(rows, a.slack, rank) for rank in ("engine", "residual", "confidence")}
    study = flag_study(rows, shipped) if all("wks" in q for r in rows for q in r["runs_scored"]) else None
    agreement = agreement_study(rows, shipped) if study else None
    write_json(folder / f"summary_{label}.json", {"machine": machine(), "label": label, "slack": a.slack, **result,
                                                  "flags": study, "agreement": agreement, "rows": rows})
    if study:
        print(json.dumps({k: v["all"] for k, v in study["variants"].items()}, indent=1))
    print(json.dumps({rank: {k: v for k, v in r.items() if k != "per_set"} for rank, r in result.items()}, indent=1))


if __name__ == "__main__":
    main()
