"""Two different people: the automatic path across datasets, scored at the shared landmarks.

TOSCA's david and SCAPE's human are two people, meshed differently (52,565
and 12,500 vertices), and their ``.pid`` files place the same 36 named
points (``../shared/data/README.md``).  No dense truth exists between them,
but the landmarks say whether a map is right, mirrored (left and right
swapped: ``.sym.info``), or wrong (turned end for end, front to back):
this is the closest the development data comes to the held-out
cross-person pairs, where the automatic start fails most.

Each pair is matched as ``icskm match SRC TGT`` does it (``default``, the
automatic start, adaptive effort), and each of the 36 source landmarks'
image is compared with the target's landmark of the same name (geodesic
distance / sqrt(target area)); the mirror reading swaps the names first.
A map is *right* when the median landmark error is below ``RIGHT`` (0.1),
*mirrored* when only the mirrored reading is, else *wrong*; the map's
confidence and the flag (below LOW) are stored beside it.  Rows go to
``OUT/cross_person/rows.jsonl`` as they finish (a re-run skips rows done).

With ``--landmarks K`` each pair is matched from K of the 36 named points
instead (a seeded draw per pair, the studio's use: ``icskm match --landmarks``),
and scored at the other 36 - K only; ``--pyfm`` adds pyFM's ZoomOut from the
same landmarks (``bench.pyfm_zoomout``).  Rows go to
``OUT/cross_person_lm<K>/``.

Usage: python benchmarks/cross_person.py OUT_DIR [--pairs N] [--preset default] [--jobs 2] [--landmarks K [--pyfm]]
       [--set FIELD=VALUE ... --tag NAME]  (an option of the preset changed in every ICSKM run, its rows kept apart)
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, kept_kind, machine, map_residual, option_overrides, run_resumable, write_json  # noqa: E402

#: a map is right when the median error at the 36 landmarks is below this (sqrt(area) units; the landmarks
#: are placed by hand on two people, so even the truth is not 0)
RIGHT = 0.1
DAVID = ("david0", "david1", "david6", "david10", "david11", "david12", "david13")


def shape_path(name: str) -> Path:
    root = data_dir()
    return root / ("scape" if name.startswith("mesh") else "tosca") / "meshes" / f"{name}.off"


def landmarks_of(name: str) -> tuple:
    """``(pid, mirror)``: the 36 landmark vertices and, per landmark, the index of its mirror image."""
    import numpy as np

    from icskm_core.io import read_pid

    root = data_dir()
    folder, scheme = (root / "scape" / "landmarks", "scape") if name.startswith("mesh") else (root / "tosca" / "landmarks", "david")
    pid = read_pid(folder / f"{scheme}.pid")
    mirror = np.arange(len(pid))
    for line in (folder / f"{scheme}.sym.info").read_text().split("\n\n")[0].splitlines():
        ij = line.split()
        if len(ij) == 2:
            i, j = int(ij[0]), int(ij[1])
            mirror[i], mirror[j] = j, i
    return pid, mirror


def landmark_fields(Y, landmarks):
    """``(n_y, p)``: geodesic distance from every target vertex to each target landmark / sqrt(target area); row
    ``p2p[px]`` of it holds, for each source landmark's image, its distance to every target landmark."""
    import numpy as np

    from icskm_core.geodesic import DistanceSolver

    solver = DistanceSolver(Y.V, Y.F)
    return np.stack([solver.from_vertex(int(j)) for j in landmarks], 1) / np.sqrt(Y.area)


def pairs_drawn(n: int, seed: int = 19) -> list[tuple[str, str]]:
    """``n`` seeded pairs, half david -> a SCAPE pose and half the other way."""
    import numpy as np

    rng = np.random.default_rng(seed)
    out: list[tuple[str, str]] = []
    while len(out) < n:
        d, m = str(rng.choice(DAVID)), f"mesh{int(rng.integers(30)):03d}"
        pair = (d, m) if len(out) % 2 == 0 else (m, d)
        if pair not in out:
            out.append(pair)
    return out


def given_landmarks(task: dict, n: int = 36):
    """The indices (into the 36 named points) a landmark task is matched from: ``landmark_counts.py``'s seeded
    draw for the pair, sorted."""
    import numpy as np
    from landmark_counts import _landmarks

    return np.sort(_landmarks(n, f"{task['source']}_to_{task['target']}", most=task.get("landmarks", 0)))


