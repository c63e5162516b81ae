"""Triangle meshes: reading, validation at the boundary, and a small cache.

:class:`Mesh` holds the source data ``(V, F)`` (read-only arrays) plus a
cache of derived quantities; all maths lives in functions.  Readers never let
native code see unvalidated data: OFF is parsed here, OBJ / PLY / STL by
meshio (pure Python), and the arrays are checked before anything else runs.
"""

from __future__ import annotations

import logging
import os
from functools import cached_property
from pathlib import Path

import numpy as np

from .errors import MeshError
from .validation import MeshReport, check_vertices_faces, inspect_topology

log = logging.getLogger(__name__)

__all__ = ["Mesh", "read_mesh", "write_off", "face_areas", "vertex_areas", "face_normals", "SUPPORTED_EXTENSIONS"]

SUPPORTED_EXTENSIONS = (".off", ".obj", ".ply", ".stl")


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

    Notes
    -----
    ``V`` and ``F`` are stored read-only: derived quantities are cached and
    would go stale if the data changed.  Make a new ``Mesh`` instead.
    """

    def __init__(self, V, F, *, name: str | None = None, path: str | os.PathLike | None = None):
        V, F = check_vertices_faces(V, F, path)
        V.setflags(write=False)
        F.setflags(write=False)
        self.V = V
        self.F = F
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


# ---------------------------------------------------------------- readers

def read_mesh(path: str | os.PathLike) -> Mesh:
    """Read a triangle mesh from an OFF, OBJ, PLY or STL file.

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
    if ext == ".off":
        V, F = _parse_off(data, path)
    else:
        V, F = _read_with_meshio(path, ext)
    return Mesh(V, F, path=path)


def _parse_off_fast(text: str) -> tuple[np.ndarray, np.ndarray] | None:
    """The common case in one vectorised pass (about 5x faster on 50k vertices):
    a plain ``OFF`` header, no comments, three coordinates per vertex line and
    triangles only.  ``None`` for anything else; the line parser then reads it
    (and words the error, if there is one)."""
    if "#" in text:
        return None
    tok = text.split()
    if len(tok) < 4 or tok[0] != "OFF":
        return None
    try:
        nv, nf = int(tok[1]), int(tok[2])
        int(tok[3])
    except ValueError:
        return None
    if nv <= 0 or nf <= 0 or len(tok) != 4 + 3 * nv + 4 * nf:
        return None
    try:
        V = np.array(tok[4 : 4 + 3 * nv], dtype=np.float64).reshape(nv, 3)
        F = np.array(tok[4 + 3 * nv :], dtype=np.int64).reshape(nf, 4)
    except (ValueError, OverflowError):
        return None
    if not np.all(F[:, 0] == 3):
        return None
    # the token count fits; the line layout must too (a 4-value vertex line beside a 2-index face would not)
    body = [ln for ln in text.splitlines() if ln.strip()]
    head = 2 if len(body[0].split()) == 1 else 1
    if len(body) != head + nv + nf or any(len(ln.split()) != 3 for ln in body[head : head + nv]):
        return None
    return V, F[:, 1:].copy()


