"""The confidence on development shapes (skipped without the data): the truth trusted, a human turned end for end not."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from icskm_core import read_mesh
from icskm_core.confidence import map_confidence

pytestmark = pytest.mark.data


@pytest.mark.parametrize("src, tgt", [("david0", "david12"), ("gorilla1", "gorilla5"), ("dog0", "dog6")])
def test_truth_high_and_end_for_end_low(data, src, tgt):
    X = read_mesh(data / "tosca/meshes" / f"{src}.off")
    Y = read_mesh(data / "tosca/meshes" / f"{tgt}.off")
    assert map_confidence(X, Y, np.arange(X.n_vertices)).value >= 0.8
    c0 = Y.V.mean(0)
    minor = np.linalg.eigh(np.cov((Y.V - c0).T))[1][:, 0]
    half_turn = 2 * np.outer(minor, minor) - np.eye(3)  # about the thinnest axis: head to feet, orientation kept
    turned = cKDTree(Y.V).query((Y.V - c0) @ half_turn.T + c0)[1]
    c = map_confidence(X, Y, turned)
    assert c.low and c.parts["isometry"] < 0.5, c
