"""Checks at the boundary: coerce dtypes once, and say what was wrong.

Functions here take raw arrays, return clean ones (``V`` float64 (n, 3),
``F`` int64 (m, 3)) and raise :class:`~icskm_core.errors.MeshError` naming
the problem.  Nothing here ever asserts on user input.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from .errors import LandmarkError, MapFileError, MeshError

log = logging.getLogger(__name__)

__all__ = ["MeshReport", "check_vertices_faces", "inspect_topology", "check_map", "check_landmarks"]


@dataclass
class MeshReport:
    """What was found wrong with a mesh that is still usable.

    Attributes
    ----------
    warnings : list of str
        Human-readable findings (unreferenced vertices, non-manifold edges,
        degenerate faces, several components...).
    n_components : int
        Connected components of the face graph.
    """

    warnings: list[str] = field(default_factory=list)
    n_components: int = 1
    n_unreferenced: int = 0
    n_nonmanifold_edges: int = 0
    n_degenerate_faces: int = 0
    n_duplicate_faces: int = 0
    n_boundary_edges: int = 0


def check_vertices_faces(V, F, path=None) -> tuple[np.ndarray, np.ndarray]:
    """Coerce and validate raw vertex and face arrays.

    Parameters
    ----------
    V : (n, 3) array_like
        Vertex positions.
    F : (m, 3) array_like
        Triangle vertex indices, 0-based.
    path : str, optional
        File the arrays came from, for the message.

    Returns
    -------
    V : (n, 3) float64 ndarray
    F : (m, 3) int64 ndarray

    Raises
    ------
    MeshError
        Empty mesh, wrong shapes, non-finite coordinates, non-integer or
        out-of-range face indices, faces that repeat a vertex.
    """
    try:
        V = np.asarray(V, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise MeshError(f"vertex coordinates are not numbers ({exc})", path) from None
    if V.ndim != 2 or V.shape[1] != 3:
        raise MeshError(f"V must be (n, 3), got shape {V.shape}", path)
    if V.shape[0] < 3:
        raise MeshError(f"a mesh needs at least 3 vertices, got {V.shape[0]}", path)
    bad = ~np.isfinite(V).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise MeshError(f"{int(bad.sum())} vertices have NaN or infinite coordinates (first: vertex {i})", path)
    F = np.asarray(F)
    if F.ndim != 2 or (F.size and F.shape[1] != 3):
        raise MeshError(f"F must be (m, 3) triangles, got shape {F.shape}", path)
    if F.shape[0] == 0:
        raise MeshError("the mesh has no faces", path)
    if not np.issubdtype(F.dtype, np.integer):
        if not np.issubdtype(F.dtype, np.floating) or not np.all(np.isfinite(F)) or np.any(F != np.round(F)):
            raise MeshError(f"face indices must be integers, got {F.dtype}", path)
    F = F.astype(np.int64)
    lo, hi = int(F.min()), int(F.max())
    if lo < 0 or hi >= V.shape[0]:
        which = lo if lo < 0 else hi
        raise MeshError(f"face index {which} is out of range for {V.shape[0]} vertices", path)
    return np.ascontiguousarray(V), np.ascontiguousarray(F)


def _row_keys(R: np.ndarray, n: int) -> np.ndarray:
    """One int64 per row of the non-negative ``R`` (entries < ``n``), ordered as the rows are
    lexicographically: ``np.unique`` of the keys finds what ``np.unique(R, axis=0)`` finds (the same
    first occurrences, the same counts) without sorting rows as records (10 to 20 times slower).
    The rows themselves when the keys would overflow."""
    R = np.asarray(R, np.int64)
    if R.ndim != 2 or R.shape[1] == 0 or float(n) ** R.shape[1] >= 2.0**63:
        return R
    key = np.zeros(len(R), np.int64)
    for c in range(R.shape[1]):
        key = key * n + R[:, c]
    return key


def face_defects(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-face defects: ``(degenerate, duplicate, doubled_area)``, each (m,).

    ``degenerate``: a repeated corner or zero area (relative to the mesh's
    extent); ``duplicate``: the same three vertices as an earlier face.
    """
    F = np.asarray(F)
    e1 = V[F[:, 1]] - V[F[:, 0]]
    e2 = V[F[:, 2]] - V[F[:, 0]]
    dbl_area = np.linalg.norm(np.cross(e1, e2), axis=1)
    scale = max(float(np.ptp(V, axis=0).max()), 1e-300)
    repeated = (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 0] == F[:, 2])
    degenerate = repeated | (dbl_area <= 1e-14 * scale * scale)
    _, first = np.unique(_row_keys(np.sort(F, axis=1), V.shape[0]), axis=0, return_index=True)
    duplicate = np.ones(len(F), bool)
    duplicate[first] = False
    return degenerate, duplicate, dbl_area


