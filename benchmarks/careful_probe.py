"""Where does the automatic init's careful probe of a mirror image act, and is it right when it does?

Step 6 of :func:`icskm_core.init.automatic_start` probes the best-fitting
mirror-image finalist again, carefully (every target vertex searched, the
orientation filter on), and makes it the first runner-up start when it keeps
orientation, moves away from the chosen start and keeps the multiscale
descriptors better than the chosen start probed alike.  For every pair of the
sets, this script runs the init as ``icskm match`` runs it (``default``'s
spectra, probes and descriptors) and records what step 6 did: probed or not,
the careful probe's orientation and distance from the chosen start, the two
descriptor distances, whether it became a runner-up start, the init's
seconds; and, against the truth (1024 protocol samples, % within 0.05; the
engine never sees it), the dense maps of the chosen start and of the careful
start (scored only where the careful probe kept orientation away from the
chosen start).  No run of the iterations: where step 6 adds nothing, the starts, the
seeds and therefore the runs are those of the code without it.

Rows: ``OUT/careful/rows.jsonl`` (a re-run skips pairs done); summary:
``OUT/careful/summary.json``.

Usage: python benchmarks/careful_probe.py OUT_DIR [--jobs 2] [--sets tosca,scape,scape-extra,stress]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine, read_rows, run_rows, write_json  # noqa: E402
from confidence_calibration import tasks_for  # noqa: E402


def run_one(task: dict) -> dict:
    import numpy as np
    from threadpoolctl import threadpool_limits

    from icskm_core import PRESETS, read_mesh
    from icskm_core.descriptors import compare_rows, wks
    from icskm_core.evaluate import ProtocolSamples, geodesic_errors, summarise
    from icskm_core.geodesic import DistanceSolver
    from icskm_core.init import automatic_start
    from icskm_core.io import read_map
    from icskm_core.orientation import OrientationProbe
    from icskm_core.spectrum import compute_spectra

    with threadpool_limits(1):
        X, Y = read_mesh(task["source"]), read_mesh(task["target"])
        o = PRESETS["default"]
        sx, sy = compute_spectra([X, Y], o.k, parallel=False)
        t = time.perf_counter()
        # as the pipeline builds them: one orientation probe, the WKS of both shapes at its comparison rows
        probe = OrientationProbe(X, seed=o.seed)
        D = (wks(sx.evals, sx.evecs), wks(sy.evals, sy.evecs), compare_rows(X.n_vertices, o.seed))
        start, info = automatic_start(X, Y, sx, sy, seed=o.seed, probe=probe, descriptors=lambda: D)
        seconds = time.perf_counter() - t
        careful = [a for a in start.alternatives if a.kind == "mirror, careful"]
        row = {**{k: task[k] for k in ("set", "key", "class")}, "careful": info.get("careful_mirror"),
               "runner_up": bool(careful), "init_seconds": round(seconds, 2), "chosen_kind": start.kind,
               "chosen_within_0.05": None, "careful_within_0.05": None}
        if "descriptors" not in (info.get("careful_mirror") or {}):
            return row  # the careful probe stayed a mirror image (or near the chosen start): nothing to score
        truth = np.arange(X.n_vertices) if task["truth"] is None else read_map(task["truth"], X.n_vertices, Y.n_vertices)
        pts = ProtocolSamples.for_mesh(X).points
        solver = DistanceSolver(Y.V, Y.F)

        def right(s) -> float:
            return round(summarise(geodesic_errors(Y, s.dense(sx, sy), truth[pts], pts, solver=solver))["within_0.05"], 1)

        row["chosen_within_0.05"] = right(start)
        if careful:
            row["careful_within_0.05"] = right(careful[0])
        return row


def summarise_rows(rows: list[dict]) -> dict:
    per: dict = {}
    for r in rows:
        s = per.setdefault(r["set"], {"pairs": 0, "probed": 0, "kept_orientation": 0, "runner_up": 0,
                                      "init_seconds": 0.0, "acted": []})
        c = r["careful"] or {}
        s["pairs"] += 1
        s["probed"] += bool(c.get("probed"))
        s["kept_orientation"] += "descriptors" in c
        s["runner_up"] += r["runner_up"]
        s["init_seconds"] += r["init_seconds"]
        if "descriptors" in c:
            s["acted"].append({"key": r["key"], "runner_up": r["runner_up"], "descriptors": c["descriptors"],
                               "chosen_within_0.05": r["chosen_within_0.05"],
                               "careful_within_0.05": r["careful_within_0.05"]})
    for s in per.values():
        s["init_seconds"] /= s["pairs"]
    return per


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--sets", default="tosca,scape,scape-extra,stress")
    a = ap.parse_args()
    d = a.out / "careful"
    d.mkdir(parents=True, exist_ok=True)
    tasks = [t for t in tasks_for(a.sets.split(","), a.out, "default") if not t["key"].endswith("_moved")]
    key = lambda r: (r["set"], r["key"])  # noqa: E731
    done = read_rows(d / "rows.jsonl", key)
    todo = [t for t in tasks if key(t) not in done]
    print(f"{len(tasks)} pairs, {len(todo)} to run", file=sys.stderr)
    run_rows(run_one, todo, a.jobs, d / "rows.jsonl", done, key,
             lambda r: f"{r['key']}: {r['careful']}, runner-up {r['runner_up']}, chosen {r['chosen_within_0.05']}"
                       f", careful {r['careful_within_0.05']}")
    rows = [done[key(t)] for t in tasks if key(t) in done]
    write_json(d / "summary.json", {"machine": machine(), "sets": summarise_rows(rows), "rows": len(rows)})


if __name__ == "__main__":
    main()
