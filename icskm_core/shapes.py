"""Procedural meshes: analytic test cases and the studio's demo shapes."""

from __future__ import annotations

import numpy as np

__all__ = ["icosphere", "bend"]


def icosphere(subdivisions: int = 3, radius: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """A geodesic sphere: icosahedron subdivided ``subdivisions`` times.

    Returns
    -------
    V : (10 * 4**s + 2, 3) float64 ndarray
    F : (20 * 4**s, 3) int64 ndarray, outward oriented
    """
    t = (1.0 + 5**0.5) / 2.0
    V = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], float)
    F = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
                  [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
                  [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]], np.int64)
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    for _ in range(subdivisions):
        edges = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
        uniq, inv = np.unique(edges, axis=0, return_inverse=True)
        mids = V[uniq[:, 0]] + V[uniq[:, 1]]
        mids /= np.linalg.norm(mids, axis=1, keepdims=True)
        base = len(V)
        V = np.concatenate([V, mids])
        m = len(F)
        a, b, c = (inv[:m] + base, inv[m : 2 * m] + base, inv[2 * m :] + base)  # mid of 01, 12, 20
        F = np.concatenate([np.stack([F[:, 0], a, c], 1), np.stack([F[:, 1], b, a], 1),
                            np.stack([F[:, 2], c, b], 1), np.stack([a, b, c], 1)])
    return V * radius, F


def bend(V: np.ndarray, angle: float, axis: int = 0, up: int = 2) -> np.ndarray:
    """Bend a shape around a line: a near-isometric deformation.

    Points are rotated about the ``up``-``axis`` plane by an angle growing
    linearly along ``axis`` (a cylinder-bend), keeping lengths along ``axis``.
    """
    V = np.asarray(V, float).copy()
    x = V[:, axis]
    span = np.ptp(x) or 1.0
    if abs(angle) < 1e-12:
        return V
    R = span / angle
    theta = (x - x.min()) / span * angle
    h = V[:, up]
    V[:, axis] = x.min() + (R - h) * np.sin(theta)
    V[:, up] = R - (R - h) * np.cos(theta)
    return V
