"""Exact nearest neighbours in spectral space by blocked GEMM.

kd-trees are useless in 200 dimensions; ``||q||^2 - 2 q.d + ||d||^2`` with
a float32 GEMM per block is exact (up to float32 rounding of near ties) and
runs at BLAS speed.  Both directions come out of the same blocks, so
``p2p_xy`` and ``p2p_yx`` cost one pass.

The points' squared norms ride in the GEMM as one more column (``[-2 q, 1] .
[d, ||d||^2]``), so a block is written once and read once (by ``argmin``)
instead of being read and written again to add them: 1.1 to 2.5 times
faster per search on this project's sizes.  The GEMM rounds that sum in its
own order, so about 1 % of the float32 distances differ from the two-pass
form's in the last bit, and a neighbour can change where two candidates tie
to float32 precision (5 of 52,565 vertices of ``icskm match david0
david12``; BENCHMARKS.md, *Run time*).
"""

from __future__ import annotations

import numpy as np

__all__ = ["nearest", "nearest_both"]

#: the working block of the distance matrix.  Small enough to stay in a core's share of the last-level cache
#: between the GEMM that writes it and the passes that read it (``+= ||d||^2``, ``argmin``): on this project's
#: 2-core test VM (32 MB L3) 4 MB blocks made ``icskm match david0 david12`` 1.06 to 1.12 times faster than 64 MB
#: ones, which spill to memory, in the same rounds (BENCHMARKS.md, *Run time*).  Float rounding in the GEMM depends on the blocks,
#: so a change of this size can move near ties in the maps.
_BLOCK_BYTES = 4 * 2**20
#: but never fewer rows than this: a GEMM of a few rows against a large matrix runs at memory speed
_MIN_ROWS = 64


