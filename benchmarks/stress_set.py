"""Hard cases made from the development data: what a user's meshes look like.

For each pair ``src tgt`` of one class (same vertex order, so the truth is
the identity), the target is rewritten so that it no longer shares the
source's triangulation, and the truth goes through the nearest vertex:

- ``remeshed``: isotropic remeshing (gpytoolbox ``remesh_botsch``, edge
  length = the mean edge / sqrt(0.7), 10 iterations, projected onto the
  original surface): about the same resolution, other connectivity;
- ``coarse``: the same at twice the edge length (about a quarter of the vertices);
- ``fine``: at 0.7 x the edge length (about twice the vertices);
- ``noisy``: ``remeshed`` with every vertex moved along its normal by
  Gaussian noise of 0.2 x the mean edge;
- ``moved``: ``remeshed``, then a random rotation, translation and scale
  (0.5 to 2): intrinsic methods must not care;
- ``both``: the source remeshed too (each shape its own triangulation, as
  a user's two meshes are).  The development pairs share one triangulation
  between poses, which a spectral method profits from; ``both`` says how
  much of a ``remeshed`` loss is that profit gone rather than the two
  meshes differing (BENCHMARKS.md, *Shared triangulations*).

The truth of source vertex i is the rewritten target's vertex nearest to
the original target's vertex i (``truth.txt``: one line per source vertex;
for ``both``, source vertex j stands for the original source vertex nearest to it);
:func:`truth_through_nearest` is exact when a mesh is rewritten to itself
(a test checks it).  Nothing is committed: the meshes are written to
``OUT/stress/<pair>_<variant>/``.

Usage: python benchmarks/stress_set.py OUT_DIR [--pairs FILE] [--variants remeshed,coarse,...]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

VARIANTS = ("remeshed", "coarse", "fine", "noisy", "moved", "both")


def mean_edge(V: np.ndarray, F: np.ndarray) -> float:
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    return float(np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1).mean())


def remesh(V: np.ndarray, F: np.ndarray, factor: float, iterations: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Isotropic remeshing at ``factor`` x the mean edge / sqrt(0.7) (gpytoolbox's Botsch-Kobbelt)."""
    import gpytoolbox

    h = factor * mean_edge(V, F) / np.sqrt(0.7)
    V2, F2 = gpytoolbox.remesh_botsch(np.array(V, np.float64), np.array(F, np.int32), i=iterations, h=h, project=True)
    return np.asarray(V2, np.float64), np.asarray(F2, np.int64)


def truth_through_nearest(V_original: np.ndarray, V_new: np.ndarray) -> np.ndarray:
    """For each original vertex, the nearest vertex of the rewritten mesh, (n,) int64."""
    from scipy.spatial import cKDTree

    return np.asarray(cKDTree(V_new).query(V_original)[1], np.int64)


def make_variant(V: np.ndarray, F: np.ndarray, variant: str, rng) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(V2, F2, truth)``: the target rewritten, and where each original vertex went (``both`` rewrites the
    target as ``remeshed`` does; :func:`variant_folder` remeshes the source)."""
    from icskm_core.mesh import Mesh

    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {VARIANTS}")
    factor = {"coarse": 2.0, "fine": 0.7}.get(variant, 1.0)
    V2, F2 = remesh(V, F, factor)
    truth = truth_through_nearest(V, V2)  # before any noise or motion: the surface point it stands for
    if variant == "noisy":
        N = Mesh(V2, F2).vertex_normals
        V2 = V2 + N * rng.normal(0.0, 0.2 * mean_edge(V2, F2), size=(len(V2), 1))
    elif variant == "moved":
        from scipy.spatial.transform import Rotation

        R = Rotation.random(random_state=rng.integers(2**31)).as_matrix()
        V2 = rng.uniform(0.5, 2.0) * V2 @ R.T + rng.normal(0, 1, 3)
    return V2, F2, truth


def read_pair(task: dict):
    """``(X, Y, truth)`` of a benchmark task: from its stress ``folder`` (``source.off``, ``target.off``, ``truth.txt``,
    :func:`variant_folder`) if it has one, else the class's meshes under ``root/meshes`` (same vertex order: the
    truth is the identity)."""
    from icskm_core import read_mesh
    from icskm_core.io import read_map

    if task.get("folder"):
        folder = Path(task["folder"])
        X, Y = read_mesh(folder / "source.off"), read_mesh(folder / "target.off")
        return X, Y, np.asarray(read_map(folder / "truth.txt"), np.int64)
    root = Path(task["root"]) / "meshes"
    X, Y = read_mesh(root / f"{task['source']}.off"), read_mesh(root / f"{task['target']}.off")
    return X, Y, np.arange(X.n_vertices)


def variant_folder(out: Path, root: Path, source: str, target: str, variant: str) -> Path:
    """``out/<source>_to_<target>_<variant>/`` (``source.off``, ``target.off``, ``truth.txt``), made from the
    meshes in ``root`` unless it is there already; the noise and the motion are seeded by the names."""
    from icskm_core import read_mesh
    from icskm_core.io import write_map
    from icskm_core.mesh import write_off

    folder = out / f"{source}_to_{target}_{variant}"
    if not (folder / "truth.txt").exists():
        X, Y = read_mesh(root / f"{source}.off"), read_mesh(root / f"{target}.off")
        rng = np.random.default_rng(list(f"{source}_{target}_{variant}".encode()))
        V2, F2, truth = make_variant(Y.V, Y.F, variant, rng)
        VX, FX = X.V, X.F
        if variant == "both":  # source vertex j stands for its nearest original vertex, whose partner is truth[that]
            VX, FX = remesh(X.V, X.F, 1.0)
            truth = truth[truth_through_nearest(VX, X.V)]
        folder.mkdir(parents=True, exist_ok=True)
        write_off(folder / "source.off", VX, FX)
        write_off(folder / "target.off", V2, F2)
        write_map(folder / "truth.txt", truth)  # written last: a folder without it is made again
    return folder


def main() -> None:
    from _common import data_dir, read_pairs, write_json

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--pairs", default=str(Path(__file__).with_name("pairs_tosca_subset.txt")))
    ap.add_argument("--data", default="tosca")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    a = ap.parse_args()
    root = data_dir() / a.data / "meshes"
    out = Path(a.out) / "stress"
    pairs = read_pairs(a.pairs)
    index = []
    for s, t in pairs:
        for variant in a.variants.split(","):
            folder = variant_folder(out, root, s, t, variant)
            index.append({"pair": f"{s}_to_{t}", "variant": variant, "folder": str(folder), "source": s, "target": t})
            print(f"{folder.name}", file=sys.stderr)
    write_json(out / "index.json", index)


if __name__ == "__main__":
    main()
