"""Issue 5's figures: the symmetry map on the first pose of every TOSCA class and a SCAPE shape.

For each ``landmarks/<class>.sym.info``: % of symmetric landmark pairs sent
within 0.05 sqrt(area) of their partner (both directions), % of axis
landmarks sent within 0.05 of themselves, and the time (eigenpairs cached,
then cold).  Each annotated pair is also checked against the annotation
itself (``evaluate.trilaterate_mirrors``): the point whose geodesic distances
to the other landmarks mirror a landmark's own.  A pair whose annotated
partner lies more than 0.05 from that point is not a mirror pair of an
isometric symmetry; the map is then also scored against the trilaterated
mirror.

Usage: python benchmarks/symmetry_tosca.py [OUT_DIR]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, machine, write_json  # noqa: E402

SHAPES = [("tosca", "cat0"), ("tosca", "centaur0"), ("tosca", "david0"), ("tosca", "dog0"), ("tosca", "gorilla1"),
          ("tosca", "horse0"), ("tosca", "wolf0"), ("scape", "mesh000")]


def landmark_scores(data, ds, name, mesh, p2p):
    """``evaluate.symmetry_landmark_errors`` on the shape's ``.pid`` / ``.sym.info``: pairs, axis, offset, mirror."""
    from icskm_core.bench import Dataset, read_sym_info
    from icskm_core.evaluate import symmetry_landmark_errors
    from icskm_core.io import read_pid

    dset = Dataset(data / ds)
    pairs, axis = read_sym_info(dset.landmark_file(name, ".sym.info"))
    e = symmetry_landmark_errors(mesh, p2p, read_pid(dset.landmark_file(name, ".pid")), pairs, axis)
    return e["pairs"], e["axis"], e["offset"], e["mirror"]


def main() -> None:
    from icskm_core import read_mesh
    from icskm_core.spectrum import compute_spectrum
    from icskm_core.symmetry import SYMMETRY_OPTIONS, symmetry_map

    out = Path(sys.argv[1] if len(sys.argv) > 1 else "bench-out")
    out.mkdir(parents=True, exist_ok=True)
    data = data_dir()
    rows = []
    for ds, name in SHAPES:
        m = read_mesh(data / ds / "meshes" / f"{name}.off")
        t = time.perf_counter()
        compute_spectrum(m, SYMMETRY_OPTIONS.k, cache=False)  # cold, for the record
        t_spec = time.perf_counter() - t
        compute_spectrum(m, SYMMETRY_OPTIONS.k)  # make sure the cache holds it
        t = time.perf_counter()
        r = symmetry_map(m)
        t_sym = time.perf_counter() - t
        dp, da, offset, dm = landmark_scores(data, ds, name, m, r.p2p)
        ok = offset <= 0.05  # pair directions whose annotation is a mirror pair of the shape
        row = {"shape": name, "vertices": m.n_vertices, "pairs_within_0.05": float((dp <= 0.05).mean() * 100),
               "axis_within_0.05": float((da <= 0.05).mean() * 100) if len(da) else None, "n_pairs": len(dp) // 2,
               "consistent_directions": int(ok.sum()),
               "consistent_pairs_within_0.05": float((dp[ok] <= 0.05).mean() * 100) if ok.any() else None,
               "mirror_within_0.05": float((dm <= 0.05).mean() * 100),
               "annotation_offsets": offset.round(4).tolist(), "mirror_errors": dm.round(4).tolist(),
               "orientation": r.orientation, "seconds_cached": t_sym, "seconds_eigen": t_spec,
               "pair_errors": dp.round(4).tolist(), "axis_errors": da.round(4).tolist()}
        rows.append(row)
        print(f"{name:<10}{m.n_vertices:>7} vertices: pairs {row['pairs_within_0.05']:5.1f} % within 0.05, axis "
              f"{row['axis_within_0.05'] if row['axis_within_0.05'] is not None else float('nan'):5.1f} %, orientation "
              f"{r.orientation:+.2f}; {len(dp) - ok.sum()} annotated directions off their trilaterated mirror by > 0.05, "
              f"the rest {row['consistent_pairs_within_0.05']:5.1f} % within 0.05; {row['mirror_within_0.05']:5.1f} % within 0.05 "
              f"of the trilaterated mirror; {t_sym:.1f} s (eigenpairs cached; computing them took {t_spec:.1f} s)")
    write_json(out / "symmetry.json", {"machine": machine(), "rows": rows})


if __name__ == "__main__":
    main()
