"""Where a map is likely wrong, with no ground truth.

:class:`LocalStretch` (the studio's quality view): how much the map changes
distances between nearby target vertices, in relative units (0: the
neighbourhood is carried rigidly; 1: distances double or collapse).

:func:`per_vertex_distortion`: the paper's Eq. 2, localised: at a target
vertex y with preimage x = phi^-1(y), compare the normalised kernel rows
``kY(y, a)`` and ``kX(x, x_a)`` over a fixed set of anchor vertices ``a``
of the target (and their preimages ``x_a``).
"""

from __future__ import annotations

import numpy as np

from .kernels import Kernel, parse_kernel

__all__ = ["per_vertex_distortion", "LocalStretch"]


class LocalStretch:
    """Per target vertex, the map's relative change of distances to a few nearby vertices.

    Each target vertex ``y`` gets up to ``PARTNERS`` partners ``y'`` at a distance between
    ``RADIUS / 2`` and ``RADIUS`` (units of sqrt(area), chosen once); for a map with preimages
    ``p2p_yx`` the stretch at ``y`` is ``mean |d_X(x, x') - d_Y(y, y')| / mean d_Y(y, y')`` with
    ``x = p2p_yx[y]``, distances Euclidean and scaled by each shape's sqrt(area).  Near-isometric
    shapes mapped right stay near 0 whatever their triangulations; a jump of the map (a limb sent
    to another, a flip) shows as values near or above 1.  It costs two gathers per frame.

    ``RADIUS`` = 0.08 was chosen by the area under the ROC curve of the stretch for vertices mapped
    over 0.05 away (``benchmarks/quality_map.py``): every leave-one-class-out fold picked 0.08 of
    0.06-0.24.  The stretch sees where a map tears or jumps; a region carried whole to the wrong place
    (a mirrored limb) stretches only at its border.
    """

    RADIUS = 0.08
    PARTNERS = 6

    @property
    def pool(self) -> int:
        """Partners are drawn among this many random target vertices, about RADIUS / 2 apart, so that
        the choice does not depend on the mesh's resolution."""
        return int(np.ceil(4 / self.RADIUS**2))

    def __init__(self, V_y: np.ndarray, area_y: float, *, seed: int = 0):
        from scipy.spatial import cKDTree

        V_y = np.asarray(V_y, float)
        self.scale_y = float(np.sqrt(area_y))
        r = self.RADIUS * self.scale_y
        rng = np.random.default_rng(seed)
        pool = rng.choice(len(V_y), size=min(self.pool, len(V_y)), replace=False)
        d, j = cKDTree(V_y[pool]).query(V_y, k=min(32, len(pool)), distance_upper_bound=r)
        d, j = d.reshape(len(V_y), -1), j.reshape(len(V_y), -1)
        ok = np.isfinite(d) & (d >= r / 3)
        key = np.where(ok, rng.random(d.shape), -1.0)  # a random choice among the partners in range
        pick = np.argsort(-key, axis=1)[:, : self.PARTNERS]
        rows = np.arange(len(V_y))[:, None]
        self.valid = ok[rows, pick]
        self.partners = np.where(self.valid, pool[np.minimum(j[rows, pick], len(pool) - 1)], -1)
        self.d_y = np.where(self.valid, d[rows, pick], 0.0) / self.scale_y

    def __call__(self, V_x: np.ndarray, area_x: float, p2p_yx: np.ndarray) -> np.ndarray:
        """The stretch at every target vertex, (n_y,); 0 where a vertex has no partner in range."""
        p2p_yx = np.asarray(p2p_yx)
        V_x = np.asarray(V_x, float)
        img = V_x[p2p_yx]
        other = img[np.where(self.valid, self.partners, 0)]
        d_x = np.linalg.norm(other - img[:, None, :], axis=2) / float(np.sqrt(area_x))
        num = np.sum(np.abs(d_x - self.d_y) * self.valid, axis=1)
        den = np.sum(self.d_y, axis=1)
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)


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
