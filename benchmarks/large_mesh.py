"""Issue 6's large-mesh figure: a 200k-vertex mesh through ``icskm match`` with k = 100.

The mesh is david0 subdivided once (loop subdivision keeps the original
vertices first), matched to itself re-posed (david12, subdivided the same
way), so the ground truth is the identity.  Written to a temporary folder,
never into the project.  Prints wall time and peak memory of the command.

Usage: python benchmarks/large_mesh.py [OUT_DIR]
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, machine, timed_command, write_json  # noqa: E402


def main() -> None:
    import igl
    import numpy as np

    from icskm_core import read_mesh
    from icskm_core.mesh import write_off

    out = Path(sys.argv[1] if len(sys.argv) > 1 else "bench-out")
    out.mkdir(parents=True, exist_ok=True)
    d = data_dir() / "tosca" / "meshes"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name in ("david0", "david12"):
            m = read_mesh(d / f"{name}.off")
            V, F = igl.upsample(np.asarray(m.V), np.asarray(m.F))
            write_off(tmp / f"{name}_x4.off", V, F)
        n = len(V)
        env = dict(os.environ, ICSKM_CACHE_DIR=str(tmp / "cache"))
        r = timed_command([sys.executable, "-m", "icskm_core.cli", "match", str(tmp / "david0_x4.off"), str(tmp / "david12_x4.off"),
                           "-o", str(tmp / "map.txt"), "--k", "100", "--report", str(tmp / "rep.json"), "-q"], env)
        if r["returncode"] != 0:
            raise SystemExit("\n".join(r["stderr_tail"]))
        rep = json.loads((tmp / "rep.json").read_text())
        p2p = np.loadtxt(tmp / "map.txt", dtype=np.int64)
        from icskm_core.evaluate import ProtocolSamples, geodesic_errors, summarise

        X, Y = read_mesh(tmp / "david0_x4.off"), read_mesh(tmp / "david12_x4.off")
        pts = ProtocolSamples.for_mesh(X).points
        acc = summarise(geodesic_errors(Y, p2p, pts, pts))
    res = {"machine": machine(), "vertices": n, "k": 100, "wall_s": r["wall_s"], "peak_rss_gb": r["peak_rss_gb"],
           "phases_s": rep["timings"], "accuracy": acc}
    print(f"{n} vertices, k=100: {r['wall_s']:.0f} s wall, peak memory {r['peak_rss_gb']:.2f} GB; "
          + ", ".join(f"{k} {v:.0f}s" for k, v in rep["timings"].items())
          + f"; {acc['within_0.05']:.1f} % within 0.05")
    write_json(out / "large_mesh.json", res)


if __name__ == "__main__":
    main()
