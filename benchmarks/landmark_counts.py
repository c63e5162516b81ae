"""More landmarks, better maps? The paper's Fig. 3, and the choice of the landmark constants.

For each pair, 50 random ground-truth landmarks are drawn once (seeded by
the pair) and the first 3, 5, 10, 20, 50 of them are used (nested: a user
adds landmarks, never swaps them).  Each setting of the landmark features
(``Options.landmark_weight``, ``landmark_width``, ``landmark_rule``;
weight 0 = the features off, the landmarks still pinned and kept in every
sample) is run with the
chosen preset with a single run (``max_runs=1``: the landmarks' own start,
no adaptive restarts), and optionally pyFM's ZoomOut from the same landmarks.  Rows
go to ``OUT/landmark_counts/rows.jsonl`` as they finish (a re-run skips
rows done).  Then, per class, the setting that scores best on the *other*
classes (mean % within 0.05 over their pairs and counts; ties by 0.025)
is the one the class is scored with: the leave-one-class-out table.

Usage:
  python benchmarks/landmark_counts.py OUT_DIR [--data tosca|scape] [--pairs FILE]
         [--counts 3,5,10,20,50] [--weights 0,1] [--widths 0.1] [--rule fixed|count] [--preset default] [--pyfm | --pyfm-only] [--jobs 2]
         [--tag wide]  (OUT/landmark_counts_wide: another set of pairs, kept apart)
         [--variant remeshed]  (OUT/landmark_counts_remeshed: the target from stress_set.py)
         [--set FIELD=VALUE ...]  (an option of the preset changed in every ICSKM run; give it a --tag)
         [--save-maps]  (OUT/landmark_counts*/maps/: each ICSKM cell's candidate maps and landmarks, .npz)

With ``--variant`` (one of ``stress_set.py``'s: remeshed, coarse, fine,
noisy, moved) the target is the stress set's rewritten one (``OUT/stress/``,
made if missing): no shared triangulation, the truth through the nearest
vertex, each landmark paired with its true partner there (a landmark whose
partner another landmark already has is skipped, so the sets stay nested).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, kept_kind, machine, option_overrides, read_pairs, run_resumable, write_json  # noqa: E402


def _landmarks(n_vertices: int, key: str, most: int = 50):
    import hashlib

    import numpy as np

    seed = int.from_bytes(hashlib.sha256(key.encode()).digest()[:4], "little")
    return np.random.default_rng(seed).choice(n_vertices, size=most, replace=False)


def run_one(task: dict) -> dict:
    from dataclasses import replace

    import numpy as np
    from threadpoolctl import threadpool_limits

    from stress_set import read_pair

    from icskm_core import PRESETS
    from icskm_core.bench import pyfm_zoomout
    from icskm_core.evaluate import ProtocolSamples, geodesic_errors, summarise
    from icskm_core.geodesic import DistanceSolver
    from icskm_core.pipeline import FIT_KIND, ZOOMOUT_FROM, ZOOMOUT_K0, ZOOMOUT_KIND, match

    with threadpool_limits(1):
        X, Y, truth = read_pair(task)  # a stress variant's truth goes through the nearest vertex
        drawn = _landmarks(X.n_vertices, f"{task['source']}_to_{task['target']}")
        drawn = drawn[np.sort(np.unique(truth[drawn], return_index=True)[1])]  # one landmark per partner, order kept
        lm = drawn[: task["count"]]
        pairs = np.stack([lm, truth[lm]], 1)
        t = time.perf_counter()
        if task["method"] == "pyfm-zoomout":
            p2p_xy, p2p_yx = pyfm_zoomout(X, Y, pairs), None
        else:
            w, width, rule = setting(task)
            # one run from the landmarks' own start (max_runs=1): the figures are the landmarks' doing
            o = replace(PRESETS[task["preset"]], landmark_weight=w, landmark_width=width or 0.05,
                        landmark_rule=rule if rule != "-" else "fixed", max_runs=1, **task.get("overrides", {}))
            seen = _Candidates()
            r = match(X, Y, o, landmarks=pairs, init="landmarks", parallel=False, progress=seen)
            p2p_xy, p2p_yx = r.p2p_xy, r.p2p_yx
        seconds = time.perf_counter() - t
        pts = ProtocolSamples.for_mesh(X).points
        solver = DistanceSolver(Y.V, Y.F)
        err = lambda p2p: geodesic_errors(Y, p2p, truth[pts], pts, solver=solver)  # noqa: E731
        s = summarise(err(p2p_xy))
        extra = {}
        if task["method"] != "pyfm-zoomout" and seen.zoomout is not None:
            # every candidate scored against the truth: ZoomOut's keep rule can be replayed (zoomout_rules), and so can
            # the choice between the runs (ad hoc at stop 28, BENCHMARKS.md *Two starts*).
            # "run" is the run ZoomOut started from; with Options.landmark_auto, "runs" holds both runs (the
            # landmarks' own start, then the automatic start)
            cues = ("confidence", "orientation", "descriptor_distance", "landmark_misfit", "pullback_residual")
            scored = [{q: c.get(q) for q in cues} | {"kind": c["kind"], "run": c["run"]} for c in r.init_info["restarts"]]
            runs = [{"summary": summarise(err(seen.maps[c["run"]])), **c} for c in scored if c["kind"] == "run"]
            zo = next(c for c in scored if c["kind"] == ZOOMOUT_KIND)
            from_run = next(c for c in runs if c["run"] == seen.zoomout_from)
            extra = {"candidates": {"run": from_run, "zoomout": {"summary": summarise(err(seen.zoomout)), **zo}},
                     "kept": "zoomout" if kept_kind(r.init_info) == ZOOMOUT_KIND else "run", "timings": r.timings,
                     "zoomout_from": ZOOMOUT_FROM, "zoomout_k0": ZOOMOUT_K0 if ZOOMOUT_FROM == "run" else 20}
            if len(runs) > 1:
                extra["candidates"]["runs"] = runs
            if seen.fit is not None:  # Options.landmark_fit: the descriptor map, judged against the candidate kept
                fit = next(c for c in scored if c["kind"] == FIT_KIND)
                extra["candidates"]["fit"] = {"summary": summarise(err(seen.fit)), **fit}
                extra["kept"] = "fit" if kept_kind(r.init_info) == FIT_KIND else extra["kept"]
            if task.get("maps_dir"):  # for studying choosers offline: every candidate's map, not only its scores
                _save_maps(task, pairs, r, seen)
    exact = float(np.mean(p2p_xy[lm] == truth[lm]))
    exact_yx = None if p2p_yx is None else float(np.mean(p2p_yx[truth[lm]] == lm))
    return {**task, "summary": s, "exact_xy": exact, "exact_yx": exact_yx, "seconds": seconds, **extra}


def _save_maps(task: dict, pairs, result, seen) -> None:
    """``MAPS_DIR/SOURCE_TARGET_COUNT[_VARIANT].npz``: the landmark pairs, the final maps and each candidate's map
    X -> Y (``run``: the run ZoomOut began at; ``zoomout``; ``fit`` when there is one), written whole or not at all."""
    import numpy as np

    name = "_".join([task["source"], task["target"], str(task["count"])] + ([task["variant"]] if task.get("variant") else []))
    maps = {"pairs": pairs, "final_xy": result.p2p_xy, "run": seen.run_map(), "zoomout": seen.zoomout}
    if result.p2p_yx is not None:
        maps["final_yx"] = result.p2p_yx
    if seen.fit is not None:
        maps["fit"] = seen.fit
    path = Path(task["maps_dir"]) / f"{name}.npz"
    path.parent.mkdir(parents=True, exist_ok=True)
    part = path.with_suffix(".part.npz")
    np.savez_compressed(part, **maps)
    part.replace(path)


class _Candidates:
    """A match's progress callback that keeps each run's last map, the run ZoomOut started from, the ZoomOut
    candidate's map and the descriptor map's (``Options.landmark_fit``)."""

    def __init__(self):
        self.maps, self.run, self.zoomout, self.zoomout_from, self.fit = {}, 0, None, None, None

    def __call__(self, ev):
        import numpy as np

        from icskm_core.pipeline import FitJudged, Phase, RunStarted, ZoomOutJudged

        if not isinstance(ev, Phase):
            self.maps[self.run] = ev.p2p_xy
        elif isinstance(ev, RunStarted):
            self.run = ev.run
        elif isinstance(ev, ZoomOutJudged):
            self.zoomout = ev.zoomout_maps[0]
            self.zoomout_from = next(r for r, m in self.maps.items() if np.array_equal(m, ev.run_map))
        elif isinstance(ev, FitJudged):
            self.fit = ev.fit_maps[0]

    def run_map(self):
        """The map of the run ZoomOut began at (the run the ranking kept)."""
        return self.maps[self.zoomout_from]


def setting(r: dict) -> tuple:
    """(weight, width, rule); with weight 0 the features are off and width and rule do not apply.
    Rows stored before the rule existed used the count rule."""
    if r["weight"] == 0:
        return (0.0, 0.0, "-")
    return (r["weight"], r["width"], r.get("rule", "count"))


def row_key(t: dict) -> str:
    return json.dumps([t["source"], t["target"], t["count"], t["method"], t["preset"], *setting(t)])


GRID_COUNTS = (5, 20, 50)  # the counts every setting of the grid was run at


def loco(rows: list[dict]) -> dict:
    """Leave-one-class-out choice among the ICSKM settings (on the grid's counts); returns {class: {...}}."""
    import re

    import numpy as np

    icskm = [r for r in rows if r["method"] == "icskm" and r["count"] in GRID_COUNTS]
    # only settings run on every pair and count compare fairly
    cells = {(r["source"], r["target"], r["count"]) for r in icskm}
    settings = sorted(st for st in {setting(r) for r in icskm}
                      if {(r["source"], r["target"], r["count"]) for r in icskm if setting(r) == st} == cells)
    cls = lambda r: re.sub(r"\d+$", "", r["source"])  # noqa: E731
    classes = sorted({cls(r) for r in icskm})

    def score(rs):
        return (np.mean([r["summary"]["within_0.05"] for r in rs]), np.mean([r["summary"]["within_0.025"] for r in rs]))

    out = {}
    for c in classes:
        others = [r for r in icskm if cls(r) != c]
        mine = [r for r in icskm if cls(r) == c]
        if not others:
            best = settings[0]
        else:
            best = max(settings, key=lambda st: score([r for r in others if setting(r) == st]))
        chosen = [r for r in mine if setting(r) == best]
        out[c] = {"setting": {"weight": best[0], "width": best[1], "rule": best[2]},
                  "within_0.025_0.05": score(chosen) if chosen else None,
                  "per_setting": {f"{w}/{s}/{rl}": score([r for r in mine if setting(r) == (w, s, rl)]) for w, s, rl in settings}}
    return out


#: the keep rule of a landmark start's ZoomOut candidate, replayed: kept when its confidence is higher by MARGIN or
#: more (a negative margin: lower by at most -MARGIN) and its descriptor distance at most (1 + SLACK) x the run's
#: (inf margin: never kept, -inf: always; inf slack: no test)
MARGINS = (-float("inf"), -0.08, -0.06, -0.04, -0.02, -0.01, 0.0, 0.02, 0.04, 0.06, 0.08, float("inf"))
SLACKS = (0.0, 0.02, 0.05, 0.1, 0.2, float("inf"))


def zoomout_kept(c: dict, margin: float, slack: float) -> bool:
    """Would the rule (margin, slack) keep the ZoomOut candidate of the row's ``candidates`` ``c``?"""
    from icskm_core.pipeline import zoomout_wins

    z, r = c["zoomout"], c["run"]
    return zoomout_wins(z["confidence"], r["confidence"], z["descriptor_distance"], r["descriptor_distance"], margin, slack)


#: how a rule is scored on a set of cells: ``both``, the mean of % within 0.025 and within 0.05 (then 0.05): the
#: issue's bars are at both thresholds (stop 22 on); ``0.05``, % within 0.05, then 0.025 (stops 18 to 21)
CRITERIA = ("both", "0.05")


def zoomout_rules(rows: list[dict], by: str = "both") -> dict:
    """The keep rule replayed for every (margin, slack) of :data:`MARGINS` x :data:`SLACKS` on the rows that
    scored both candidates against the truth, and chosen leave one class out: each class scored with the rule best
    on the *other* classes (by the criterion ``by`` of :data:`CRITERIA`; ties to the rule that keeps the candidate
    least: the larger margin, then the smaller slack).  ``pooled`` and ``chosen`` are (% within 0.05, 0.025)."""
    import re

    import numpy as np

    both = [r for r in rows if r.get("candidates") and "descriptor_distance" in r["candidates"]["run"]]
    cls = lambda r: "mesh" if r["source"].startswith("mesh") else re.sub(r"\d+$", "", r["source"])  # noqa: E731
    rules = [(m, sl) for m in MARGINS for sl in SLACKS]

    if by not in CRITERIA:
        raise ValueError(f"by must be one of {CRITERIA}, got {by!r}")

    def score(rs, rule):
        picked = [r["candidates"]["zoomout" if zoomout_kept(r["candidates"], *rule) else "run"]["summary"] for r in rs]
        a, b = float(np.mean([p["within_0.05"] for p in picked])), float(np.mean([p["within_0.025"] for p in picked]))
        return a, b, *(((a + b) / 2, a) if by == "both" else (a, b)), rule[0], -rule[1]

    off = (float("inf"), float("inf"))
    out = {"pooled": {f"{m}/{sl}": score(both, (m, sl))[:2] for m, sl in rules}, "loco": {}}
    for c in sorted({cls(r) for r in both}):
        others, mine = [r for r in both if cls(r) != c], [r for r in both if cls(r) == c]
        rule = max(rules, key=lambda rl: score(others, rl)[2:]) if others else off
        out["loco"][c] = {"rule": list(rule), "cells": len(mine), "chosen": score(mine, rule)[:2],
                          "off": score(mine, off)[:2],
                          "kept": sum(zoomout_kept(r["candidates"], *rule) for r in mine)}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--data", default="tosca")
    ap.add_argument("--pairs")
    ap.add_argument("--counts", default="3,5,10,20,50")
    ap.add_argument("--weights", default="0,1")
    ap.add_argument("--widths", default="0.1")
    ap.add_argument("--rule", default="fixed", choices=["fixed", "count"])
    ap.add_argument("--preset", default="default")
    ap.add_argument("--pyfm", action="store_true", help="also run pyFM's ZoomOut from the same landmarks")
    ap.add_argument("--pyfm-only", action="store_true", help="run pyFM's ZoomOut alone (no ICSKM run)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--tag", default="", help="write to OUT/landmark_counts_TAG (another set of pairs, e.g. wide)")
    ap.add_argument("--variant", default=None, help="a stress_set.py variant of the target (remeshed, coarse, ...)")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                    help="override an option of the preset in every ICSKM run (with --tag: its rows kept apart)")
    ap.add_argument("--save-maps", action="store_true", help="also write each ICSKM cell's candidate maps (OUT/.../maps/)")
    a = ap.parse_args()
    root = data_dir() / a.data
    pairs_file = Path(a.pairs) if a.pairs else root / "pairs.txt"
    pairs = read_pairs(pairs_file)
    counts = [int(c) for c in a.counts.split(",")]
    tasks = []
    for s, t in pairs:
        for c in counts:
            base = {"root": str(root), "data": a.data, "source": s, "target": t, "count": c}
            for w in ([] if a.pyfm_only else (float(x) for x in a.weights.split(","))):
                for wd in (float(x) for x in a.widths.split(",")):
                    tasks.append({**base, "method": "icskm", "preset": a.preset, "weight": w, "width": wd, "rule": a.rule})
            if a.pyfm or a.pyfm_only:
                tasks.append({**base, "method": "pyfm-zoomout", "preset": "-", "weight": 0.0, "width": 0.0, "rule": "-"})
    tasks = list({row_key(t): t for t in tasks}.values())  # weight 0 is one setting whatever the width
    overrides = option_overrides(a.set)
    for t in tasks:
        if t["method"] == "icskm" and overrides:
            t["overrides"] = overrides
    if a.variant:
        from stress_set import variant_folder

        folders = {(s, t): str(variant_folder(Path(a.out) / "stress", root / "meshes", s, t, a.variant)) for s, t in pairs}
        for t in tasks:
            t["folder"], t["variant"] = folders[t["source"], t["target"]], a.variant
    out = Path(a.out) / ("landmark_counts" + "".join(f"_{x}" for x in (a.tag, a.variant) if x))
    out.mkdir(parents=True, exist_ok=True)
    if a.save_maps:
        for t in tasks:
            if t["method"] == "icskm":
                t["maps_dir"] = str(out / "maps")
    rows_file = out / f"rows_{a.data}.jsonl"
    done = run_resumable(run_one, tasks, a.jobs, rows_file, row_key,
                         lambda r: f"{r['source']}->{r['target']} {r['count']:>2} lm {r['method']} w={r['weight']} "
                                   f"s={r['width']}: {r['summary']['within_0.025']:.1f} / {r['summary']['within_0.05']:.1f}, "
                                   f"exact {r['exact_xy']:.2f} ({r['seconds']:.0f}s)")
    rows = [r for r in done.values() if r["preset"] in (a.preset, "-")]  # every stored run of this preset (and pyFM)
    write_json(out / f"summary_{a.data}_{a.preset}.json", {"machine": machine(), "preset": a.preset,
                                                           "loco": loco(rows), "zoomout": zoomout_rules(rows),
                                                           "rows": rows})
    print(json.dumps(loco(rows), indent=1))


if __name__ == "__main__":
    main()
