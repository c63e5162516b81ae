"""ZoomOut beside an automatic run: does the candidate a landmark start makes pay after an automatic start too?

Every pair is matched by a preset with ``auto_zoomout`` on (``Options.auto_zoomout``: ZoomOut from the kept
run's 30 x 30 functional map to k, refined, kept unless the run is more confident by more than
``pipeline.ZOOMOUT_MARGIN``).  The pipeline's ``ZoomOutJudged`` event hands over both maps; both are scored
against the truth, so any keep rule (margin, descriptor slack) can be replayed and chosen leave one class out.
For a preset with a polish (``accurate``, ``thorough``) both candidates are polished here as the preset polishes
the map it keeps (the same iterations, from both of its maps), so each arm is the map that preset returns (the
other way aside: the pairs where it acted are counted in the summary).  Rows go to
``OUT/auto_zoomout/rows_PRESET.jsonl`` as they finish; a re-run skips rows done.

Usage: python benchmarks/auto_zoomout.py OUT_DIR [--preset accurate] [--sets tosca,scape,stress] [--jobs 2]
(``stress`` reads ``OUT_DIR/stress/index.json``: run ``benchmarks/stress_set.py OUT_DIR`` first)
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine, read_rows, run_rows, write_json  # noqa: E402
from confidence_calibration import tasks_for  # noqa: E402
from landmark_counts import zoomout_kept as kept  # noqa: E402  (the keep rule on a row's two candidates)

INF = float("inf")
MARGINS = (-INF, -0.04, -0.02, -0.01, 0.0, 0.02)
SLACKS = (INF, 0.2, 0.1, 0.05, 0.0)


def run_one(task: dict) -> dict:
    import numpy as np
    from threadpoolctl import threadpool_limits

    from icskm_core import PRESETS, read_mesh
    from icskm_core.evaluate import ProtocolSamples, geodesic_errors, summarise
    from icskm_core.geodesic import DistanceSolver
    from icskm_core.io import read_map
    from icskm_core.pipeline import ZoomOutJudged, match
    from icskm_core.refine import bijective_refine_iter

    judged = []
    with threadpool_limits(1):
        X, Y = read_mesh(task["source"]), read_mesh(task["target"])
        o = replace(PRESETS[task["preset"]], auto_zoomout=True)
        t = time.perf_counter()
        r = match(X, Y, o, parallel=False, progress=lambda ev: judged.append(ev) if isinstance(ev, ZoomOutJudged) else None)
        seconds = time.perf_counter() - t
        truth = np.arange(X.n_vertices) if task["truth"] is None else read_map(task["truth"], X.n_vertices, Y.n_vertices)
        pts = ProtocolSamples.for_mesh(X).points
        solver = DistanceSolver(Y.V, Y.F)
        score = lambda p: summarise(geodesic_errors(Y, p, truth[pts], pts, solver=solver))  # noqa: E731
        row = {**task, "final": score(r.p2p_xy), "final_confidence": r.confidence.value, "seconds": seconds,
               "timings": r.timings, "other_way": "other_way" in r.timings}
        if judged:
            j = judged[0]
            run_xy, zoomout_xy = j.run_map, j.zoomout_maps[0]
            if o.polish:  # both arms as the preset returns them when kept: polished (pipeline._Matcher.polish)
                from icskm_core.spectrum import compute_spectra

                sx, sy = compute_spectra([X, Y], o.k, parallel=False)
                polished = lambda maps: list(bijective_refine_iter(  # noqa: E731
                    sx.evecs, sy.evecs, sx.mass, sy.mass, *maps, k=o.k, iters=o.polish, search=o.dense_nn))[-1].p2p_xy
                run_xy, zoomout_xy = polished(j.run_state.maps()), polished(j.zoomout_maps)
            row["candidates"] = {
                "run": {"summary": score(run_xy), "confidence": j.run_confidence, "descriptor_distance": j.run_descriptor},
                "zoomout": {"summary": score(zoomout_xy), "confidence": j.zoomout_confidence,
                            "descriptor_distance": j.zoomout_descriptor},
                "kept": j.kept}
    return row


def class_of(r: dict) -> str:
    name = Path(r["source"]).stem if r["set"] in ("tosca", "scape") else r["class"]
    return "scape" if name.startswith("mesh") else re.sub(r"\d+$", "", name)


def analyse(rows: list[dict]) -> dict:
    """Pooled % within 0.025 / 0.05 for every rule, and the rule chosen leave one class out (by the mean of the
    two; ties to the rule that keeps ZoomOut least: the larger margin, then the smaller slack)."""
    from icskm_core.pipeline import ZOOMOUT_MARGIN, ZOOMOUT_SLACK

    both = [r for r in rows if "candidates" in r]
    rules = [(m, s) for m in MARGINS for s in SLACKS] + [(INF, INF)]

    def score(rs, rule):
        ps = [r["candidates"]["zoomout" if kept(r["candidates"], *rule) else "run"]["summary"] for r in rs]
        a = sum(p["within_0.025"] for p in ps) / len(ps)
        b = sum(p["within_0.05"] for p in ps) / len(ps)
        return a, b

    key = lambda rs, rule: ((sum(score(rs, rule)) / 2), rule[0], -rule[1])  # noqa: E731
    out = {"rows": len(both), "other_way": sum(r["other_way"] for r in both),
           "pooled": {f"{m}/{s}": score(both, (m, s)) for m, s in rules}, "loco": {}, "per_set": {}}
    held = []
    for c in sorted({class_of(r) for r in both}):
        mine, others = [r for r in both if class_of(r) == c], [r for r in both if class_of(r) != c]
        rule = max(rules, key=lambda rl: key(others, rl)) if others else (INF, INF)
        out["loco"][c] = {"rule": list(rule), "pairs": len(mine), "chosen": score(mine, rule),
                          "without": score(mine, (INF, INF)), "kept": sum(kept(r["candidates"], *rule) for r in mine)}
        held.append((len(mine), *score(mine, rule), *score(mine, (INF, INF))))
    n = sum(h[0] for h in held)
    out["loco_pooled"] = {"chosen": [sum(h[0] * h[i] for h in held) / n for i in (1, 2)],
                          "without": [sum(h[0] * h[i] for h in held) / n for i in (3, 4)]}
    for s in sorted({r["set"] for r in both}):
        rs = [r for r in both if r["set"] == s]
        out["per_set"][s] = {"pairs": len(rs), "without": score(rs, (INF, INF)),
                             "shipped rule": score(rs, (ZOOMOUT_MARGIN, ZOOMOUT_SLACK))}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--preset", default="accurate")
    ap.add_argument("--sets", default="tosca,scape,stress")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    out = Path(a.out)
    folder = out / "auto_zoomout"
    folder.mkdir(parents=True, exist_ok=True)
    rows_file = folder / f"rows_{a.preset}.jsonl"
    done = read_rows(rows_file, lambda r: r["key"])
    tasks = tasks_for(a.sets.split(","), out, a.preset)
    todo = [t for t in tasks if t["key"] not in done]
    print(f"{len(tasks)} pairs, {len(todo)} to run", file=sys.stderr)

    def line(r):
        c = r.get("candidates")
        if not c:
            return f"{r['key']}: {r['final']['within_0.05']:.1f} % within 0.05 (no ZoomOut candidate)"
        return (f"{r['key']}: run {c['run']['summary']['within_0.05']:.1f}, ZoomOut {c['zoomout']['summary']['within_0.05']:.1f}"
                f" % within 0.05, {'ZoomOut' if c['kept'] else 'the run'} kept; final {r['final']['within_0.05']:.1f}"
                f" ({r['seconds']:.0f}s)")

    run_rows(run_one, todo, a.jobs, rows_file, done, lambda r: r["key"], line)
    rows = [done[t["key"]] for t in tasks]
    result = analyse(rows)
    write_json(folder / f"summary_{a.preset}.json", {"machine": machine(), "preset": a.preset, **result})
    print(json.dumps({k: v for k, v in result.items() if k != "pooled"}, indent=1))


if __name__ == "__main__":
    main()
