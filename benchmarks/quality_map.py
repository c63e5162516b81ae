"""How well does the studio's quality map (the local stretch, no truth needed) find the badly mapped vertices?

For development pairs mapped by the ``default`` preset (automatic init), each
target vertex is *bad* when its geodesic error (the studio's error map, a
lower bound through 256 anchors) is over 0.05.  For each radius of
:class:`icskm_core.distortion.LocalStretch` the area under the ROC curve of
the stretch for bad vertices is computed; the radius is then chosen leave one
class out (each class scored with the radius best on the others).

The same maps carry a checkerboard (8 x 8 cells, cylindrical coordinates): the
share of target triangles whose texture coordinates span more than a cell
(a torn cell, :func:`icskm_core.texture.broken_cells`) beside the source's own.

Usage: python benchmarks/quality_map.py OUT_DIR   (maps are stored in OUT_DIR/quality/maps and reused)
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import data_dir, machine, write_json  # noqa: E402

PAIRS = [("cat7", "cat1"), ("cat0", "cat6"), ("dog0", "dog1"), ("dog1", "dog0"), ("centaur0", "centaur1"),
         ("horse0", "horse5"), ("david0", "david1"), ("gorilla1", "gorilla5"), ("wolf0", "wolf2")]
RADII = (0.02, 0.03, 0.04, 0.06, 0.08, 0.12, 0.16, 0.24)


def auc(score: np.ndarray, bad: np.ndarray) -> float:
    from scipy.stats import rankdata

    n1 = int(bad.sum())
    n0 = len(bad) - n1
    if n1 == 0 or n0 == 0:
        return float("nan")
    return float((rankdata(score)[bad].sum() - n1 * (n1 + 1) / 2) / (n1 * n0))


def main(out: Path) -> None:
    from icskm_core import PRESETS, match, read_mesh
    from icskm_core.distortion import LocalStretch
    from icskm_core import texture as T
    from icskm_core.geodesic import AnchorBound

    folder = out / "quality"
    (folder / "maps").mkdir(parents=True, exist_ok=True)
    root = data_dir() / "tosca" / "meshes"
    data, torn = [], []
    for s, t in PAIRS:
        X, Y = read_mesh(root / f"{s}.off"), read_mesh(root / f"{t}.off")
        f = folder / "maps" / f"{s}_to_{t}.npy"
        if f.exists():
            p2p_yx = np.load(f)
        else:
            p2p_yx = match(X, Y, PRESETS["default"]).p2p_yx
            np.save(f, p2p_yx)
        err = AnchorBound(X.V, X.F).between(p2p_yx, np.arange(Y.n_vertices)) / np.sqrt(X.area)
        data.append((s.rstrip("0123456789"), X, Y, p2p_yx, err > 0.05))
        uv = T.project_uv(X.V, "cylinder")
        torn.append({"pair": f"{s}->{t}", "bad_share": float((err > 0.05).mean()),
                     "source": T.broken_cells(T.corner_uv(uv, X.F, True)),
                     "target": T.broken_cells(T.corner_uv(uv[p2p_yx], Y.F, True))})
        print(f"{s} -> {t}: {100 * (err > 0.05).mean():.1f} % of target vertices over 0.05", file=sys.stderr)
    default = LocalStretch.RADIUS
    scores = {}
    for r in RADII:
        LocalStretch.RADIUS = r
        scores[r] = [(c, LocalStretch(Y.V, Y.area)(X.V, X.area, p), bad) for c, X, Y, p, bad in data]
    LocalStretch.RADIUS = default

    def pooled(r, keep):
        rows = [x for x in scores[r] if keep(x[0])]
        return auc(np.concatenate([x[1] for x in rows]), np.concatenate([x[2] for x in rows]))

    classes = sorted({d[0] for d in data})
    loco = []
    for c in classes:
        best = max(RADII, key=lambda r: pooled(r, lambda k: k != c))
        loco.append({"class": c, "radius": best, "auc": pooled(best, lambda k: k == c)})
    shipped = [(c, s, b) for c, s, b in scores[default]]
    S, B = np.concatenate([x[1] for x in shipped]), np.concatenate([x[2] for x in shipped])
    res = {"machine": machine(), "pairs": [f"{s}->{t}" for s, t in PAIRS], "threshold": 0.05,
           "pooled_auc": {str(r): pooled(r, lambda k: True) for r in RADII}, "loco": loco, "shipped_radius": default,
           "stretch_quantiles": {"good": np.percentile(S[~B], [50, 90]).tolist(), "bad": np.percentile(S[B], [50, 90]).tolist()},
           "torn_cells": torn}
    write_json(folder / "summary.json", res)
    for row in loco:
        print(f"leave {row['class']} out: radius {row['radius']}, its AUC {row['auc']:.3f}")
    for r in torn:
        print(f"{r['pair']}: torn checker cells {100 * r['source']:.2f} % on the source, {100 * r['target']:.2f} % on the "
              f"target ({100 * r['bad_share']:.1f} % of its vertices over 0.05)")
    print("pooled AUC by radius:", {r: round(v, 3) for r, v in res["pooled_auc"].items()})
    print("stretch median / 90th percentile, good vertices:", np.round(res["stretch_quantiles"]["good"], 3),
          "bad:", np.round(res["stretch_quantiles"]["bad"], 3))


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "bench-out"))
