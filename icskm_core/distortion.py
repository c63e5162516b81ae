"""Per-vertex kernel distortion of a map: the paper's Eq. 2, localised.

Where no ground truth exists, this is what tells a good region of a map
from a bad one: at a target vertex y with preimage x = phi^-1(y), compare
the normalised kernel rows ``kY(y, a)`` and ``kX(x, x_a)`` over a fixed set
of anchor vertices ``a`` of the target (and their preimages ``x_a``).
"""

from __future__ import annotations

import numpy as np

from .kernels import Kernel, parse_kernel

__all__ = ["per_vertex_distortion"]


def _normalised_rows(P: np.ndarray, A: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``K(p, a) / |K(p, p)|`` for rows p of P against rows a of A."""
    Pg = P * g
    K = Pg @ A.T
    d = np.abs(np.einsum("ij,ij->i", Pg, P))
    d[d == 0] = 1.0
    return K / d[:, None]


def per_vertex_distortion(Phi_x: np.ndarray, Phi_y: np.ndarray, evals_x: np.ndarray, evals_y: np.ndarray,
                          p2p_yx: np.ndarray, anchors: np.ndarray, kernel: Kernel | str = "gps", *,
                          block: int = 8192) -> np.ndarray:
    """Mean squared normalised-kernel discrepancy at every target vertex, (n_y,).

    Parameters
    ----------
    Phi_x, Phi_y : (n_x, k), (n_y, k) eigenfunctions
    evals_x, evals_y : (k,)
    p2p_yx : (n_y,) int
        The map's preimage of each target vertex.
    anchors : (a,) int
        Target vertices the kernels are compared against (e.g. 300 evenly spread).
    """
    kernel = parse_kernel(kernel)
    k = min(Phi_x.shape[1], Phi_y.shape[1])
    gx, gy = kernel.filter(evals_x[:k]), kernel.filter(evals_y[:k])
    p2p_yx = np.asarray(p2p_yx)
    Ay, Ax = Phi_y[anchors, :k], Phi_x[p2p_yx[anchors], :k]
    out = np.empty(Phi_y.shape[0])
    for a in range(0, Phi_y.shape[0], block):
        ky = _normalised_rows(Phi_y[a : a + block, :k], Ay, gy)
        kx = _normalised_rows(Phi_x[p2p_yx[a : a + block], :k], Ax, gx)
        out[a : a + block] = np.mean((ky - kx) ** 2, axis=1)
    return out
