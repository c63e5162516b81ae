"""Shared helpers of the benchmark scripts (not part of the library)."""

from __future__ import annotations

import json
import os
import platform
import resource
import subprocess
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def data_dir() -> Path:
    d = Path(os.environ.get("ICSKM_DATA", ROOT.parent / "shared" / "data"))
    if not (d / "tosca" / "meshes").is_dir():
        raise SystemExit(f"benchmark data not found at {d}: set ICSKM_DATA to a copy of the TOSCA/SCAPE layout")
    return d


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    return f"{os.cpu_count()} cores, {cpu}, {mem:.0f} GB RAM"


def peak_rss_gb(children: bool = False) -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN if children else resource.RUSAGE_SELF)
    return r.ru_maxrss / 2**20  # kB on Linux


def timed_command(argv: list[str], env=None, cwd=None) -> dict:
    """Run a command: wall seconds and peak memory of its whole process tree.

    Memory is sampled every 20 ms (psutil) as the sum of the resident sets of
    the process and all its descendants, so worker processes (the parallel
    eigen-solves) count together, not as the largest of them.
    """
    import psutil

    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=cwd)
    root = psutil.Process(proc.pid)
    peak = 0
    stop = threading.Event()

    def sample():
        nonlocal peak
        while not stop.is_set():
            try:
                procs = [root] + root.children(recursive=True)
                rss = 0
                for p in procs:
                    try:
                        rss += p.memory_info().rss
                    except psutil.Error:
                        pass
                peak = max(peak, rss)
            except psutil.Error:
                pass
            stop.wait(0.02)

    th = threading.Thread(target=sample, daemon=True)
    th.start()
    out, err = proc.communicate()
    wall = time.perf_counter() - t0
    stop.set()
    th.join()
    return {"returncode": proc.returncode, "stderr_tail": err.strip().splitlines()[-30:], "wall_s": wall,
            "peak_rss_gb": peak / 2**30}


def write_json(path, obj) -> None:
    from icskm_core.io import atomic_write_text

    atomic_write_text(path, json.dumps(obj, indent=1) + "\n")


def option_overrides(settings: list[str]) -> dict:
    """``--set FIELD=VALUE`` arguments as a dict of Options fields: each value an int, else a float, else the text."""
    def value(text: str):
        for kind in (int, float):
            try:
                return kind(text)
            except ValueError:
                pass
        return text

    return {f: value(v) for f, v in (x.split("=", 1) for x in settings)}


def read_pairs(path) -> list[list[str]]:
    """The ``[source, target]`` pairs of a pairs file (``SRC TGT`` per line; blank lines and ``#`` lines skipped)."""
    return [ln.split()[:2] for ln in Path(path).read_text().splitlines() if ln.strip() and not ln.startswith("#")]


def read_rows(path, key) -> dict:
    """The rows a benchmark stored one JSON per line in ``path`` (a resumable run), by ``key(row)``."""
    path = Path(path)
    if not path.exists():
        return {}
    return {key(r): r for r in (json.loads(ln) for ln in path.read_text().splitlines() if ln.strip())}


def run_rows(fn, todo: list, jobs: int, rows_file, done: dict, key, line) -> None:
    """Run ``fn`` on every task of ``todo`` in ``jobs`` processes; each row is appended to ``rows_file`` as it
    finishes (so a re-run resumes), stored in ``done`` by ``key(row)`` and reported on stderr as ``line(row)``."""
    import sys
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(jobs) as pool, open(rows_file, "a") as f:
        for i, fut in enumerate(as_completed([pool.submit(fn, t) for t in todo]), 1):
            r = fut.result()
            done[key(r)] = r
            f.write(json.dumps(r) + "\n")
            f.flush()
            print(f"[{i}/{len(todo)}] {line(r)}", file=sys.stderr)


def run_resumable(fn, tasks: list, jobs: int, rows_file, key, line) -> dict:
    """:func:`run_rows` on the tasks whose rows ``rows_file`` does not hold yet; returns every row, by ``key``."""
    import sys

    done = read_rows(rows_file, key)
    todo = [t for t in tasks if key(t) not in done]
    print(f"{len(tasks)} tasks, {len(todo)} to do", file=sys.stderr)
    run_rows(fn, todo, jobs, rows_file, done, key, line)
    return done


def per_pair_lines(one_pair) -> None:
    """``script.py DATA SRC:TGT [SRC:TGT ...]``: ``one_pair(meshes folder, src, tgt)`` for each pair, one thread,
    a JSON line each on stdout (the exploration scripts' command line)."""
    import sys

    from threadpoolctl import threadpool_limits

    root = data_dir() / sys.argv[1] / "meshes"
    with threadpool_limits(1):
        for pair in sys.argv[2:]:
            print(json.dumps(one_pair(root, *pair.split(":"))), flush=True)


def load_json(p: Path):
    """A benchmark's JSON output, or None when it was not run."""
    p = Path(p)
    return json.loads(p.read_text()) if p.exists() else None


def replace_block(begin: str, end: str, block: str, what: str) -> None:
    """Put ``block`` (which starts with ``begin`` and ends with ``end``) into BENCHMARKS.md in place of the
    one there, or at its end; atomic."""
    from icskm_core.io import atomic_write_text

    path = ROOT / "BENCHMARKS.md"
    text = path.read_text() if path.exists() else "# Benchmarks\n"
    if begin in text and end in text:
        head, rest = text.split(begin, 1)
        text = head + block + rest.split(end, 1)[1]
    else:
        text = text.rstrip("\n") + "\n\n" + block + "\n"
    atomic_write_text(path, text)
    print(f"wrote the {what} block of {path}")


def kept_kind(init_info: dict) -> str:
    """The kind of the candidate a match kept (``"run"``, ZoomOut's, the map given's, ...), from its
    ``init_info``: the scored candidate whose run number is ``kept_run`` (a run when nothing says otherwise)."""
    kept = init_info.get("kept_run")
    return next((c["kind"] for c in init_info.get("restarts", []) if c.get("run") == kept), "run")


def map_residual(X, Y, p2p_xy, p2p_yx) -> float:
    """The pullback residual a benchmark row stores beside a map's confidence (``refine.pullback_residual`` on
    the pair's first 50 eigenpairs, the same in every script so that their rows compare)."""
    from icskm_core.refine import pullback_residual
    from icskm_core.spectrum import compute_spectra

    sx, sy = compute_spectra([X, Y], 50, parallel=False)
    return pullback_residual(sx.evecs, sy.evecs, sx.mass, sy.mass, p2p_xy, p2p_yx)
