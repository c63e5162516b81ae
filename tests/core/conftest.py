"""A small asymmetric blob and its bent copy: same vertex order, so the truth is the identity."""

import numpy as np
import pytest


@pytest.fixture(scope="module")
def blob_pair():
    from icskm_core.mesh import Mesh
    from icskm_core.shapes import bend, icosphere

    V, F = icosphere(3)
    r = 1 + 0.25 * np.sin(3 * V[:, 0] + 1) * np.cos(2 * V[:, 1]) + 0.15 * V[:, 2] ** 3  # no symmetry
    return Mesh(V * r[:, None], F, name="x"), Mesh(bend(V * r[:, None], 0.6), F, name="y")