def run_one(task: dict) -> dict:
    import time
    from dataclasses import replace

    import numpy as np
    from threadpoolctl import threadpool_limits

    from icskm_core import PRESETS, read_mesh
    from icskm_core.bench import pyfm_zoomout
    from icskm_core.pipeline import FIT_KIND, ZOOMOUT_KIND, match
    from landmark_counts import _Candidates

    with threadpool_limits(1):
        X, Y = read_mesh(shape_path(task["source"])), read_mesh(shape_path(task["target"]))
        px, _ = landmarks_of(task["source"])
        py, mirror = landmarks_of(task["target"])
        given = given_landmarks(task, len(px))
        pairs = np.stack([px[given], py[given]], 1) if len(given) else None
        t = time.perf_counter()
        r = None
        seen = _Candidates()
        if task.get("method", "icskm") == "pyfm-zoomout":
            p2p = pyfm_zoomout(X, Y, pairs)
        else:
            o = replace(PRESETS[task["preset"]], **task.get("overrides", {}))
            r = match(X, Y, o, landmarks=pairs, init="landmarks" if len(given) else "auto", parallel=False,
                      progress=seen)
            p2p = r.p2p_xy
        seconds = time.perf_counter() - t
        fields = landmark_fields(Y, py)  # (n_y, 36)

        def landmark_errors(p2p):  # (36, 36): from the image of source landmark i to target landmark j
            return fields[np.asarray(p2p)[px]]

        D = landmark_errors(p2p)
        residual = None if r is None else map_residual(X, Y, r.p2p_xy, r.p2p_yx)  # beside the confidence
    scored = np.setdiff1d(np.arange(len(px)), given)  # the landmarks given are not scored
    extra = {}
    if r is not None and seen.zoomout is not None:
        # a landmark start's candidates (the run kept, ZoomOut from its map, the descriptor map) scored at the landmarks, with the
        # engine's cues: the keep rule can be replayed (landmark_counts.zoomout_rules)
        cues = ("confidence", "orientation", "descriptor_distance", "landmark_misfit")
        # the run is the one ZoomOut began at (with two starts, the run the ranking kept)
        cands = {c["kind"]: {q: c.get(q) for q in cues} for c in r.init_info["restarts"]
                 if c["kind"] != "run" or c["run"] == seen.zoomout_from}
        kept = kept_kind(r.init_info)
        extra = {"candidates": {}, "kept": "zoomout" if kept == ZOOMOUT_KIND else "fit" if kept == FIT_KIND else "run"}
        fit = () if seen.fit is None else (("fit", FIT_KIND, seen.fit),)  # Options.landmark_fit: the descriptor map
        for name, kind, p in (("run", "run", seen.run_map()), ("zoomout", ZOOMOUT_KIND, seen.zoomout), *fit):
            e = np.diag(landmark_errors(p))[scored]
            extra["candidates"][name] = {"median": float(np.median(e)), "within_0.05": float(100 * np.mean(e < 0.05)),
                                         "within_0.1": float(100 * np.mean(e < 0.1)), **cands.get(kind, {})}
    straight = np.diag(D)[scored]
    mirrored = D[scored, mirror[scored]]
    med, med_m = float(np.median(straight)), float(np.median(mirrored))
    verdict = "right" if med < RIGHT else "mirrored" if med_m < RIGHT else "wrong"
    c = r.confidence if r is not None else None
    return {**task, "given": given.tolist(), "scored": scored.tolist(), "errors": straight.tolist(),
            "errors_mirrored": mirrored.tolist(), "median": med, "median_mirrored": med_m, "verdict": verdict,
            "within_0.05": float(100 * np.mean(straight < 0.05)), "within_0.1": float(100 * np.mean(straight < 0.1)),
            "confidence": c.value if c else None, "flagged": bool(c.low) if c else None,
            "confidence_parts": c.parts if c else None, "pullback_residual": residual,
            "init": {k: r.init_info.get(k) for k in ("alternative_kinds", "restarts", "kept_run")} if r else None,
            "timings": r.timings if r else None, "seconds": seconds, **extra}


def row_key(t: dict) -> str:
    return json.dumps([t["source"], t["target"], t["preset"], t.get("landmarks", 0), t.get("method", "icskm")])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--pairs", type=int, default=16)
    ap.add_argument("--preset", default="default")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--landmarks", type=int, default=0, help="match from K of the 36 named points, score the others")
    ap.add_argument("--pyfm", action="store_true", help="with --landmarks: pyFM's ZoomOut from the same landmarks too")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                    help="override an option of the preset in every ICSKM run (with --tag: its rows kept apart)")
    ap.add_argument("--tag", default="", help="write to OUT/cross_person[_lmK]_TAG")
    a = ap.parse_args()
    overrides = option_overrides(a.set)
    methods = ["icskm"] + (["pyfm-zoomout"] if a.pyfm and a.landmarks else [])
    tasks = [{"source": s, "target": t, "preset": a.preset if m == "icskm" else "-", "landmarks": a.landmarks,
              "method": m, **({"overrides": overrides} if overrides and m == "icskm" else {})}
             for s, t in pairs_drawn(a.pairs) for m in methods]
    out = Path(a.out) / ("cross_person" + (f"_lm{a.landmarks}" if a.landmarks else "") + (f"_{a.tag}" if a.tag else ""))
    out.mkdir(parents=True, exist_ok=True)
    rows_file = out / "rows.jsonl"
    done = run_resumable(run_one, tasks, a.jobs, rows_file, row_key,
                         lambda r: f"{r['source']}->{r['target']} {r.get('method', 'icskm')}: median {r['median']:.3f} "
                                   f"(mirrored {r['median_mirrored']:.3f}) {r['verdict']}, "
                                   + (f"confidence {r['confidence']:.2f}{' FLAGGED' if r['flagged'] else ''}"
                                      if r["confidence"] is not None else "no confidence") + f" ({r['seconds']:.0f}s)")
    rows = [r for r in done.values() if r["preset"] in (a.preset, "-")]
    write_json(out / f"summary_{a.preset}.json", {"machine": machine(), "preset": a.preset, "right_below": RIGHT,
                                                   "rows": rows})


if __name__ == "__main__":
    main()
