"""Mesh files to raw arrays: OFF in all its common variants, OBJ, PLY, STL.

:func:`read_arrays` returns a :class:`MeshData` (positions, triangles and
whatever per-vertex data the file carries that the project can use: colours,
texture coordinates).  Nothing here validates the arrays beyond their
layout; :class:`~icskm_core.mesh.Mesh` does that.

OFF follows the Geomview specification (what MeshLab and libigl read):
an optional ``[ST][C][N]OFF`` header (texture coordinates, colour and
normal per vertex, in the order coordinates, normal, colour, texture on
each vertex line), ``OFF BINARY`` (big-endian int32 counts and float32
values), ``#`` comments and blank lines anywhere, polygons fan-triangulated
and face colours after the indices ignored.  ``4OFF`` and ``nOFF`` (points
of other dimensions) are refused by name.  OBJ is parsed here too
(:func:`parse_obj`); PLY and STL go through meshio.
"""

from __future__ import annotations

import logging
import re
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import MeshError

log = logging.getLogger(__name__)

__all__ = ["MeshData", "read_arrays", "parse_off", "SUPPORTED_EXTENSIONS"]

SUPPORTED_EXTENSIONS = (".off", ".obj", ".ply", ".stl")

_OFF_HEADER = re.compile(r"^(ST)?(C)?(N)?(4)?(n)?OFF$")


@dataclass(frozen=True)
class MeshData:
    """What a file holds, before validation.

    Attributes
    ----------
    V : (n, 3) float ndarray
    F : (m, 3) int ndarray
    colors : (n, 3) float ndarray in [0, 1], or None
    uv : (n, 2) float ndarray, or None
        One texture coordinate per vertex (the first corner's, where a file
        gives them per face corner).
    """

    V: np.ndarray
    F: np.ndarray
    colors: np.ndarray | None = None
    uv: np.ndarray | None = None


def read_arrays(path: Path, data: bytes) -> MeshData:
    """Parse the bytes of ``path`` by its extension (lower case, one of
    :data:`SUPPORTED_EXTENSIONS`)."""
    ext = path.suffix.lower()
    if ext == ".off":
        return parse_off(data, path)
    if ext == ".obj":
        return parse_obj(data, path)
    return _read_with_meshio(path, ext)


# ---------------------------------------------------------------- OFF

@dataclass(frozen=True)
class _OffLayout:
    normals: bool
    color: bool
    texture: bool

    def fixed_width(self) -> int:
        """Values on a vertex line other than the colour's."""
        return 3 + 3 * self.normals + 2 * self.texture


def _off_layout(keyword: str, path) -> _OffLayout:
    m = _OFF_HEADER.match(keyword)
    if not m:
        raise MeshError(f"unknown OFF header {keyword!r}", path)
    if m.group(4) or m.group(5):
        raise MeshError(f"OFF variant {keyword!r} (points in other than 3 dimensions) is not supported", path)
    return _OffLayout(normals=bool(m.group(3)), color=bool(m.group(2)), texture=bool(m.group(1)))


def parse_off(data: bytes, path=None) -> MeshData:
    """Read an OFF file (any variant listed in the module docstring)."""
    first_line = data.split(b"\n", 1)[0].split(b"#", 1)[0].split()
    if len(first_line) >= 2 and first_line[1].upper() == b"BINARY":
        return _parse_off_binary(data, first_line[0].decode("ascii", "replace"), path)
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            raise MeshError("not a text OFF file, and no 'OFF BINARY' header", path) from None
    fast = _parse_off_fast(text)
    if fast is not None:
        return MeshData(*fast)
    return _parse_off_text(text, path)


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


