"""Accuracy floors on the benchmark meshes (skipped without ../shared/data)."""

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
