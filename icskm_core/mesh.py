"""Triangle meshes: reading, validation at the boundary, and a small cache.

:class:`Mesh` holds the source data ``(V, F)`` (read-only arrays) plus a
cache of derived quantities; all maths lives in functions.  Readers never let
native code see unvalidated data: files are parsed in Python
(:mod:`icskm_core.readers`: OFF variants here, OBJ / PLY / STL by meshio),
and the arrays are checked before anything else runs.
"""

from __future__ import annotations

import logging
import os
from functools import cached_property
from pathlib import Path

import numpy as np

from .errors import MeshError
from .readers import SUPPORTED_EXTENSIONS, read_arrays
from .validation import MeshReport, check_vertices_faces, inspect_topology

log = logging.getLogger(__name__)

__all__ = ["Mesh", "read_mesh", "write_off", "face_areas", "vertex_areas", "face_normals", "SUPPORTED_EXTENSIONS"]



def face_areas(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Area of each triangle, (m,) float64."""
    return 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)


def vertex_areas(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Barycentric (one third of incident face areas) vertex areas, (n,) float64."""
    a = face_areas(V, F) / 3.0
    return np.bincount(F.ravel(), weights=np.repeat(a, 3), minlength=V.shape[0])


def face_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Unit normals of the triangles, (m, 3); zero for degenerate faces."""
    N = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    nrm = np.linalg.norm(N, axis=1, keepdims=True)
    return np.divide(N, nrm, out=np.zeros_like(N), where=nrm > 0)


class Mesh:
    """A validated triangle mesh.

    Parameters
    ----------
    V : (n, 3) array_like
        Vertex positions.
    F : (m, 3) array_like
        Triangles, 0-based indices into ``V``.
    name : str, optional
        Display name (file stem by default).
    path : str, optional
        File the mesh was read from.
    colors : (n, 3) array_like in [0, 1], optional
        Per-vertex colours the file carried (COFF, PLY ``red/green/blue``).
    uv : (n, 2) array_like, optional
        Per-vertex texture coordinates the file carried (OBJ ``vt``, STOFF).
        Either is dropped, with a log line, when its shape does not fit.

    Notes
    -----
    ``V`` and ``F`` are stored read-only: derived quantities are cached and
    would go stale if the data changed.  Make a new ``Mesh`` instead.
    """

    def __init__(self, V, F, *, name: str | None = None, path: str | os.PathLike | None = None,
                 colors=None, uv=None):
        V, F = check_vertices_faces(V, F, path)
        V.setflags(write=False)
        F.setflags(write=False)
        self.V = V
        self.F = F
        self.colors = _vertex_attribute(colors, (V.shape[0], 3), "colours", path)
        self.uv = _vertex_attribute(uv, (V.shape[0], 2), "texture coordinates", path)
        self.path = None if path is None else str(path)
        self.name = name or (Path(path).stem if path else "mesh")

    def __repr__(self) -> str:
        return f"Mesh({self.name!r}, n_vertices={self.n_vertices}, n_faces={self.n_faces})"

    @property
    def n_vertices(self) -> int:
        return self.V.shape[0]

    @property
    def n_faces(self) -> int:
        return self.F.shape[0]

    @cached_property
    def report(self) -> MeshReport:
        """Topology findings (see :func:`~icskm_core.validation.inspect_topology`)."""
        return inspect_topology(self.V, self.F)

    @cached_property
    def area(self) -> float:
        """Total surface area."""
        return float(face_areas(self.V, self.F).sum())

    @cached_property
    def vertex_areas(self) -> np.ndarray:
        """Barycentric vertex areas, (n,)."""
        return vertex_areas(self.V, self.F)

    @cached_property
    def face_normals(self) -> np.ndarray:
        """Unit face normals, (m, 3)."""
        return face_normals(self.V, self.F)

    @cached_property
    def vertex_normals(self) -> np.ndarray:
        """Area-weighted unit vertex normals, (n, 3)."""
        N = np.cross(self.V[self.F[:, 1]] - self.V[self.F[:, 0]], self.V[self.F[:, 2]] - self.V[self.F[:, 0]])
        vn = np.zeros_like(self.V)
        for c in range(3):
            np.add.at(vn, self.F[:, c], N)
        nrm = np.linalg.norm(vn, axis=1, keepdims=True)
        return np.divide(vn, nrm, out=np.zeros_like(vn), where=nrm > 0)

    @cached_property
    def fingerprint(self) -> str:
        """A hash of ``(V, F)``: equal meshes have equal fingerprints."""
        import hashlib

        h = hashlib.sha256()
        h.update(np.asarray(self.V.shape, np.int64).tobytes())
        h.update(self.V.tobytes())
        h.update(self.F.tobytes())
        return h.hexdigest()[:32]

    def check_usable(self) -> None:
        """Log the topology warnings; raise if the mesh cannot be matched.

        Raises
        ------
        MeshError
            If every face is degenerate (no surface to compute a spectrum on).
        """
        rep = self.report
        if self.area <= 0 or rep.n_degenerate_faces == self.n_faces:
            raise MeshError("the mesh has zero surface area (every face is degenerate)", self.path)
        for w in rep.warnings:
            log.warning("%s: %s", self.path or self.name, w)


def _vertex_attribute(a, shape: tuple, what: str, path) -> np.ndarray | None:
    """A per-vertex array of ``shape`` (read-only float64), or None (logged) when it does not fit."""
    if a is None:
        return None
    a = np.asarray(a, dtype=np.float64)
    if a.shape != shape or not np.all(np.isfinite(a)):
        log.info("%s: per-vertex %s of shape %s ignored (expected %s, finite)", path or "mesh", what, a.shape, shape)
        return None
    a.setflags(write=False)
    return a


# ---------------------------------------------------------------- readers

def read_mesh(path: str | os.PathLike) -> Mesh:
    """Read a triangle mesh from an OFF, OBJ, PLY or STL file.

    OFF may be any of the Geomview variants (``NOFF``, ``COFF``, ``CNOFF``,
    ``STOFF``..., ``OFF BINARY``; :mod:`icskm_core.readers`).  Per-vertex
    colours (COFF, PLY) and texture coordinates (OBJ ``vt``, STOFF) are kept
    in ``mesh.colors`` and ``mesh.uv``; normals are ignored.
    Vertex order is kept exactly (ground truth depends on it).  Polygons are
    fan-triangulated.  Topology problems that leave the mesh usable are in
    ``mesh.report`` and are logged when the mesh is used.

    Raises
    ------
    MeshError
        Missing or unreadable file, unknown extension, malformed content, or
        arrays that fail :func:`~icskm_core.validation.check_vertices_faces`.
    """
    path = Path(path)
    if not path.exists():
        raise MeshError("no such file", path)
    if path.is_dir():
        raise MeshError("is a folder, not a mesh file", path)
    ext = path.suffix.lower()
    if ext not in SUPPORTED_EXTENSIONS:
        raise MeshError(f"unsupported mesh format {ext or '(no extension)'}; use one of {', '.join(SUPPORTED_EXTENSIONS)}", path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise MeshError(f"cannot read the file ({exc.strerror})", path) from None
    if not data.strip():
        raise MeshError("the file is empty", path)
    d = read_arrays(path, data)
    return Mesh(d.V, d.F, path=path, colors=d.colors, uv=d.uv)


def write_off(path: str | os.PathLike, V: np.ndarray, F: np.ndarray) -> None:
    """Write an OFF file atomically."""
    from .io import atomic_write_text

    lines = ["OFF", f"{len(V)} {len(F)} 0"]
    lines += [f"{x:.9g} {y:.9g} {z:.9g}" for x, y, z in np.asarray(V, float)]
    lines += [f"3 {a} {b} {c}" for a, b, c in np.asarray(F, np.int64)]
    atomic_write_text(path, "\n".join(lines) + "\n")