def _parse_off_text(text: str, path) -> MeshData:
    lines = [t for t in (ln.split("#", 1)[0].split() for ln in text.splitlines()) if t]
    if not lines:
        raise MeshError("the file is empty", path)
    head = lines[0]
    layout = _OffLayout(False, False, False)
    li = 1
    if head[0].upper().endswith("OFF"):
        layout = _off_layout(head[0], path)
        head = head[1:]
        if not head:
            if len(lines) < 2:
                raise MeshError("malformed OFF header: expected vertex, face and edge counts", path)
            head, li = lines[1], 2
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
    V, colors, uv = _off_vertices(vlines, layout, path)
    if nf == 0:
        return MeshData(V.reshape(-1, 3), np.zeros((0, 3), np.int64), colors, uv)
    return MeshData(V, _off_faces(flines, path, nf), colors, uv)


def _off_vertices(vlines: list[list[str]], layout: _OffLayout, path):
    """Positions, colours and texture coordinates of the vertex lines."""
    fixed = layout.fixed_width()
    short = next((i for i, ln in enumerate(vlines) if len(ln) < fixed), None)
    if short is not None:
        what = "3 coordinates" if fixed == 3 else f"{fixed} values (coordinates{', normal' if layout.normals else ''}" \
                                                  f"{', texture' if layout.texture else ''})"
        raise MeshError(f"vertex {short}: fewer than {what}", path)
    try:
        V = np.array([ln[:3] for ln in vlines], dtype=np.float64)
    except (ValueError, OverflowError):
        raise MeshError("vertex coordinates are not all numbers (or a vertex line has fewer than 3)", path) from None
    colors = uv = None
    if layout.texture:
        try:
            uv = np.array([ln[len(ln) - 2 :] for ln in vlines], dtype=np.float64)
        except ValueError:
            raise MeshError("texture coordinates are not all numbers", path) from None
    if layout.color and vlines:
        widths = {len(ln) - fixed for ln in vlines}
        if len(widths) == 1 and widths.pop() in (3, 4):
            start = 3 + 3 * layout.normals
            try:
                colors = np.array([ln[start : start + 3] for ln in vlines], dtype=np.float64)
            except ValueError:
                raise MeshError("vertex colours are not all numbers", path) from None
            colors = _unit_colors(colors)
        else:
            # a colour-map index (one value) or a mixture of widths: nothing the project can show
            log.info("%s: vertex colours are not RGB(A) on every line; ignored", path)
    return V, colors, uv


def _unit_colors(c: np.ndarray) -> np.ndarray | None:
    """Colours as floats in [0, 1]: integers 0..255 are scaled (OFF allows both)."""
    if not np.all(np.isfinite(c)) or c.min() < 0:
        return None
    return np.clip(c / 255.0 if c.max() > 1.0 else c, 0.0, 1.0)


def _off_faces(flines: list[list[str]], path, nf: int) -> np.ndarray:
    if all(len(ln) == 4 and ln[0] == "3" for ln in flines):
        try:
            return np.array(flines, dtype=np.int64)[:, 1:]
        except ValueError:
            raise MeshError("face indices are not all integers", path) from None
    tris: list[list[int]] = []
    for fi, ln in enumerate(flines):
        try:
            c = int(ln[0])
            idx = [int(t) for t in ln[1 : 1 + c]]
        except ValueError:
            raise MeshError(f"face {fi}: indices are not integers", path) from None
        if c < 3 or len(idx) < c:
            raise MeshError(f"face {fi}: malformed (declares {c} vertices, lists {len(idx)})", path)
        # values after the c indices are the face's colour: ignored
        tris.extend([idx[0], idx[j], idx[j + 1]] for j in range(1, c - 1))
    if len(tris) > nf:
        log.info("%s: %d polygons fan-triangulated into %d triangles", path, nf, len(tris))
    return np.asarray(tris, dtype=np.int64).reshape(-1, 3)


