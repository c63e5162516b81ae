"""Issue 2's speed figures: david0 -> david12 (52,565 vertices), k = 200, 45 iterations.

Prints and writes ``OUT/speed_david.json``:
- the whole ``icskm match`` command, cold cache and with cached eigenpairs
  (wall time and peak memory of the process tree), with ``--preset
  accurate`` (cached), and from 5 landmarks (cached; the first 5 of
  ``landmark_counts.py``'s draw for the pair: the runs and the ZoomOut
  candidate);
- eigen-decomposition of david0: ours against a plain
  ``scipy.sparse.linalg.eigsh(L, 200, M, sigma=...)`` in the same run.

Usage: python benchmarks/speed_david.py [OUT_DIR]
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, machine, timed_command, write_json  # noqa: E402


def main() -> None:
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "bench-out")
    out.mkdir(parents=True, exist_ok=True)
    d = data_dir() / "tosca" / "meshes"
    res = {"machine": machine()}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, ICSKM_CACHE_DIR=cache)
        cmd = [sys.executable, "-m", "icskm_core.cli", "match", str(d / "david0.off"), str(d / "david12.off"),
               "-o", str(out / "david0_david12.map"), "--report", str(out / "david0_david12.report.json"), "-q"]
        from landmark_counts import _landmarks

        lm = _landmarks(52565, "david0_to_david12")[:5]
        lm_file = Path(cache) / "landmarks.txt"
        lm_file.write_text("".join(f"{v} {v}\n" for v in lm))
        for label, extra in (("cold", []), ("cached", []), ("cached_accurate", ["--preset", "accurate"]),
                             ("cached_landmarks", ["--landmarks", str(lm_file)])):
            r = timed_command(cmd + extra, env)
            if r["returncode"] != 0:
                raise SystemExit("\n".join(r["stderr_tail"]))
            import json

            rep = json.loads((out / "david0_david12.report.json").read_text())
            res[label] = {"wall_s": r["wall_s"], "peak_rss_gb": r["peak_rss_gb"], "phases_s": rep["timings"]}
            print(f"icskm match david0 david12 ({label}): {r['wall_s']:.1f} s wall, peak {r['peak_rss_gb']:.2f} GB; "
                  + ", ".join(f"{k} {v:.1f}" for k, v in rep["timings"].items()))

    import numpy as np
    import scipy.sparse.linalg as sla

    from icskm_core import read_mesh
    from icskm_core.spectrum import eigenpairs, laplacian

    m = read_mesh(d / "david0.off")
    L, M = laplacian(m.V / np.sqrt(m.area), m.F)
    t = time.perf_counter()
    ev_ours, _ = eigenpairs(L, M, 200)
    t_ours = time.perf_counter() - t
    t = time.perf_counter()
    ev_plain, _ = sla.eigsh(L, k=200, M=M, sigma=-1e-3, which="LM")
    t_plain = time.perf_counter() - t
    agree = float(np.max(np.abs(np.sort(ev_plain) - ev_ours) / np.maximum(np.sort(ev_plain), 1)))
    res["eigen_david0_k200"] = {"ours_s": t_ours, "plain_eigsh_s": t_plain, "speedup": t_plain / t_ours, "max_rel_eigenvalue_diff": agree}
    print(f"eigenpairs k=200 of david0: ours {t_ours:.1f} s, plain eigsh {t_plain:.1f} s ({t_plain / t_ours:.2f}x); "
          f"eigenvalues agree to {agree:.1e}")
    write_json(out / "speed_david.json", res)


if __name__ == "__main__":
    main()
