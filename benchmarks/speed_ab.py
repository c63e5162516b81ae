"""Issue 15's speed bar as a ratio: the same command at two (or more) revisions, timed in turn on one machine.

The bar (``icskm match david0 david12``, eigenpairs cached, ``default``: no slower than 11.8 s) was set
with the code at ``03d4dc4`` on another machine, and a shared VM's speed drifts by a third within minutes
(BENCHMARKS.md, david section).  So each revision is checked out in a temporary git worktree, run with
this environment's Python, and the revisions' cached commands alternate ``--reps`` times: the medians
and their ratio to the first revision are comparable where the seconds are not.  Each revision's eigen
cache is warmed first by one untimed run (a recipe version is part of the cache key), in a cache folder
of its own.  Also reported: whether the revisions' maps are the same, vertex for vertex.

Usage: python benchmarks/speed_ab.py OUT_DIR [--revs 03d4dc4,HEAD] [--reps 4]
Writes ``OUT/speed_ab.json``.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, data_dir, machine, timed_command, write_json  # noqa: E402


def _cpu_children() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("--revs", default="03d4dc4,HEAD")
    ap.add_argument("--reps", type=int, default=4)
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    d = data_dir() / "tosca" / "meshes"
    revs = [r.strip() for r in a.revs.split(",") if r.strip()]
    shas = [subprocess.run(["git", "-C", str(ROOT), "rev-parse", r], capture_output=True, text=True,
                           check=True).stdout.strip() for r in revs]
    runs: dict[str, list] = {r: [] for r in revs}
    with tempfile.TemporaryDirectory() as tmp:
        trees = {}
        try:
            for r, sha in zip(revs, shas):
                trees[r] = Path(tmp) / f"tree-{sha[:10]}"
                subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-f", str(trees[r]), sha],
                               capture_output=True, check=True)

            def env(r):
                return dict(os.environ, PYTHONPATH=str(trees[r]), ICSKM_CACHE_DIR=str(Path(tmp) / f"cache-{r}"))

            for r in revs:  # `python -m` puts the working folder first on the path: run in the revision's own
                where = subprocess.run([sys.executable, "-c", "import icskm_core; print(icskm_core.__file__)"],
                                       env=env(r), cwd=trees[r], capture_output=True, text=True, check=True).stdout
                if not Path(where.strip()).resolve().is_relative_to(trees[r].resolve()):
                    raise SystemExit(f"{r}: icskm_core is imported from {where.strip()}, not from its worktree")

            def command(r):
                argv = [sys.executable, "-m", "icskm_core.cli", "match", str(d / "david0.off"), str(d / "david12.off"),
                        "-o", str(Path(tmp) / f"{r}.map"), "-q"]
                cpu = _cpu_children()
                res = timed_command(argv, env=env(r), cwd=trees[r])
                if res["returncode"] != 0:
                    raise SystemExit(f"{r}: icskm match failed:\n" + "\n".join(res["stderr_tail"]))
                return {"wall_s": round(res["wall_s"], 2), "cpu_s": round(_cpu_children() - cpu, 2),
                        "peak_rss_gb": round(res["peak_rss_gb"], 2)}

            for r in revs:  # warm each revision's cache (not timed)
                print(f"{r}: warming the eigen cache", file=sys.stderr, flush=True)
                command(r)
            for i in range(a.reps):
                for r in revs:
                    runs[r].append(command(r))
                    print(f"round {i + 1}: {r} {runs[r][-1]['wall_s']:.1f} s wall, {runs[r][-1]['cpu_s']:.1f} s CPU",
                          file=sys.stderr, flush=True)
            maps = {r: (Path(tmp) / f"{r}.map").read_bytes() for r in revs}
            same = {r: maps[r] == maps[revs[0]] for r in revs}
        finally:
            for t in trees.values():
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(t)], capture_output=True)
    first = statistics.median(x["wall_s"] for x in runs[revs[0]])
    res = {"machine": machine(), "command": "icskm match david0 david12 -o MAP -q (eigenpairs cached)",
           "reps": a.reps, "revisions": []}
    for r, sha in zip(revs, shas):
        wall = round(statistics.median(x["wall_s"] for x in runs[r]), 2)
        cpu = round(statistics.median(x["cpu_s"] for x in runs[r]), 2)
        res["revisions"].append({"rev": r, "sha": sha, "median_wall_s": wall, "median_cpu_s": cpu,
                                 "ratio_to_first": round(wall / first, 3), "same_map_as_first": same[r], "runs": runs[r]})
        print(f"{r} ({sha[:8]}): median {wall:.1f} s wall ({cpu:.1f} s CPU), x{wall / first:.2f} of {revs[0]}"
              f"{'' if same[r] else ', another map'}")
    write_json(out / "speed_ab.json", res)


if __name__ == "__main__":
    main()
