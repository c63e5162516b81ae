"""The orientation probe's batched score is the per-neighbourhood least-squares score it replaced, to the bit,
on maps right, mirrored, coarse (few distinct images) and noisy."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from icskm_core import read_mesh
from icskm_core.orientation import OrientationProbe, _tangent_frames

ROOT = Path(__file__).resolve().parents[2]


def _loop_score(probe, mesh_y, image):
    """The definition: a least-squares Jacobian per neighbourhood, the mean sign of its determinant."""
    lookup = dict(zip(probe.rows.tolist(), np.asarray(image).tolist()))
    Vy = np.asarray(mesh_y.V) / np.sqrt(mesh_y.area)
    yc = np.array([lookup[c] for c in probe.centres.tolist()])
    f1, f2 = _tangent_frames(np.asarray(mesh_y.vertex_normals)[yc])
    signs = []
    for A, nb, y, a, b in zip(probe._A, probe.nbrs, yc, f1, f2):
        d = Vy[[lookup[j] for j in nb.tolist()]] - Vy[y]
        B = np.stack([d @ a, d @ b], 1)
        if np.all(np.isfinite(B)):
            signs.append(np.sign(np.linalg.det(np.linalg.lstsq(A, B, rcond=None)[0])))
    return float(np.mean(signs)) if signs else 0.0


@pytest.fixture(scope="module")
def demo():
    return read_mesh(ROOT / "assets/demo_source.off"), read_mesh(ROOT / "assets/demo_target.off")


@pytest.mark.parametrize("settings", [{}, {"n_centres": 100, "per_centre": 16}])
def test_the_batched_score_is_the_least_squares_score(demo, settings):
    X, Y = demo
    probe = OrientationProbe(X, **settings)
    rng = np.random.default_rng(0)
    n = len(probe.rows)
    mirror = cKDTree(Y.V).query(Y.V * [-1, 1, 1])[1]  # the demo figure's symmetry: x -> -x
    images = {
        "truth": probe.rows,
        "mirror": mirror[probe.rows],
        "random": rng.integers(Y.n_vertices, size=n),
        "few images": rng.choice(rng.integers(Y.n_vertices, size=40), size=n),  # many fits degenerate
        "one image": np.full(n, 7),
        # two vertices only: every fit's B has rank 1, its determinant is rounding noise of either sign
        "two images": np.where(rng.random(n) < 0.5, Y.F[0, 0], Y.F[0, 1]),
        "noisy": np.clip(probe.rows + rng.integers(-2, 3, size=n), 0, Y.n_vertices - 1),
    }
    scores = {}
    for name, img in images.items():
        scores[name] = probe.score(Y, img)
        assert scores[name] == _loop_score(probe, Y, img), name
    assert scores["truth"] > 0.8 and scores["mirror"] < -0.8, scores  # and the score means what it says


def test_an_image_without_a_normal_is_skipped(demo):
    X, Y = demo
    probe = OrientationProbe(X)
    N = np.array(Y.vertex_normals, copy=True)
    bad = int(probe.rows[probe._centre_pos[0]])  # the first centre's own image has no normal
    N[bad] = 0.0

    class NoNormal:
        V, area, vertex_normals = Y.V, Y.area, N

    s = probe.score(NoNormal, probe.rows)
    assert s == _loop_score(probe, NoNormal, probe.rows) and s > 0.8
