"""Accuracy floors on the benchmark meshes (skipped without ../shared/data)."""

from dataclasses import replace

import numpy as np
import pytest

from icskm_core import PRESETS, match, read_mesh
from icskm_core.evaluate import ProtocolSamples, geodesic_errors, summarise

pytestmark = [pytest.mark.data, pytest.mark.slow]


def _score(X, Y, p2p):
    pts = ProtocolSamples.for_mesh(X).points
    return summarise(geodesic_errors(Y, p2p, pts, pts))


def test_wolf_from_five_landmarks(data):
    X = read_mesh(data / "tosca/meshes/wolf0.off")
    Y = read_mesh(data / "tosca/meshes/wolf1.off")
    lm = np.random.default_rng(1).choice(X.n_vertices, 5, replace=False)
    res = match(X, Y, PRESETS["default"], landmarks=np.stack([lm, lm], 1), init="landmarks")
    s = _score(X, Y, res.p2p_xy)
    # measured 99.6 / 100 on this machine
    assert s["within_0.025"] >= 95 and s["within_0.05"] >= 99


def test_wolf_automatic_init(data):
    X = read_mesh(data / "tosca/meshes/wolf1.off")
    Y = read_mesh(data / "tosca/meshes/wolf2.off")
    res = match(X, Y, PRESETS["default"], init="auto")
    s = _score(X, Y, res.p2p_xy)
    assert s["within_0.05"] >= 90, s


def test_automatic_init_finds_the_gorilla_left_right_function(data):
    """The gorillas' first left-right antisymmetric eigenfunction lies beyond the first six: the
    init grows its best sign patterns by four more (measured 56 / 85 / 98 within 0.025 / 0.05 / 0.1;
    without the growth, an orientation-preserving map with 2 % within 0.1)."""
    from icskm_core import compute_spectrum
    from icskm_core.init import automatic_start

    X = read_mesh(data / "tosca/meshes/gorilla8.off")
    Y = read_mesh(data / "tosca/meshes/gorilla1.off")
    sx, sy = compute_spectrum(X, 30), compute_spectrum(Y, 30)
    start, info = automatic_start(X, Y, sx, sy)
    assert len(info["chosen"]) > 7
    s = _score(X, Y, start.dense(sx, sy))
    assert s["within_0.1"] >= 90, s


def test_automatic_init_turns_a_mirror_image_around(data):
    """SCAPE mesh027 -> mesh005: the only orientation-preserving finalist of the sign patterns is the body
    turned front to back (0.4 % within 0.05, confidence 0.89 after the runs: silent), while the right map is
    among the mirror images.  The target's coarse symmetry turns them around into a runner-up start, and the
    runs choose between the starts: the kept map is right."""
    from icskm_core import compute_spectrum
    from icskm_core.init import automatic_start

    X = read_mesh(data / "scape/meshes/mesh027.off")
    Y = read_mesh(data / "scape/meshes/mesh005.off")
    sx, sy = compute_spectrum(X, 30), compute_spectrum(Y, 30)
    start, info = automatic_start(X, Y, sx, sy)  # ranked as the presets rank (kernel distortion)
    turned = [a for a in start.alternatives if a.kind == "mirror turned"]
    assert turned and info["mirrors_turned_around"] >= 1, info["alternative_kinds"]
    assert max(_score(X, Y, a.dense(sx, sy))["within_0.1"] for a in turned) >= 80

    res = match(X, Y, replace(PRESETS["default"], other_way=False), init="auto")  # the init's and the runs' doing
    s = _score(X, Y, res.p2p_xy)
    assert s["within_0.05"] >= 85, (s, res.init_info["restarts"])


def test_careful_probe_of_a_mirror_finds_a_body_the_short_probes_twist(data):
    """SCAPE mesh021 -> mesh026: every orientation-preserving finalist is the body turned front to back
    (about 1 % within 0.05); the mirror-image finalists carry the true map's signs, but the short probes
    twist its torso (orientation -0.6).  Probed carefully, the best of them keeps orientation and the
    descriptors better than the chosen start probed alike: it is the first runner-up start, and the runs
    keep it (measured 68.0 / 94.8 within 0.025 / 0.05; the turned run is less confident, 0.87 against 0.89)."""
    from icskm_core import compute_spectrum
    from icskm_core.init import automatic_start

    X = read_mesh(data / "scape/meshes/mesh021.off")
    Y = read_mesh(data / "scape/meshes/mesh026.off")
    sx, sy = compute_spectrum(X, 200), compute_spectrum(Y, 200)  # the match below reads them from the cache
    start, info = automatic_start(X, Y, sx, sy)
    assert start.alternatives and start.alternatives[0].kind == "mirror, careful", info["careful_mirror"]
    assert _score(X, Y, start.alternatives[0].dense(sx, sy))["within_0.05"] >= 80

    res = match(X, Y, replace(PRESETS["default"], other_way=False), init="auto")  # the init's and the runs' doing
    assert _score(X, Y, res.p2p_xy)["within_0.05"] >= 85, res.init_info["restarts"]


