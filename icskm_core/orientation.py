"""Does a map keep orientation?  Scores shared by the initialisation, the
restarts, the symmetry self-map and the confidence.

:class:`OrientationProbe` fits the map's Jacobian over small
neighbourhoods and reports the mean sign of its determinant (+1 keeps
orientation, -1 is a mirror image).  :func:`quantile_distance` compares the
value distributions of two functions (the sign test of eigenfunctions).
"""

from __future__ import annotations

import numpy as np

__all__ = ["CONFIDENT", "OrientationProbe", "quantile_distance"]

CONFIDENT = 0.5  # an orientation score at or above this: the map clearly keeps orientation


def quantile_distance(f: np.ndarray, mass: np.ndarray, g: np.ndarray, mass_g: np.ndarray, q: np.ndarray) -> float:
    """L1 distance between the area-weighted quantile functions of f and g."""
    def quant(v, w):
        o = np.argsort(v)
        c = np.cumsum(w[o])
        c /= c[-1]
        return np.interp(q, c, v[o])

    return float(np.abs(quant(f, mass) - quant(g, mass_g)).mean())


def _tangent_frames(N: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangent vectors per normal, (n, 3) each."""
    a = np.where(np.abs(N[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    e1 = np.cross(N, a)
    with np.errstate(invalid="ignore", divide="ignore"):  # a zero normal gives NaN: callers skip it
        e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    return e1, np.cross(N, e1)


class OrientationProbe:
    """How well a map preserves orientation, robust to a noisy map.

    At ``n_centres`` evenly spread source vertices the map's Jacobian is
    fitted by least squares over the vertices within ``radius`` (in units of
    sqrt(area)), between tangent planes of source and target; the score is
    the mean sign of its determinant: +1 for an orientation-preserving map,
    -1 for its mirror image.  Triangle-by-triangle tests are dominated by
    the noise of a coarse map; a neighbourhood fit is not.

    Only the vertices in :attr:`rows` need their images.
    """

    def __init__(self, mesh_x, *, n_centres: int = 200, radius: float = 0.04, per_centre: int = 24, seed: int = 0):
        from scipy.spatial import cKDTree

        from .geodesic import farthest_point_sampling

        rng = np.random.default_rng(seed)
        Vx = np.asarray(mesh_x.V) / np.sqrt(mesh_x.area)
        F = np.asarray(mesh_x.F)
        edge = float(np.median(np.linalg.norm(Vx[F[:, 0]] - Vx[F[:, 1]], axis=1)))
        radius = max(radius, 2.5 * edge)  # coarse meshes: enough neighbours for a fit
        ok = np.flatnonzero(np.linalg.norm(np.asarray(mesh_x.vertex_normals), axis=1) > 0.5)  # on the surface
        centres = ok[farthest_point_sampling(Vx[ok], n_centres)]
        tree = cKDTree(Vx[ok])
        nbrs = []
        for c, nb in zip(centres, tree.query_ball_point(Vx[centres], radius)):
            nb = ok[nb]
            nb = nb[nb != c].astype(np.int64)
            if len(nb) > per_centre:
                nb = rng.choice(nb, per_centre, replace=False)
            nbrs.append(nb)
        keep = [i for i, nb in enumerate(nbrs) if len(nb) >= 4]
        self.centres = centres[keep]
        self.nbrs = [nbrs[i] for i in keep]
        self.rows = np.unique(np.concatenate([self.centres] + self.nbrs))
        e1, e2 = _tangent_frames(np.asarray(mesh_x.vertex_normals)[self.centres])
        self._A = [np.stack([(Vx[nb] - Vx[c]) @ a, (Vx[nb] - Vx[c]) @ b], 1) for c, nb, a, b in zip(self.centres, self.nbrs, e1, e2)]
        # the same, padded to one (centres, neighbours, 2) array for the batched score: padding rows are zero
        n_max = max((len(nb) for nb in self.nbrs), default=0)
        self._A_pad = np.zeros((len(self.centres), n_max, 2))
        self._nb_pos = np.zeros((len(self.centres), n_max), np.int64)  # positions in rows (padding: the centre's)
        self._centre_pos = np.searchsorted(self.rows, self.centres)
        self._nb_pos[:] = self._centre_pos[:, None]
        for i, (A, nb) in enumerate(zip(self._A, self.nbrs)):
            self._A_pad[i, : len(nb)] = A
            self._nb_pos[i, : len(nb)] = np.searchsorted(self.rows, nb)
        AtA = np.einsum("cni,cnj->cij", self._A_pad, self._A_pad)
        # a fit whose neighbourhood is nearly flat in one direction is left to least squares (see score)
        self._well_posed = _det2(AtA) > _SURE * np.einsum("cij,cij->c", AtA, AtA)

    def score(self, mesh_y, image: np.ndarray) -> float:
        """Mean sign of the Jacobian determinant; ``image[i]`` is the target vertex of ``rows[i]``.

        The least-squares Jacobian is ``J = (A^T A)^-1 A^T B``, and ``A^T A`` is positive definite, so
        ``sign(det J) = sign(det(A^T B))``: every fit is read at once from its 2 x 2 matrix ``A^T B``.  Where
        that sign is not sure in floating point (a determinant within ``_SURE`` of zero relative to the
        matrix, as when a neighbourhood's images fall on a line or on one vertex, or a neighbourhood that
        is nearly flat in one direction), that fit is solved by least squares as before, so the score is
        the same number either way (``tests/core/test_orientation.py``)."""
        if len(self.centres) == 0:
            return 0.0
        image = np.asarray(image)
        Vy = np.asarray(mesh_y.V) / np.sqrt(mesh_y.area)
        yc = image[self._centre_pos]
        f1, f2 = _tangent_frames(np.asarray(mesh_y.vertex_normals)[yc])
        d = Vy[image[self._nb_pos]] - Vy[yc][:, None, :]  # (centres, neighbours, 3); padding rows are zero
        B = np.stack([np.einsum("cnk,ck->cn", d, f1), np.einsum("cnk,ck->cn", d, f2)], axis=2)
        finite = np.isfinite(B).all(axis=(1, 2))  # an image without a normal (off the surface the spectrum covers)
        M = np.einsum("cni,cnj->cij", self._A_pad, np.where(finite[:, None, None], B, 0.0))
        det = _det2(M)
        signs = np.sign(det)
        unsure = finite & ~(self._well_posed & (np.abs(det) > _SURE * np.einsum("cij,cij->c", M, M)))
        for i in np.flatnonzero(unsure):  # the fit as least squares, its B formed as the loop of old formed it
            e = Vy[image[self._nb_pos[i, : len(self.nbrs[i])]]] - Vy[yc[i]]
            J = np.linalg.lstsq(self._A[i], np.stack([e @ f1[i], e @ f2[i]], 1), rcond=None)[0]
            signs[i] = np.sign(np.linalg.det(J))
        return float(np.mean(signs[finite])) if finite.any() else 0.0


#: a 2 x 2 determinant this small relative to the squared norm of its matrix has no sure sign in floating point
_SURE = 1e-6


def _det2(M: np.ndarray) -> np.ndarray:
    """Determinants of a stack of 2 x 2 matrices."""
    return M[:, 0, 0] * M[:, 1, 1] - M[:, 0, 1] * M[:, 1, 0]
