"""Shared helpers of the benchmark scripts (not part of the library)."""

from __future__ import annotations

import json
import os
import platform
import resource
import subprocess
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


def timed_command(argv: list[str], env=None) -> dict:
    """Run a command under /usr/bin/time -v: wall seconds and peak memory of the process."""
    out = subprocess.run(["/usr/bin/time", "-v", *argv], capture_output=True, text=True, env=env)
    info = {"returncode": out.returncode, "stderr_tail": out.stderr.strip().splitlines()[-30:]}
    for line in out.stderr.splitlines():
        line = line.strip()
        if line.startswith("Elapsed (wall clock) time"):
            t = line.rsplit(" ", 1)[1].split(":")
            info["wall_s"] = sum(float(x) * 60 ** i for i, x in enumerate(reversed(t)))
        elif line.startswith("Maximum resident set size"):
            info["peak_rss_gb"] = int(line.rsplit(" ", 1)[1]) / 2**20
    return info


def write_json(path, obj) -> None:
    from icskm_core.io import atomic_write_text

    atomic_write_text(path, json.dumps(obj, indent=1) + "\n")
