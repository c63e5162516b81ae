"""The paper's Table I: vertex count against seconds for k = 50, 100, 200,
split into eigen-decomposition (both shapes, cold) and refinement (init +
45 iterations + the dense maps).  One pair per TOSCA class.

Usage: python benchmarks/timing_table.py [OUT_DIR]
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, machine, write_json  # noqa: E402

PAIRS = [("wolf0", "wolf1"), ("horse0", "horse10"),
         ("cat0", "cat6"), ("david0", "david12")]


def main() -> None:
    from icskm_core import PRESETS, match, read_mesh
    from icskm_core.spectrum import compute_spectrum

    out = Path(sys.argv[1] if len(sys.argv) > 1 else "bench-out")
    out.mkdir(parents=True, exist_ok=True)
    d = data_dir() / "tosca" / "meshes"
    rows = []
    print(f"{'pair':<22}{'vertices':>9}" + "".join(f"{'k=%d eigen' % k:>13}{'refine':>9}" for k in (50, 100, 200)))
    for s, t in PAIRS:
        X, Y = read_mesh(d / f"{s}.off"), read_mesh(d / f"{t}.off")
        row = {"pair": f"{s}->{t}", "vertices": X.n_vertices}
        for k in (50, 100, 200):
            t0 = time.perf_counter()
            spectra = (compute_spectrum(X, k, cache=False), compute_spectrum(Y, k, cache=False))
            t1 = time.perf_counter()
            opts = replace(PRESETS["default"], k=k)
            match(X, Y, opts, init="auto", spectra=spectra)
            t2 = time.perf_counter()
            row[f"k{k}"] = {"eigen_s": t1 - t0, "refine_s": t2 - t1}
        rows.append(row)
        print(f"{row['pair']:<22}{row['vertices']:>9}" + "".join(f"{row[f'k{k}']['eigen_s']:>13.1f}{row[f'k{k}']['refine_s']:>9.1f}" for k in (50, 100, 200)))
    write_json(out / "timing_table.json", {"machine": machine(), "rows": rows})


if __name__ == "__main__":
    main()
