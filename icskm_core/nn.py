"""Exact nearest neighbours in spectral space by blocked GEMM.

kd-trees are useless in 200 dimensions; ``||q||^2 - 2 q.d + ||d||^2`` with
a float32 GEMM per block is exact (up to float32 rounding of near ties) and
runs at BLAS speed.  Both directions come out of the same blocks, so
``p2p_xy`` and ``p2p_yx`` cost one pass.
"""

from __future__ import annotations

import numpy as np

__all__ = ["nearest", "nearest_both"]

_BLOCK_BYTES = 64 * 2**20  # working block of the distance matrix


def _prep(A):
    A = np.array(A, dtype=np.float32, order="C")  # a private copy: callers' arrays stay untouched
    return A, np.einsum("ij,ij->i", A, A)


def nearest(queries: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Index of the nearest row of ``points`` for each row of ``queries``.

    Parameters
    ----------
    queries : (q, k) ndarray
    points : (p, k) ndarray

    Returns
    -------
    (q,) int64 ndarray
    """
    Q, qq = _prep(queries)
    P, pp = _prep(points)
    out = np.empty(Q.shape[0], np.int64)
    rows = max(1, _BLOCK_BYTES // (4 * max(1, P.shape[0])))
    PT = np.ascontiguousarray(P.T)
    Q *= -2.0  # fold the factor into the (smaller) query block: one pass less over D
    for a in range(0, Q.shape[0], rows):
        D = Q[a : a + rows] @ PT  # (rows, p) = -2 q.d
        D += pp[None, :]
        out[a : a + rows] = np.argmin(D, axis=1)
    return out


def nearest_both(X: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nearest neighbours both ways between the rows of ``X`` and ``Y``.

    Returns
    -------
    nn_xy : (n_x,) int64 ndarray
        For each row of ``X`` the nearest row of ``Y``.
    nn_yx : (n_y,) int64 ndarray
        For each row of ``Y`` the nearest row of ``X``.
    """
    Xf, xx = _prep(X)
    Yf, yy = _prep(Y)
    nx, ny = Xf.shape[0], Yf.shape[0]
    nn_xy = np.empty(nx, np.int64)
    best_yx = np.full(ny, np.inf, np.float32)
    nn_yx = np.zeros(ny, np.int64)
    rows = max(1, _BLOCK_BYTES // (4 * max(1, ny)))
    YT = np.ascontiguousarray(Yf.T)
    for a in range(0, nx, rows):
        D = Xf[a : a + rows] @ YT  # (rows, ny)
        D *= -2.0
        D += yy[None, :]
        nn_xy[a : a + rows] = np.argmin(D, axis=1)
        D += xx[a : a + rows, None]
        col = np.argmin(D, axis=0)
        val = D[col, np.arange(ny)]
        better = val < best_yx
        best_yx[better] = val[better]
        nn_yx[better] = col[better] + a
    return nn_xy, nn_yx