def _parse_off_binary(data: bytes, keyword: str, path) -> MeshData:
    """Geomview's binary OFF: after the ``OFF BINARY`` line, big-endian int32
    vertex, face and edge counts, float32 vertex records (coordinates, normal,
    RGBA colour, texture as the header says), then per face an int32 count,
    that many int32 indices, an int32 colour count and that many float32."""
    layout = _off_layout(keyword, path)
    body = data[data.index(b"\n") + 1 :]
    try:
        nv, nf, _ = struct.unpack_from(">3i", body, 0)
    except struct.error:
        raise MeshError("binary OFF: truncated before the counts", path) from None
    if nv < 0 or nf < 0:
        raise MeshError(f"negative counts in the OFF header ({nv} vertices, {nf} faces)", path)
    width = 3 + 3 * layout.normals + 4 * layout.color + 2 * layout.texture
    off = 12
    need = off + 4 * width * nv
    if len(body) < need:
        raise MeshError(f"binary OFF: truncated: the header announces {nv} vertices", path)
    rec = np.frombuffer(body, ">f4", count=width * nv, offset=off).reshape(nv, width).astype(np.float64)
    off = need
    ints = np.frombuffer(body[: len(body) - (len(body) - off) % 4], ">i4", offset=off) if len(body) > off else np.zeros(0, ">i4")
    tris: list[np.ndarray] = []
    pos = 0
    for fi in range(nf):
        if pos >= len(ints):
            raise MeshError(f"binary OFF: truncated: the header announces {nf} faces, the file has {fi}", path)
        c = int(ints[pos])
        if c < 3 or pos + 2 + c > len(ints):
            raise MeshError(f"binary OFF: face {fi}: malformed (declares {c} vertices)", path)
        idx = ints[pos + 1 : pos + 1 + c].astype(np.int64)
        n_col = int(ints[pos + 1 + c])
        if n_col < 0 or n_col > 4:
            raise MeshError(f"binary OFF: face {fi}: {n_col} colour values (0 to 4 allowed)", path)
        pos += 2 + c + n_col  # the colour's float32 take one 4-byte slot each
        tris.append(np.stack([np.full(c - 2, idx[0]), idx[1:-1], idx[2:]], 1))
    F = np.concatenate(tris) if tris else np.zeros((0, 3), np.int64)
    cols = 3 + 3 * layout.normals
    colors = _unit_colors(rec[:, cols : cols + 3]) if layout.color else None
    uv = rec[:, width - 2 :] if layout.texture else None
    return MeshData(rec[:, :3], F, colors, uv)


# ---------------------------------------------------------------- meshio formats

def _read_with_meshio(path: Path, ext: str) -> MeshData:
    import contextlib
    import io
    import warnings

    import meshio

    fmt = {".ply": "ply", ".stl": "stl"}[ext]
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
        cells = np.asarray(block.data)
        if block.type == "triangle":
            tris.append(cells)
        elif block.type in ("quad", "polygon") or block.type.startswith("polygon"):
            c = cells.shape[1]
            tris.extend(np.stack([cells[:, 0], cells[:, j], cells[:, j + 1]], axis=1) for j in range(1, c - 1))
        elif block.type in ("vertex", "line"):
            continue
        else:
            raise MeshError(f"cells of type {block.type!r} are not surface polygons", path)
    if not tris:
        raise MeshError("the file has no faces", path)
    colors = _ply_colors(m.point_data, len(V)) if ext == ".ply" else None
    return MeshData(V, np.concatenate(tris), colors)


def _ply_colors(point_data: dict, n: int) -> np.ndarray | None:
    names = [("red", "green", "blue"), ("r", "g", "b"), ("diffuse_red", "diffuse_green", "diffuse_blue")]
    for rgb in names:
        if all(c in point_data for c in rgb):
            # meshio reads PLY "uchar" properties as int8 (200 comes back as -56): colours are unsigned bytes
            arrs = [np.asarray(point_data[c]) for c in rgb]
            arrs = [a.view(np.uint8) if a.dtype == np.int8 else a for a in arrs]
            if all(a.shape == (n,) for a in arrs):
                c = np.stack(arrs, 1).astype(np.float64)
                integer = all(np.issubdtype(a.dtype, np.integer) for a in arrs)
                return np.clip(c / 255.0, 0, 1) if integer else _unit_colors(c)
    return None


