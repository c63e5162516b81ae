"""Killing a process mid-write leaves the old file or the new one, never a half-written one."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from icskm_core.io import read_map
from icskm_core.mesh import write_off
from icskm_core.shapes import icosphere

WRITER = """
import sys, numpy as np
from icskm_core.io import write_map
path, n = sys.argv[1], int(sys.argv[2])
a, b = np.arange(n), np.arange(n)[::-1].copy()
print("ready", flush=True)
i = 0
while True:
    write_map(path, a if i % 2 == 0 else b)
    i += 1
"""


@pytest.mark.parametrize("delay", [0.05, 0.3, 0.7, 1.1, 1.6])
def test_kill_during_map_writes(tmp_path, delay):
    n = 400_000  # a few MB per write: kills land mid-write often
    path = tmp_path / "map.txt"
    from icskm_core.io import write_map

    write_map(path, np.zeros(n, np.int64))  # the old file: after the kill, it or a whole new one is there
    p = subprocess.Popen([sys.executable, "-c", WRITER, str(path), str(n)], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    time.sleep(delay)
    p.send_signal(signal.SIGKILL)
    p.wait()
    m = read_map(path, n, n)  # complete and valid, or this raises
    whole = [np.zeros(n), np.arange(n), np.arange(n)[::-1]]
    assert any(np.array_equal(m, w) for w in whole)
    # a killed writer may leave its temporary file beside, never under the map's name
    others = {f.name for f in tmp_path.iterdir()} - {"map.txt"}
    assert all(name.startswith(".map.txt.") and name.endswith(".tmp") for name in others), others


def test_kill_a_running_match(tmp_path):
    V, F = icosphere(4)
    write_off(tmp_path / "a.off", V * (1 + 0.2 * V[:, :1] ** 2), F)
    out, rep = tmp_path / "m.txt", tmp_path / "r.json"
    env = dict(os.environ, ICSKM_CACHE_DIR=str(tmp_path / "cache"))
    for delay in (0.5, 2.0, 4.0):
        p = subprocess.Popen([sys.executable, "-m", "icskm_core.cli", "match", str(tmp_path / "a.off"), str(tmp_path / "a.off"),
                              "-o", str(out), "--report", str(rep), "--k", "60", "--iters", "200", "-q"], env=env)
        time.sleep(delay)
        p.kill()
        p.wait()
        if out.exists():
            assert read_map(out, len(V), len(V)).shape == (len(V),)
        # the cache holds only complete, checksummed entries: a new run uses or recomputes them
        from icskm_core.cache import _checksum

        for f in (tmp_path / "cache").glob("*.npz"):
            with np.load(f) as z:
                checked = (z["D"],) if f.name.startswith("fields-") else (z["evals"], z["evecs"], z["mass"])
                assert str(z["checksum"]) == _checksum(*checked)
    r = subprocess.run([sys.executable, "-m", "icskm_core.cli", "match", str(tmp_path / "a.off"), str(tmp_path / "a.off"),
                        "-o", str(out), "--k", "60", "--iters", "3", "-q"], env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert read_map(out, len(V), len(V)).shape == (len(V),)