def _parse_off(data: bytes, path) -> tuple[np.ndarray, np.ndarray]:
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        raise MeshError("not a text OFF file (binary OFF is not supported)", path) from None
    fast = _parse_off_fast(text)
    if fast is not None:
        return fast
    lines = [t for t in (ln.split("#", 1)[0].split() for ln in text.splitlines()) if t]
    if not lines:
        raise MeshError("the file is empty", path)
    head = lines[0]
    if head[0].upper().endswith("OFF"):
        if head[0].upper() != "OFF":
            raise MeshError(f"OFF variant {head[0]!r} is not supported (plain OFF only)", path)
        head = head[1:]
        li = 1
        if not head:
            if len(lines) < 2:
                raise MeshError("malformed OFF header: expected vertex, face and edge counts", path)
            head, li = lines[1], 2
    else:
        li = 1
    try:
        nv, nf = int(head[0]), int(head[1])
    except (IndexError, ValueError):
        raise MeshError("malformed OFF header: expected vertex, face and edge counts", path) from None
    if nv < 0 or nf < 0:
        raise MeshError(f"negative counts in the OFF header ({nv} vertices, {nf} faces)", path)
    vlines = lines[li : li + nv]
    flines = lines[li + nv : li + nv + nf]
    if len(vlines) < nv:
        raise MeshError(f"truncated: the header announces {nv} vertices, the file has {len(vlines)}", path)
    if len(flines) < nf:
        raise MeshError(f"truncated: the header announces {nf} faces, the file has {len(flines)}", path)
    if any(len(ln) < 3 for ln in vlines):
        bad = next(i for i, ln in enumerate(vlines) if len(ln) < 3)
        raise MeshError(f"vertex {bad}: fewer than 3 coordinates", path)
    try:
        V = np.array([ln[:3] for ln in vlines], dtype=np.float64)
    except (ValueError, OverflowError):
        raise MeshError("vertex coordinates are not all numbers (or a vertex line has fewer than 3)", path) from None
    if nf == 0:
        return V.reshape(-1, 3), np.zeros((0, 3), np.int64)
    V = V.reshape(nv, 3)
    if all(len(ln) == 4 and ln[0] == "3" for ln in flines):
        try:
            F = np.array(flines, dtype=np.int64)[:, 1:]
        except ValueError:
            raise MeshError("face indices are not all integers", path) from None
        return V, F
    tris: list[list[int]] = []
    for fi, ln in enumerate(flines):
        try:
            c = int(ln[0])
            idx = [int(t) for t in ln[1 : 1 + c]]
        except ValueError:
            raise MeshError(f"face {fi}: indices are not integers", path) from None
        if c < 3 or len(idx) < c:
            raise MeshError(f"face {fi}: malformed (declares {c} vertices, lists {len(idx)})", path)
        tris.extend([idx[0], idx[j], idx[j + 1]] for j in range(1, c - 1))
    if len(tris) > nf:
        log.info("%s: %d polygons fan-triangulated into %d triangles", path, nf, len(tris))
    return V, np.asarray(tris, dtype=np.int64).reshape(-1, 3)


def _read_with_meshio(path: Path, ext: str) -> tuple[np.ndarray, np.ndarray]:
    import warnings

    import meshio

    fmt = {".obj": "obj", ".ply": "ply", ".stl": "stl"}[ext]
    import contextlib
    import io

    try:
        # meshio prints its complaints and calls sys.exit on some malformed files: keep both in here
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            warnings.simplefilter("ignore")
            m = meshio.read(path, file_format=fmt)
    except SystemExit:
        raise MeshError(f"cannot parse as {fmt.upper()}", path) from None
    except Exception as exc:  # meshio raises many types on malformed files; all mean "not readable"
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise MeshError(f"cannot parse as {fmt.upper()}: {msg}", path) from None
    V = np.asarray(m.points)
    if V.ndim == 2 and V.shape[1] == 2:
        V = np.column_stack([V, np.zeros(len(V))])
    tris = []
    for block in m.cells:
        data = np.asarray(block.data)
        if block.type == "triangle":
            tris.append(data)
        elif block.type in ("quad", "polygon") or block.type.startswith("polygon"):
            c = data.shape[1]
            tris.extend(np.stack([data[:, 0], data[:, j], data[:, j + 1]], axis=1) for j in range(1, c - 1))
        elif block.type in ("vertex", "line"):
            continue
        else:
            raise MeshError(f"cells of type {block.type!r} are not surface polygons", path)
    if not tris:
        raise MeshError("the file has no faces", path)
    return V, np.concatenate(tris)


def write_off(path: str | os.PathLike, V: np.ndarray, F: np.ndarray) -> None:
    """Write an OFF file atomically."""
    from .io import atomic_write_text

    lines = ["OFF", f"{len(V)} {len(F)} 0"]
    lines += [f"{x:.9g} {y:.9g} {z:.9g}" for x, y, z in np.asarray(V, float)]
    lines += [f"3 {a} {b} {c}" for a, b, c in np.asarray(F, np.int64)]
    atomic_write_text(path, "\n".join(lines) + "\n")