def parse_obj(data: bytes, path=None) -> MeshData:
    """Read a Wavefront OBJ: ``v`` (x y z, optionally r g b after them), ``vt``
    and ``f`` lines with any index form (``v``, ``v/vt``, ``v/vt/vn``,
    ``v//vn``, negative indices); polygons fan-triangulated; every other
    statement (``vn``, ``g``, ``usemtl``, ``l``...) ignored.

    Texture coordinates come one per vertex: the first corner that names a
    vertex gives its coordinate (a vertex on a seam has several, and keeps
    the first; the count is logged).  meshio, which reads the other formats,
    refuses ordinary OBJ files whose ``vn`` count differs from the vertex
    count and drops per-corner ``vt``, so OBJ is read here.
    """
    text = data.decode("utf-8", "replace")
    verts: list[list[str]] = []
    vt: list[list[str]] = []
    faces: list[tuple[int, list[str]]] = []
    for no, raw in enumerate(text.splitlines(), 1):
        parts = raw.split("#", 1)[0].split()
        if not parts:
            continue
        key = parts[0]
        if key == "v":
            verts.append(parts[1:])
        elif key == "vt":
            vt.append(parts[1:3])
        elif key == "f":
            faces.append((no, parts[1:]))
    if not verts:
        raise MeshError("cannot parse as OBJ: no vertices ('v' lines)", path)
    if not faces:
        raise MeshError("the file has no faces", path)
    widths = {len(v) for v in verts}
    if min(widths) < 3:
        bad = next(i for i, v in enumerate(verts) if len(v) < 3)
        raise MeshError(f"vertex {bad}: fewer than 3 coordinates", path)
    try:
        V = np.array([v[:3] for v in verts], dtype=np.float64)
        colors = np.array([v[3:6] for v in verts], dtype=np.float64) if widths == {6} else None
        T = np.array(vt, dtype=np.float64).reshape(-1, 2) if vt and all(len(t) == 2 for t in vt) else None
    except (ValueError, OverflowError):
        raise MeshError("vertex or texture coordinates are not all numbers", path) from None
    n, n_t = len(V), 0 if T is None else len(T)
    tris: list[tuple[int, int, int]] = []
    corner_v: list[int] = []
    corner_t: list[int] = []
    for no, corners in faces:
        if len(corners) < 3:
            raise MeshError(f"line {no}: a face with fewer than 3 vertices", path)
        ids = []
        for c in corners:
            bits = c.split("/")
            try:
                v = int(bits[0])
                t = int(bits[1]) if len(bits) > 1 and bits[1] else None
            except ValueError:
                raise MeshError(f"line {no}: face indices are not integers", path) from None
            v = n + v if v < 0 else v - 1
            if not 0 <= v < n:
                raise MeshError(f"line {no}: face refers to vertex {bits[0]} (the file has {n})", path)
            ids.append(v)
            if t is not None and n_t:
                t = n_t + t if t < 0 else t - 1
                if 0 <= t < n_t:
                    corner_v.append(v)
                    corner_t.append(t)
        tris.extend((ids[0], ids[j], ids[j + 1]) for j in range(1, len(ids) - 1))
    uv = _uv_per_vertex(T, corner_v, corner_t, n) if n_t else None
    return MeshData(V, np.asarray(tris, np.int64).reshape(-1, 3), _unit_colors(colors) if colors is not None else None, uv)


def _uv_per_vertex(T: np.ndarray, corner_v: list, corner_t: list, n: int) -> np.ndarray | None:
    if not corner_v:
        return T.copy() if len(T) == n else None  # vt listed in vertex order, faces without vt indices
    v, t = np.asarray(corner_v, np.int64), np.asarray(corner_t, np.int64)
    verts, first = np.unique(v, return_index=True)  # np.unique's index is the first occurrence
    uv = np.zeros((n, 2))
    uv[verts] = T[t[first]]
    seams = len(np.unique(np.stack([v, t], 1), axis=0)) - len(verts)
    if seams:
        log.info("OBJ texture coordinates: %d extra coordinates on seam vertices; each vertex keeps its first", seams)
    if len(verts) < n:
        log.info("OBJ texture coordinates: %d vertices have none (set to 0, 0)", n - len(verts))
    return uv