def test_careful_probe_leaves_a_right_start_alone(data):
    """SCAPE mesh000 -> mesh001 (the chosen start is right): the careful probe of the mirror image gives the
    body turned front to back, which keeps the descriptors worse than the chosen start: no runner-up run."""
    from icskm_core import compute_spectrum
    from icskm_core.init import automatic_start

    X = read_mesh(data / "scape/meshes/mesh000.off")
    Y = read_mesh(data / "scape/meshes/mesh001.off")
    sx, sy = compute_spectrum(X, 60), compute_spectrum(Y, 60)
    start, info = automatic_start(X, Y, sx, sy)
    assert all(a.kind != "mirror, careful" for a in start.alternatives), info["careful_mirror"]
    assert info["careful_mirror"]["probed"]
    assert _score(X, Y, start.dense(sx, sy))["within_0.05"] >= 90


@pytest.mark.parametrize("src, tgt", [("mesh011", "mesh021"), ("mesh017", "mesh015")])
def test_thorough_restarts_on_scape_humans(data, src, tgt):
    """mesh011 -> mesh021: the automatic init's best fit keeps orientation but turns the body
    front to back (accurate: 0.3 % within 0.05); the true map is its runner-up start and, after
    the full iterations, has the lower pullback residual.  mesh017 -> mesh015: a restart's fresh
    init ends in the mirror image, with a residual 25 % lower than the true map's: orientation
    ranks first, so it is not kept."""
    X = read_mesh(data / f"scape/meshes/{src}.off")
    Y = read_mesh(data / f"scape/meshes/{tgt}.off")
    res = match(X, Y, replace(PRESETS["thorough"], other_way=False), init="auto")  # the runs' own ranking
    runs = res.init_info["restarts"]
    kept = runs[res.init_info["kept_run"]]
    assert kept["orientation"] >= 0.5
    assert kept["pullback_residual"] == min(r["pullback_residual"] for r in runs if r["orientation"] >= 0.5)
    s = _score(X, Y, res.p2p_xy)
    assert s["within_0.05"] >= 85, (s, runs)


def test_thorough_from_landmarks_escapes_a_mirrored_landmark_start(data):
    """centaur5 -> centaur2 from the benchmark's 5 random landmarks: the landmarks' start ends with a
    weak orientation (accurate: 86.7 % within 0.05); a fresh automatic init, the landmarks kept in
    every sample, keeps orientation better and is kept (96.8)."""
    from icskm_core.bench import Dataset, PairJob, _ground_truth, _stable

    job = PairJob(root=str(data / "tosca"), source="centaur5", target="centaur2", init="landmarks:5")
    ds = Dataset.open(job.root)
    X, Y = read_mesh(ds.mesh_path(job.source)), read_mesh(ds.mesh_path(job.target))
    _, _, pairs, _ = _ground_truth(job, ds, X, Y, np.random.default_rng([job.seed, _stable(job.key)]))
    res = match(X, Y, PRESETS["thorough"], landmarks=pairs, init="landmarks")
    runs = res.init_info["restarts"]
    assert res.init_info["kept_run"] > 0, runs  # not the landmarks' own run
    s = _score(X, Y, res.p2p_xy)
    assert s["within_0.05"] >= 93, (s, runs)


def test_zoomout_from_the_run_untwists_an_arm_the_run_turns(data):
    """SCAPE mesh001 -> mesh002 from 5 random landmarks (benchmarks/landmark_counts.py's draw): the run turns an
    arm about its own axis (96.3 % within 0.05, confidence 0.92); ZoomOut from the run's map on every vertex
    untwists it (99.9, confidence 0.985) and is kept."""
    import hashlib

    from icskm_core.pipeline import ZOOMOUT_KIND

    X = read_mesh(data / "scape/meshes/mesh001.off")
    Y = read_mesh(data / "scape/meshes/mesh002.off")
    seed = int.from_bytes(hashlib.sha256(b"mesh001_to_mesh002").digest()[:4], "little")
    lm = np.random.default_rng(seed).choice(X.n_vertices, size=50, replace=False)[:5]
    res = match(X, Y, PRESETS["default"], landmarks=np.stack([lm, lm], 1), init="landmarks")
    rows = res.init_info["restarts"]
    assert rows[res.init_info["kept_run"]]["kind"] == ZOOMOUT_KIND, rows
    s = _score(X, Y, res.p2p_xy)
    assert s["within_0.05"] >= 99, s
    np.testing.assert_array_equal(res.p2p_xy[lm], lm)
