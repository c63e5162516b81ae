"""The self-map on the demo figure, whose mirror symmetry is known exactly (x -> -x)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from icskm_core import read_mesh
from icskm_core.orientation import OrientationProbe
from icskm_core.symmetry import antisymmetric_candidates, coarse_symmetry, symmetry_map

ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def demo():
    return read_mesh(ROOT / "assets/demo_source.off")


@pytest.fixture(scope="module")
def result(demo):
    return symmetry_map(demo)


def test_candidates_never_include_the_identity(demo):
    from icskm_core.spectrum import compute_spectrum

    cands = antisymmetric_candidates(compute_spectrum(demo, 30))
    assert cands and not any(np.all(c == 1) for c in cands)


def test_symmetry_map_is_the_mirror(demo, result):
    mirror = cKDTree(demo.V).query(demo.V * [-1, 1, 1])[1]  # the true symmetry of the demo figure
    scale = np.sqrt(demo.area)
    err = np.linalg.norm(demo.V[result.p2p] - demo.V[mirror], axis=1) / scale
    assert np.mean(err <= 0.05) >= 0.95
    assert np.mean(result.p2p == np.arange(demo.n_vertices)) < 0.2  # not the identity
    assert result.orientation < -0.9  # orientation-reversing


def test_coarse_symmetry_is_the_mirror(demo):
    """The quick functional map the automatic init turns mirror images around with: the mirror, not the identity."""
    from icskm_core.icskm import map_from_C
    from icskm_core.spectrum import compute_spectrum

    spec = compute_spectrum(demo, 30)
    C = coarse_symmetry(demo, spec)
    assert C is not None and C.shape[0] <= 20
    p2p = map_from_C(C, spec.evecs, spec.evecs)
    mirror = cKDTree(demo.V).query(demo.V * [-1, 1, 1])[1]
    err = np.linalg.norm(demo.V[p2p] - demo.V[mirror], axis=1) / np.sqrt(demo.area)
    assert np.mean(err <= 0.1) >= 0.9
    assert OrientationProbe(demo).score(demo, p2p[OrientationProbe(demo).rows]) < -0.5


def test_axis_and_distance(demo, result):
    scale = np.sqrt(demo.area)
    assert len(result.axis) > 0
    assert np.all(np.abs(demo.V[result.axis, 0]) / scale <= 0.05)  # the plane x = 0
    far = np.abs(demo.V[:, 0]) / scale > 0.2
    assert np.all(result.distance[far] > 0.2) and np.all(result.distance[result.axis] == 0)
    # the dense distance (via the axis) agrees with the direct one at the samples
    direct = result.sample_distance
    dense = result.distance[result.sample_points]
    assert np.median(np.abs(direct - dense)) < 0.02


def test_orientation_probe_tells_a_map_from_its_mirror(demo):
    probe = OrientationProbe(demo)
    mirror = cKDTree(demo.V).query(demo.V * [-1, 1, 1])[1]
    assert probe.score(demo, probe.rows) == pytest.approx(1.0)
    assert probe.score(demo, mirror[probe.rows]) == pytest.approx(-1.0)


def test_trilaterated_mirrors_find_the_mirror_and_flag_a_misplaced_partner(demo):
    from icskm_core.evaluate import trilaterate_mirrors
    from icskm_core.geodesic import farthest_point_sampling

    mirror = cKDTree(demo.V).query(demo.V * [-1, 1, 1])[1]
    left = [v for v in farthest_point_sampling(demo.V, 40) if demo.V[v, 0] > 0.05 * np.ptp(demo.V[:, 0])][:8]
    lm = np.r_[left, mirror[left]]
    partner = np.r_[np.arange(8) + 8, np.arange(8)]
    scale = np.sqrt(demo.area)
    found, fit = trilaterate_mirrors(demo, lm, partner)
    off = np.linalg.norm(demo.V[found] - demo.V[lm[partner]], axis=1) / scale
    assert np.all(off <= 0.03), off.round(3)  # every annotated partner is where the distances say
    assert np.all(fit < 0.01)
    # move one partner far along the surface: its mirror still lands at the true place, far from the annotation
    bad = lm.copy()
    bad[8] = left[3]
    found_bad, _ = trilaterate_mirrors(demo, bad, partner)
    assert np.linalg.norm(demo.V[found_bad[0]] - demo.V[mirror[left[0]]]) / scale <= 0.03
    assert np.linalg.norm(demo.V[found_bad[0]] - demo.V[bad[8]]) / scale > 0.1
