"""The anchor lower bound of geodesic distances (the studio's per-vertex error map)."""

import numpy as np

from icskm_core.geodesic import AnchorBound, DistanceSolver
from icskm_core.shapes import icosphere


def test_bound_on_the_sphere_lies_between_euclidean_and_the_great_circle():
    V, F = icosphere(4)
    V = V / np.linalg.norm(V, axis=1, keepdims=True)
    rng = np.random.default_rng(0)
    a, b = rng.integers(0, len(V), 400), rng.integers(0, len(V), 400)
    exact = np.arccos(np.clip(np.einsum("ij,ij->i", V[a], V[b]), -1, 1))
    euclid = np.linalg.norm(V[a] - V[b], axis=1)
    low = AnchorBound(V, F, n_anchors=64).between(a, b)
    assert np.all(low >= euclid - 1e-12)
    assert np.all(low <= exact * 1.03 + 0.02)  # the heat method's own error, no more
    far = exact > 1.5
    assert np.median((exact - low)[far]) < 0.1 * np.median(exact[far])  # far pairs: the anchors, not Euclid
    assert np.median((exact - euclid)[far]) > 0.3


def test_bound_sees_parts_that_touch_in_space_but_not_on_the_surface():
    # a strip 20 long folded in half: its two halves lie 0.1 apart
    nx, ny = 81, 5
    x, y = np.meshgrid(np.linspace(0, 20, nx), np.linspace(0, 1, ny), indexing="ij")
    x, y = x.ravel(), y.ravel()
    V = np.column_stack([np.where(x <= 10, x, 20 - x), y, np.where(x <= 10, 0.0, 0.1)])
    idx = np.arange(nx * ny).reshape(nx, ny)
    q = np.column_stack([idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()])
    F = np.vstack([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    a = np.array([idx[20, 2]])  # x = 5 on the lower half
    b = np.array([idx[60, 2]])  # x = 15: right above it
    assert np.linalg.norm(V[a] - V[b]) < 0.11
    heat = DistanceSolver(V, F).between(a, b)[0]
    low = AnchorBound(V, F, n_anchors=32).between(a, b)[0]
    assert 9.0 < heat < 11.0
    assert 0.8 * heat < low <= heat * 1.03