def _block_rows(n_cols: int) -> int:
    """Query rows per block against ``n_cols`` points (float32 distances)."""
    return max(_MIN_ROWS, _BLOCK_BYTES // (4 * max(1, n_cols)))


def _prep(A):
    A = np.array(A, dtype=np.float32, order="C")  # a private copy: callers' arrays stay untouched
    return A, np.einsum("ij,ij->i", A, A)


def _ones_column(A: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """``[scale * A, 1]`` (float32, C order): the query side of a GEMM that adds the points' norms."""
    out = np.empty((A.shape[0], A.shape[1] + 1), np.float32)
    np.multiply(A, scale, out=out[:, :-1])
    out[:, -1] = 1.0
    return out


def _norms_row(P: np.ndarray, pp: np.ndarray, scale: float = 1.0) -> np.ndarray:
    """``[scale * P, pp]`` transposed, (k + 1, p) float32: the point side of that GEMM."""
    out = np.empty((P.shape[1] + 1, P.shape[0]), np.float32)
    np.multiply(P.T, scale, out=out[:-1])
    out[-1] = pp
    return out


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
    P, pp = _prep(points)
    # the factor -2 on the (smaller) query side, the norms in the GEMM: D is written once
    Q1 = _ones_column(np.asarray(queries, dtype=np.float32), -2.0)
    PT1 = _norms_row(P, pp)
    out = np.empty(Q1.shape[0], np.int64)
    rows = _block_rows(P.shape[0])
    for a in range(0, Q1.shape[0], rows):
        out[a : a + rows] = np.argmin(Q1[a : a + rows] @ PT1, axis=1)  # (rows, p) = ||d||^2 - 2 q.d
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
    rows = _block_rows(ny)
    X1, YT1 = _ones_column(Xf, -2.0), _norms_row(Yf, yy)
    for a in range(0, nx, rows):
        D = X1[a : a + rows] @ YT1  # (rows, ny) = ||y||^2 - 2 x.y
        nn_xy[a : a + rows] = np.argmin(D, axis=1)
        D += xx[a : a + rows, None]
        col = np.argmin(D, axis=0)
        val = D[col, np.arange(ny)]
        better = val < best_yx
        best_yx[better] = val[better]
        nn_yx[better] = col[better] + a
    return nn_xy, nn_yx


def _smallest(D: np.ndarray, n: int) -> np.ndarray:
    """Per row of ``D``, the columns of its ``n`` smallest entries: the set ``np.argpartition(D, n - 1)[:, :n]``
    gives, in column order.  ``np.partition`` finds each row's n-th smallest value about 4 times faster than
    ``np.argpartition`` finds the columns; where exactly ``n`` entries are at or below it they are that set,
    and the rows with ties there (or NaNs) are left to ``np.argpartition`` itself."""
    kth = np.partition(D, n - 1, axis=1)[:, n - 1 : n]
    below = D <= kth
    clean = np.count_nonzero(below, axis=1) == n
    if clean.all():  # the usual case (a flat search is several times faster than a 2-D one)
        return (np.flatnonzero(below) % D.shape[1]).reshape(-1, n)  # row-major: each row's columns in order
    out = np.empty((D.shape[0], n), np.int64)
    out[clean] = (np.flatnonzero(below[clean]) % D.shape[1]).reshape(-1, n)
    out[~clean] = np.argpartition(D[~clean], n - 1, axis=1)[:, :n]
    return out


def nearest_ivf(queries: np.ndarray, points: np.ndarray, *, n_lists: int | None = None, n_probe: int = 12,
                seed: int = 0) -> np.ndarray:
    """Nearest row of ``points`` for each query, searching an inverted file.

    ``points`` are split into ``n_lists`` cells around random points of their
    own (the coarse quantiser); each query compares itself exactly with the
    members of its ``n_probe`` nearest cells only.  Roughly
    ``n_lists / n_probe`` times fewer flops than :func:`nearest` for large
    inputs, and approximate: a query whose true neighbour sits in a cell
    farther than its ``n_probe`` nearest gets the best of those it saw (in
    this project's embeddings, a neighbour almost as close; see
    ``benchmarks/nn_recall.py``).

    Returns
    -------
    (q,) int64 ndarray
    """
    Q, qq = _prep(queries)
    P, pp = _prep(points)
    n_p = P.shape[0]
    n_lists = n_lists or max(1, int(4 * np.sqrt(n_p)))
    if n_lists * 4 >= n_p or n_probe >= n_lists:
        return nearest(Q, P)
    rng = np.random.default_rng(seed)
    centres = P[np.sort(rng.choice(n_p, n_lists, replace=False))]
    cell = nearest(P, centres)
    order = np.argsort(cell, kind="stable")
    bounds = np.concatenate([[0], np.cumsum(np.bincount(cell, minlength=n_lists))])
    # the n_probe nearest cells of every query (blocked like `nearest`)
    cc = np.einsum("ij,ij->i", centres, centres)
    probes = np.empty((Q.shape[0], n_probe), np.int64)
    rows = _block_rows(n_lists)
    Q1 = _ones_column(Q)  # the queries with the column that adds the norms (cells, then members)
    centres_t1 = _norms_row(centres, cc, -2.0)
    for a in range(0, Q.shape[0], rows):
        probes[a : a + rows] = _smallest(Q1[a : a + rows] @ centres_t1, n_probe)
    best = np.full(Q.shape[0], np.inf, np.float32)
    out = np.zeros(Q.shape[0], np.int64)
    # queries grouped by probed cell: one small exact GEMM per cell
    flat_q = np.repeat(np.arange(Q.shape[0]), n_probe)
    flat_c = probes.ravel()
    by_cell = np.argsort(flat_c, kind="stable")
    qb = np.concatenate([[0], np.cumsum(np.bincount(flat_c, minlength=n_lists))])
    P2 = _ones_column(P, -2.0)  # [-2 P, 1]: its last column takes the norms, rows in cell order
    P2[:, -1] = pp
    P2 = P2[order]
    for c in range(n_lists):
        if bounds[c] == bounds[c + 1] or qb[c] == qb[c + 1]:
            continue
        members = order[bounds[c] : bounds[c + 1]]
        qs = flat_q[by_cell[qb[c] : qb[c + 1]]]
        D = Q1[qs] @ P2[bounds[c] : bounds[c + 1]].T
        j = np.argmin(D, axis=1)
        d = D[np.arange(len(qs)), j]
        better = d < best[qs]
        best[qs[better]] = d[better]
        out[qs[better]] = members[j[better]]
    return out
