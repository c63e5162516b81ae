"""Does the confidence tell right maps from wrong ones?  Calibration on the
development pairs and the stress set (``benchmarks/stress_set.py``).

Every pair is matched once with ``icskm match``'s defaults but a single run
(``max_runs=1``: the raw relation between the number and the truth, before
adaptive effort acts on it), and scored against the truth (1024 protocol
samples, % within 0.05; the stress set's truth goes through the nearest
vertex).  A map is *right* at >= 80 % within 0.05.  Rows go to
``OUT/confidence/rows.jsonl`` as they finish (a re-run skips rows done).

The analysis: the area under the ROC curve of the confidence (and, beside
it, of its parts and of the pullback residual) for telling right from
wrong; and the threshold LOW chosen leave-one-class-out: for each class,
the threshold that minimises 2 x (wrong maps not flagged) + (right maps
flagged) on the *other* classes, scored on this one.  A plot of confidence
against % within 0.05 (``confidence.png``).

Usage: python benchmarks/confidence_calibration.py OUT_DIR [--jobs 2] [--sets tosca,scape,stress] [--preset default]
       [--set OPTION=VALUE ...] [--label NAME] [--only PAIRS_FILE]  (only these pairs of the tosca and scape sets)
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
from _common import data_dir, machine, map_residual, option_overrides, read_pairs, read_rows, run_rows, write_json  # noqa: E402

RIGHT = 80.0  # % within 0.05 for a map to count as right
THRESHOLDS = tuple(round(0.3 + 0.05 * i, 2) for i in range(11))


def tasks_for(sets: list[str], out: Path, preset: str) -> list[dict]:
    tasks = []
    lists = {"tosca": ("tosca", data_dir() / "tosca" / "pairs.txt"), "scape": ("scape", data_dir() / "scape" / "pairs.txt"),
             "scape-extra": ("scape", Path(__file__).with_name("pairs_scape_extra.txt"))}
    for name in sets:
        if name in lists:
            data, pairs = lists[name]
            root = data_dir() / data
            for s, t in read_pairs(pairs):
                tasks.append({"set": name, "key": f"{s}_to_{t}", "source": str(root / "meshes" / f"{s}.off"),
                              "target": str(root / "meshes" / f"{t}.off"), "truth": None, "preset": preset,
                              "class": re.sub(r"\d+$", "", s)})
    if "stress" in sets:
        index = out / "stress" / "index.json"
        if not index.exists():
            raise SystemExit(f"{index} not found: run benchmarks/stress_set.py {out} first")
        for e in json.loads(index.read_text()):
            f = Path(e["folder"])
            tasks.append({"set": f"stress-{e['variant']}", "key": f"{e['pair']}_{e['variant']}", "source": str(f / "source.off"),
                          "target": str(f / "target.off"), "truth": str(f / "truth.txt"), "preset": preset,
                          "class": re.sub(r"\d+$", "", e["source"])})
    return tasks


def run_one(task: dict) -> dict:
    import numpy as np
    from threadpoolctl import threadpool_limits

    from icskm_core import PRESETS, read_mesh
    from icskm_core.evaluate import ProtocolSamples, geodesic_errors, summarise
    from icskm_core.io import read_map
    from icskm_core.pipeline import match

    with threadpool_limits(1):
        X, Y = read_mesh(task["source"]), read_mesh(task["target"])
        o = replace(PRESETS[task["preset"]], **{"max_runs": 1, **task.get("overrides", {})})
        t = time.perf_counter()
        r = match(X, Y, o, parallel=False)
        seconds = time.perf_counter() - t
        truth = np.arange(X.n_vertices) if task["truth"] is None else read_map(task["truth"], X.n_vertices, Y.n_vertices)
        pts = ProtocolSamples.for_mesh(X).points
        s = summarise(geodesic_errors(Y, r.p2p_xy, truth[pts], pts))
        residual = map_residual(X, Y, r.p2p_xy, r.p2p_yx)
        from icskm_core.confidence import IsometryProbe

        absolute = IsometryProbe(X, Y, seed=o.seed).kept(r.p2p_xy, stretch=0.0)  # the rule without the stretch
    return {**task, "summary": s, "confidence": r.confidence.as_dict(), "pullback_residual": residual,
            "isometry_absolute": absolute, "alternatives": r.init_info.get("alternatives"),
            "runs": len(r.init_info.get("restarts", [])) or 1,
            "seconds": seconds, "timings": r.timings}


def auc(scores, labels) -> float:
    """Probability that a right map scores above a wrong one (ties count half)."""
    import numpy as np

    s, y = np.asarray(scores, float), np.asarray(labels, bool)
    pos, neg = s[y], s[~y]
    if not len(pos) or not len(neg):
        return float("nan")
    return float(((pos[:, None] > neg[None, :]).sum() + 0.5 * (pos[:, None] == neg[None, :]).sum()) / (len(pos) * len(neg)))


def counts(rows, low: float) -> dict:
    right = [r for r in rows if r["summary"]["within_0.05"] >= RIGHT]
    wrong = [r for r in rows if r["summary"]["within_0.05"] < RIGHT]
    return {"right": len(right), "right_flagged": sum(r["confidence"]["value"] < low for r in right),
            "wrong": len(wrong), "wrong_silent": sum(r["confidence"]["value"] >= low for r in wrong)}


def analyse(rows: list[dict]) -> dict:
    labels = [r["summary"]["within_0.05"] >= RIGHT for r in rows]
    out = {"auc": {"confidence": auc([r["confidence"]["value"] for r in rows], labels),
                   "isometry": auc([r["confidence"]["isometry"] for r in rows], labels),
                   "orientation": auc([r["confidence"]["orientation"] for r in rows], labels),
                   "isometry without the stretch": auc([r["isometry_absolute"] for r in rows], labels),
                   "pullback_residual (lower)": auc([-r["pullback_residual"] for r in rows], labels)}}
    cost = lambda c: 2 * c["wrong_silent"] + c["right_flagged"]  # noqa: E731
    loco = {}
    for cls in sorted({r["class"] for r in rows}):
        others = [r for r in rows if r["class"] != cls]
        low = min(THRESHOLDS, key=lambda t: (cost(counts(others, t)), t))
        loco[cls] = {"low": low, **counts([r for r in rows if r["class"] == cls], low)}
    out["loco"] = loco
    out["loco_total"] = {k: sum(v[k] for v in loco.values()) for k in ("right", "right_flagged", "wrong", "wrong_silent")}
    from icskm_core.confidence import LOW

    out["shipped_low"] = LOW
    out["shipped"] = counts(rows, LOW)
    out["per_set"] = {s: {"pairs": len(rs), "within_0.025": _mean(rs, "within_0.025"), "within_0.05": _mean(rs, "within_0.05"),
                          "within_0.1": _mean(rs, "within_0.1"), **counts(rs, LOW)}
                      for s in sorted({r["set"] for r in rows}) for rs in [[r for r in rows if r["set"] == s]]}
    return out


def _mean(rows, key) -> float:
    return round(sum(r["summary"][key] for r in rows) / len(rows), 2)


def plot(rows, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from icskm_core.confidence import LOW

    fig = Figure(figsize=(5.5, 4), dpi=110)
    ax = fig.add_subplot()
    for s in sorted({r["set"] for r in rows}):
        rs = [r for r in rows if r["set"] == s]
        ax.scatter([r["confidence"]["value"] for r in rs], [r["summary"]["within_0.05"] for r in rs], s=14, label=s, alpha=0.8)
    ax.axvline(LOW, color="k", lw=0.8, ls="--")
    ax.axhline(RIGHT, color="grey", lw=0.8, ls=":")
    ax.set_xlabel("confidence (no ground truth)")
    ax.set_ylabel("% within 0.05 (against the truth)")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 101)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--sets", default="tosca,scape,stress")
    ap.add_argument("--preset", default="default")
    ap.add_argument("--set", action="append", default=[], metavar="OPTION=VALUE",
                    help="override an option of the preset (e.g. init_rank=isometry, max_runs=3); the label names it")
    ap.add_argument("--only", metavar="PAIRS_FILE", help="run only these pairs of the tosca and scape sets (SRC TGT lines)")
    ap.add_argument("--label", help="name of this configuration (default: the preset and the overrides)")
    ap.add_argument("--reuse-confident", metavar="LABEL",
                    help="with only max_runs overridden: take the rows of LABEL whose single run was confident "
                         "(adaptive effort stops after a confident first run, so the result is that run)")
    a = ap.parse_args()
    overrides = option_overrides(a.set)
    label = a.label or "_".join([a.preset] + [f"{k}-{v}" for k, v in overrides.items()])
    out = Path(a.out)
    folder = out / "confidence"
    folder.mkdir(parents=True, exist_ok=True)
    rows_file = folder / f"rows_{label}.jsonl"
    done = read_rows(rows_file, lambda r: r["key"])
    tasks = [dict(t, overrides=overrides, label=label) for t in tasks_for(a.sets.split(","), out, a.preset)]
    if a.only:  # e.g. the stress set's own pairs, plain, beside their rewritten targets
        keep = {"_to_".join(p) for p in read_pairs(a.only)}
        tasks = [t for t in tasks if t["set"].startswith("stress") or t["key"] in keep]
    if a.reuse_confident:
        if set(overrides) - {"max_runs"}:
            raise SystemExit("--reuse-confident applies when only max_runs is overridden")
        from icskm_core.confidence import LOW

        for r in read_rows(folder / f"rows_{a.reuse_confident}.jsonl", lambda r: r["key"]).values():
            if r["confidence"]["value"] >= LOW and r["key"] not in done:
                done[r["key"]] = dict(r, overrides=overrides, label=label, reused_from=a.reuse_confident)
    todo = [t for t in tasks if t["key"] not in done]
    print(f"{len(tasks)} pairs, {len(todo)} to run", file=sys.stderr)
    run_rows(run_one, todo, a.jobs, rows_file, done, lambda r: r["key"],
             lambda r: f"{r['key']}: {r['summary']['within_0.05']:.1f} % within 0.05, confidence "
                       f"{r['confidence']['value']:.2f} ({r['seconds']:.0f}s)")
    rows = [done[t["key"]] for t in tasks]
    result = analyse(rows)
    write_json(folder / f"summary_{label}.json", {"machine": machine(), "label": label, **result, "rows": rows})
    plot(rows, folder / f"confidence_{label}.png")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