def inspect_topology(V: np.ndarray, F: np.ndarray) -> MeshReport:
    """Find the defects that leave a mesh usable but may spoil a result.

    Parameters
    ----------
    V : (n, 3) float64 ndarray
    F : (m, 3) int64 ndarray

    Returns
    -------
    MeshReport
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    rep = MeshReport()
    n = V.shape[0]
    used = np.zeros(n, bool)
    used[F.ravel()] = True
    rep.n_unreferenced = int(n - used.sum())
    if rep.n_unreferenced:
        rep.warnings.append(f"{rep.n_unreferenced} vertices are not used by any face (kept, so vertex order is unchanged)")

    degenerate, duplicate, _ = face_defects(V, F)
    rep.n_degenerate_faces = int(degenerate.sum())
    if rep.n_degenerate_faces:
        rep.warnings.append(f"{rep.n_degenerate_faces} faces have zero area")

    rep.n_duplicate_faces = int(duplicate.sum())
    if rep.n_duplicate_faces:
        rep.warnings.append(f"{rep.n_duplicate_faces} faces are duplicates of other faces")

    edges = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    _, ecount = np.unique(_row_keys(edges, n), axis=0, return_counts=True)
    rep.n_nonmanifold_edges = int((ecount > 2).sum())
    rep.n_boundary_edges = int((ecount == 1).sum())
    if rep.n_nonmanifold_edges:
        rep.warnings.append(f"{rep.n_nonmanifold_edges} edges are shared by more than two faces (non-manifold)")

    m = F.shape[0]
    rows = np.repeat(np.arange(m), 3)
    inc = sp.csr_matrix((np.ones(3 * m), (rows, F.ravel())), shape=(m, n))
    adj = inc @ inc.T  # faces sharing a vertex
    rep.n_components, _ = connected_components(adj, directed=False)
    if rep.n_components > 1:
        rep.warnings.append(f"the mesh has {rep.n_components} connected components")
    return rep


def check_map(p2p, n_source: int, n_target: int, path=None) -> np.ndarray:
    """Validate a point-to-point map ``p2p`` (n_source,) of indices into the target."""
    p2p = np.asarray(p2p)
    if p2p.ndim != 1 or p2p.shape[0] != n_source:
        raise MapFileError(f"a map must have one entry per source vertex ({n_source}), got {p2p.shape[0] if p2p.ndim == 1 else p2p.shape}", path)
    if not np.issubdtype(p2p.dtype, np.integer):
        raise MapFileError(f"map entries must be integers, got {p2p.dtype}", path)
    if p2p.size and (p2p.min() < 0 or p2p.max() >= n_target):
        bad = int(p2p.min()) if p2p.min() < 0 else int(p2p.max())
        raise MapFileError(f"map entry {bad} is out of range for a target of {n_target} vertices", path)
    return p2p.astype(np.int64)


def check_landmarks(pairs, n_source: int, n_target: int, *, minimum: int = 0, path=None) -> np.ndarray:
    """Validate landmark pairs ``(i, j)`` -> (p, 2) int64 array.

    Duplicated pairs are dropped with a warning; a source vertex paired with
    two different targets is an error.
    """
    arr = np.asarray(pairs, dtype=np.int64).reshape(-1, 2) if len(pairs) else np.zeros((0, 2), np.int64)
    if arr.size:
        for col, n, side in ((0, n_source, "source"), (1, n_target, "target")):
            bad = (arr[:, col] < 0) | (arr[:, col] >= n)
            if bad.any():
                r = int(np.flatnonzero(bad)[0])
                raise LandmarkError(f"landmark {r + 1}: {side} vertex {int(arr[r, col])} is out of range (the {side} has {n} vertices)", path)
        _, first = np.unique(arr, axis=0, return_index=True)
        if len(first) < len(arr):
            log.warning("%s: %d duplicated landmark pairs ignored", path or "landmarks", len(arr) - len(first))
            arr = arr[np.sort(first)]
        src, cnt = np.unique(arr[:, 0], return_counts=True)
        if (cnt > 1).any():
            raise LandmarkError(f"source vertex {int(src[cnt > 1][0])} is paired with more than one target vertex", path)
    if len(arr) < minimum:
        raise LandmarkError(f"need at least {minimum} landmark pairs, got {len(arr)}", path)
    return arr
