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
   automatic init, its seconds, and its % within 0.025 / 0.05 against the
   truth (the truth is never shown to the engine);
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
   and scored on this class.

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
    from icskm_core.pipeline import InitDone, RunScored, match_iter

    with threadpool_limits(1):
        X, Y = read_mesh(task["source"]), read_mesh(task["target"])
        o = replace(PRESETS[task["preset"]], restarts=task["runs"], max_runs=task["runs"])
        truth = np.arange(X.n_vertices) if task["truth"] is None else read_map(task["truth"], X.n_vertices, Y.n_vertices)
        pts = ProtocolSamples.for_mesh(X).points
        solver = DistanceSolver(Y.V, Y.F)
        runs, last, n_alt, t = [], None, 0, time.perf_counter()
        for ev in match_iter(X, Y, o, parallel=False, confidence=False):
            if isinstance(ev, IterationState):
                last = ev
            elif isinstance(ev, InitDone) and ev.name == "init":
                n_alt = len(ev.start.alternatives)
            elif isinstance(ev, RunScored):
                s = summarise(geodesic_errors(Y, last.p2p_xy, truth[pts], pts, solver=solver))
                now = time.perf_counter()
                runs.append({"run": ev.run, "runner_up": 1 <= ev.run <= n_alt, "residual": ev.score,
                             "orientation": ev.orientation, "confidence": ev.confidence.as_dict(),
                             "within_0.025": s["within_0.025"], "within_0.05": s["within_0.05"], "seconds": now - t})
                t = now
    return {**task, "runs_scored": runs}


def _engine_key(q: dict):
    from icskm_core.confidence import Confidence
    from icskm_core.pipeline import run_rank_key

    return run_rank_key(Confidence(q["confidence"]["value"]), q["orientation"], q["residual"])


def replay(row: dict, unsure: float, rank: str = "engine") -> tuple[dict, int]:
    """The run an adaptive match with threshold ``unsure`` keeps, and how many runs it made."""
    key = _engine_key if rank == "engine" else (lambda q: -q["confidence"]["value"])
    made, best = [], None
    for r in row["runs_scored"]:
        if made and best["confidence"]["value"] >= unsure and not r["runner_up"]:
            break
        made.append(r)
        best = min(made, key=key)
    return best, len(made)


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
    result = {rank: analyse(rows, a.slack, rank) for rank in ("engine", "confidence")}
    write_json(folder / f"summary_{label}.json", {"machine": machine(), "label": label, "slack": a.slack, **result,
                                                  "rows": rows})
    print(json.dumps({rank: {k: v for k, v in r.items() if k != "per_set"} for rank, r in result.items()}, indent=1))


if __name__ == "__main__":
    main()
