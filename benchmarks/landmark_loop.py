"""The studio's loop: run, add a landmark where the map is worst, run again from the map shown.

For each pair (one class: the truth is the identity), the first map is
``icskm match``'s automatic one; then, ten times, the worst-mapped of the
protocol's 1024 samples (the truth known, as a user's eye would be) becomes
a landmark paired with its true partner, and the match runs again warm-started
from the current map with all the landmarks so far (what *Run* does in the
studio).  % within 0.05 after each step goes to
``OUT/landmark_loop/<pair>.json`` and a plot ``landmark_loop.png``.

With ``--variant remeshed`` (or another of ``stress_set.py``'s variants) the
target is the stress set's rewritten one (``OUT/stress/``, made if missing):
no shared triangulation, the truth through the nearest vertex, each landmark
paired with its true partner there; the results go to
``OUT/landmark_loop_<variant>/``.

Usage: python benchmarks/landmark_loop.py OUT_DIR [--pairs FILE] [--steps 10] [--preset default] [--jobs 2]
       [--stop-at 99]  (a pair stops once its map is that good: a user would stop there too)
       [--variant remeshed]
       [--set warm_zoomout=0]  (an Options field of the preset overridden, repeatable)
       [--tag NAME]  (OUT/landmark_loop_NAME: another setting, kept apart)
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, kept_kind, machine, option_overrides, read_pairs, write_json  # noqa: E402


def _kept(res) -> str | None:
    """Which candidate a warm start kept: "run 1", "run 2" (the landmarks' own start), "map given, refined"."""
    kept = res.init_info.get("kept_run")
    if not res.init_info.get("restarts") or kept is None:
        return None
    kind = kept_kind(res.init_info)
    return kind if kind != "run" else f"run {kept + 1}"


def run_pair(task: dict) -> dict:
    from dataclasses import replace

    import numpy as np
    from stress_set import read_pair
    from threadpoolctl import threadpool_limits

    from icskm_core import PRESETS
    from icskm_core.evaluate import ProtocolSamples, geodesic_errors, summarise
    from icskm_core.geodesic import DistanceSolver
    from icskm_core.pipeline import match

    with threadpool_limits(1):
        X, Y, truth = read_pair(task)  # a stress variant's truth goes through the nearest vertex
        pts = ProtocolSamples.for_mesh(X).points
        solver = DistanceSolver(Y.V, Y.F)
        o = replace(PRESETS[task["preset"]], **task.get("set", {}))
        res = match(X, Y, o, parallel=False)
        steps = []
        landmarks: list[int] = []
        for step in range(task["steps"] + 1):
            err = geodesic_errors(Y, res.p2p_xy, truth[pts], pts, solver=solver)
            s = summarise(err)
            steps.append({"landmarks": len(landmarks), "within_0.025": s["within_0.025"], "within_0.05": s["within_0.05"],
                          "confidence": res.confidence.value if res.confidence else None,
                          "exact": bool(all(res.p2p_xy[v] == truth[v] for v in landmarks)), "kept": _kept(res),
                          "candidates": res.init_info.get("restarts")})
            if step == task["steps"] or s["within_0.05"] >= task.get("stop_at", 101.0):
                break  # the user stops adding landmarks
            order = [int(v) for v in pts[np.argsort(-err)] if int(v) not in landmarks]
            landmarks.append(order[0])
            lm = np.array([[v, truth[v]] for v in landmarks])
            res = match(X, Y, o, landmarks=lm, init=np.asarray(res.p2p_xy), parallel=False)
    return {**task, "steps": steps}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--pairs", default=str(Path(__file__).with_name("pairs_tosca_subset.txt")))
    ap.add_argument("--data", default="tosca")
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--preset", default="default")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--stop-at", type=float, default=101.0,
                    help="stop adding landmarks to a pair once its map reaches this %% within 0.05 (default: never)")
    ap.add_argument("--variant", default=None, help="a stress_set.py variant of the target (remeshed, coarse, ...)")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                    help="override an Options field of the preset (a number, or 0/1 for a flag); repeatable")
    ap.add_argument("--tag", default="", help="write to OUT/landmark_loop_TAG (another setting, kept apart)")
    a = ap.parse_args()
    overrides = option_overrides(a.set)
    root = data_dir() / a.data
    out = Path(a.out) / ("landmark_loop" + "".join(f"_{x}" for x in (a.tag, a.variant) if x))
    out.mkdir(parents=True, exist_ok=True)
    pairs = read_pairs(a.pairs)
    tasks = [{"root": str(root), "source": s, "target": t, "steps": a.steps, "preset": a.preset,
              "stop_at": a.stop_at, "variant": a.variant, "set": overrides} for s, t in pairs
             if not (out / f"{s}_to_{t}.json").exists()]
    if a.variant:
        from stress_set import variant_folder

        for t in tasks:
            t["folder"] = str(variant_folder(Path(a.out) / "stress", root / "meshes", t["source"], t["target"], a.variant))
    with ProcessPoolExecutor(a.jobs) as pool:
        for fut in as_completed([pool.submit(run_pair, t) for t in tasks]):
            r = fut.result()
            write_json(out / f"{r['source']}_to_{r['target']}.json", r)
            print(r["source"], r["target"], [s["within_0.05"] for s in r["steps"]], file=sys.stderr)
    results = [json.loads((out / f"{s}_to_{t}.json").read_text()) for s, t in pairs if (out / f"{s}_to_{t}.json").exists()]
    write_json(out / "summary.json", {"machine": machine(), "preset": a.preset, "steps": a.steps, "stop_at": a.stop_at,
                                      "variant": a.variant, "set": overrides, "pairs": results})
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.5, 3.8), dpi=110)
    ax = fig.add_subplot()
    classes = sorted({r["source"].rstrip("0123456789") for r in results})
    per_class = len(results) > 10  # many pairs: one colour and one legend entry per class
    labelled = set()
    for r in results:
        c = r["source"].rstrip("0123456789")
        label = (None if c in labelled else c) if per_class else f"{r['source']} -> {r['target']}"
        labelled.add(c)
        ax.plot([s["landmarks"] for s in r["steps"]], [s["within_0.05"] for s in r["steps"]], marker="o",
                ms=2 if per_class else 3, lw=0.8 if per_class else 1.5, label=label,
                color=f"C{classes.index(c) % 10}" if per_class else None)
    ax.axhline(95, color="grey", lw=0.8, ls=":")
    ax.set_xlabel("landmarks added where the map was worst")
    ax.set_ylabel("% within 0.05")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "landmark_loop.png")


if __name__ == "__main__":
    main()
