"""Geodesic distances: heat method (default) and exact (MMP).

Heat method: potpourri3d's ``MeshHeatMethodDistanceSolver`` (Crane et al.),
which prefactors once per mesh and then costs one sparse solve per source.
Exact: libigl's ``exact_geodesic`` (Mitchell-Mount-Papadimitriou), slower by
two to three orders of magnitude on large meshes.
"""

from __future__ import annotations

import numpy as np

__all__ = ["DistanceSolver", "AnchorBound", "farthest_point_sampling"]


class DistanceSolver:
    """Geodesic distances from vertices of one mesh.

    Parameters
    ----------
    V : (n, 3) float64 ndarray
    F : (m, 3) int64 ndarray
    method : {"heat", "exact"}
    """

    def __init__(self, V: np.ndarray, F: np.ndarray, method: str = "heat"):
        if method not in ("heat", "exact"):
            raise ValueError(f"method must be 'heat' or 'exact', got {method!r}")
        self.method = method
        V, F = np.asarray(V, float), np.asarray(F, np.int64)
        # geometry-central refuses unreferenced vertices, and zero-area or repeated faces
        # carry no metric: solve on the clean surface, let the other vertices take their
        # nearest surface vertex's distances (vertex numbering is unchanged for callers)
        from .validation import face_defects

        degenerate, duplicate, _ = face_defects(V, F)
        F = F[~(degenerate | duplicate)]
        used = np.unique(F)
        n = len(V)
        self._to_sub = np.arange(n)
        if len(used) < n:
            from scipy.spatial import cKDTree

            remap = np.full(n, -1, np.int64)
            remap[used] = np.arange(len(used))
            near = cKDTree(V[used]).query(V)[1]
            self._to_sub = np.where(remap >= 0, remap, near)
            V, F = V[used], remap[F]
        self.V, self.F = V, F
        self._heat = None
        if method == "heat":
            import potpourri3d as pp3d

            self._heat = pp3d.MeshHeatMethodDistanceSolver(V, F)

    def _sub(self, i) -> int:
        return int(self._to_sub[int(i)])

    def _full(self, d_sub: np.ndarray) -> np.ndarray:
        return np.asarray(d_sub)[self._to_sub]

    def from_vertex(self, i: int) -> np.ndarray:
        """Distances from vertex ``i`` to every vertex, (n,)."""
        if self._heat is not None:
            return self._full(self._heat.compute_distance(self._sub(i)))
        import igl

        e = np.array([], dtype=np.int64)
        return self._full(igl.exact_geodesic(self.V, self.F, np.array([self._sub(i)]), e, np.arange(len(self.V)), e))

    def from_vertices(self, sources) -> np.ndarray:
        """Distance to the nearest of several source vertices, (n,)."""
        sub = np.unique(self._to_sub[np.asarray(sources, np.int64)])
        if self._heat is not None:
            return self._full(self._heat.compute_distance_multisource(sub.tolist()))
        import igl

        e = np.array([], dtype=np.int64)
        return self._full(igl.exact_geodesic(self.V, self.F, sub, e, np.arange(len(self.V)), e))

    def between(self, sources: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """``d(sources[i], targets[i])`` for each i, (p,)."""
        sources = self._to_sub[np.asarray(sources, np.int64)]
        targets = self._to_sub[np.asarray(targets, np.int64)]
        out = np.empty(len(sources))
        if self._heat is None:
            import igl

            e = np.array([], dtype=np.int64)
            for i, (s, t) in enumerate(zip(sources, targets)):
                out[i] = 0.0 if s == t else float(igl.exact_geodesic(self.V, self.F, np.array([s]), e, np.array([t]), e)[0])
            return out
        # one solve per distinct source
        for s in np.unique(sources):
            sel = sources == s
            if np.all(targets[sel] == s):
                out[sel] = 0.0
                continue
            d = self._heat.compute_distance(int(s))
            out[sel] = d[targets[sel]]
        out[sources == targets] = 0.0
        return out


class AnchorBound:
    """Geodesic distance between many vertex pairs at once, from below.

    Distances from ``n_anchors`` evenly spread anchors are computed once (one
    heat solve each).  For a pair (a, b) both the Euclidean distance and
    ``max_l |D_l(a) - D_l(b)|`` (the triangle inequality through anchor l)
    are lower bounds of the geodesic distance; their maximum is returned.
    The first is tight for nearby points on a smooth surface, the second when
    some anchor lies behind one point as seen from the other (far points,
    and parts that touch in space but are far apart on the surface, where
    the Euclidean distance alone says "near").  One query of n pairs costs
    O(n * n_anchors), no solve: fast enough for every iteration of a run.
    How close it comes to the heat-method distance is measured in
    ``benchmarks/error_map_bound.py``.

    Parameters
    ----------
    V : (n, 3) float64 ndarray
    F : (m, 3) int64 ndarray
    n_anchors : int
    """

    def __init__(self, V: np.ndarray, F: np.ndarray, n_anchors: int = 256):
        self.V = np.asarray(V, float)
        solver = DistanceSolver(self.V, F)
        n_anchors = min(n_anchors, len(self.V))
        # anchors by Euclidean farthest-point sampling (a geodesic one would cost n_anchors more solves)
        self.anchors = farthest_point_sampling(self.V, n_anchors)
        self.D = np.empty((len(self.V), n_anchors), np.float32)  # (n, L): row-wise for the pair lookups
        for j, a in enumerate(self.anchors):
            self.D[:, j] = solver.from_vertex(int(a))

    def between(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Lower bound of ``d(a[i], b[i])`` for each i, (p,) float64."""
        a, b = np.asarray(a, np.int64), np.asarray(b, np.int64)
        out = np.linalg.norm(self.V[a] - self.V[b], axis=1)
        step = max(1, (1 << 22) // max(1, self.D.shape[1]))  # bounded temporaries: 4M floats at a time
        for i in range(0, len(a), step):
            sl = slice(i, i + step)
            bound = np.abs(self.D[a[sl]] - self.D[b[sl]]).max(axis=1)
            np.maximum(out[sl], bound, out=out[sl])
        return out


def farthest_point_sampling(V: np.ndarray, n: int, *, start: int = 0, F: np.ndarray | None = None) -> np.ndarray:
    """``n`` evenly spread vertices (deterministic farthest-point sampling).

    Uses Euclidean distances in R^3, or geodesic (heat method) when ``F`` is
    given.

    Returns
    -------
    (n,) int64 ndarray
    """
    V = np.asarray(V, float)
    n = min(n, len(V))
    idx = np.empty(n, np.int64)
    idx[0] = start
    solver = DistanceSolver(V, F) if F is not None else None
    dist = np.full(len(V), np.inf)
    # np.linalg.norm(V - p, axis=1) summed column by column (a reduction over rows of three is slow):
    # the same three squares added in the same order, so the same distances
    cols = None if solver else np.ascontiguousarray(V.T)
    for i in range(1, n):
        if solver:
            d = solver.from_vertex(idx[i - 1])
        else:
            p = V[idx[i - 1]]
            d = np.square(cols[0] - p[0])
            for c in range(1, len(p)):
                d += np.square(cols[c] - p[c])
            d = np.sqrt(d)
        np.minimum(dist, d, out=dist)
        idx[i] = int(np.argmax(dist))
    return idx
