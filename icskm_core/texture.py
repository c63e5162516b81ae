"""Image textures carried through a map, and the files that take them to other tools.

A texture is an RGB image and texture coordinates on the source: the
file's own (OBJ ``vt``), or a projection (:func:`project_uv`).  The target
shows the same image through the coordinates pulled back by the map: target
vertex ``y`` takes the coordinates of its preimage ``p2p_yx[y]``.

Texture coordinates are per triangle corner (``(n_faces, 3, 2)``), as OBJ
and VTK draw them.  A cylindrical or spherical projection wraps around in
``u``: a triangle whose corners lie on both sides of the wrap would draw the
whole image across itself.  :func:`corner_uv` moves such corners by whole
turns (``u +/- 1``) so that every triangle's corners are within half a turn of
each other; with the image repeated, the seam disappears.  A correct map
then shows whole checker cells; :func:`broken_cells` counts the triangles
that do not (a seam, or a jump of the map).
"""

from __future__ import annotations

import logging

import numpy as np

log = logging.getLogger(__name__)

__all__ = ["IMAGES", "PROJECTIONS", "checkerboard", "uv_grid", "read_image", "image", "project_uv", "corner_uv", "pull_back", "sample",
           "broken_cells", "write_textured_obj", "write_colour_ply"]

#: the built-in images
IMAGES = ("checker", "uvgrid")
#: where the source's texture coordinates come from
PROJECTIONS = ("file", "view", "cylinder", "sphere")
#: projections whose ``u`` wraps around (a whole turn is 1)
PERIODIC = ("cylinder", "sphere")
#: checker cells along each side of the built-in images
CELLS = 8


def checkerboard(size: int = 512, cells: int = CELLS) -> np.ndarray:
    """A black-and-white checkerboard, ``(size, size, 3)`` uint8."""
    i = np.arange(size) * cells // size
    on = (i[:, None] + i[None, :]) % 2 == 0
    return np.repeat(np.where(on, 235, 30).astype(np.uint8)[..., None], 3, axis=2)


def uv_grid(size: int = 512, cells: int = CELLS) -> np.ndarray:
    """A UV test grid: each cell its own colour (hue along u, brightness along v), dark grid lines,
    so that a stretch, a turn or a mirror image shows, ``(size, size, 3)`` uint8."""
    import colorsys

    i = np.arange(size) * cells // size
    img = np.empty((size, size, 3), np.uint8)
    for a in range(cells):
        for b in range(cells):
            r, g, bl = colorsys.hsv_to_rgb(a / cells, 0.75, 0.45 + 0.55 * b / (cells - 1))
            img[np.ix_(i == cells - 1 - b, i == a)] = (255 * np.array([r, g, bl])).astype(np.uint8)
    line = max(1, size // 256)
    edges = np.zeros(size, bool)
    for c in range(cells + 1):
        p = min(size - 1, c * size // cells)
        edges[max(0, p - line):p + line] = True
    img[edges, :] = 20
    img[:, edges] = 20
    return img


def read_image(path) -> np.ndarray:
    """An RGB image file (PNG, JPG, ...) as ``(h, w, 3)`` uint8; an unreadable one raises InputError."""
    from PIL import Image, UnidentifiedImageError

    from .errors import InputError

    try:
        with Image.open(path) as im:
            return np.asarray(im.convert("RGB"))
    except FileNotFoundError:
        raise InputError("no such file", path) from None
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise InputError(f"not an image this reader knows ({exc})", path) from None


def image(name_or_path) -> np.ndarray:
    """A built-in image by name (:data:`IMAGES`), or an image file."""
    if str(name_or_path) == "checker":
        return checkerboard()
    if str(name_or_path) == "uvgrid":
        return uv_grid()
    return read_image(name_or_path)


def _principal_frame(V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centre and principal axes (rows, most spread first) of a point set, each axis turned towards
    the side with the larger third moment, so that the same shape (read back rounded, or moved) gets
    the same frame and hence the same texture coordinates; the third axis completes a right-handed frame."""
    c = V.mean(0)
    _, _, Vt = np.linalg.svd(V - c, full_matrices=False)
    for i in range(2):
        if np.sum(((V - c) @ Vt[i]) ** 3) < 0:
            Vt[i] = -Vt[i]
    Vt[2] = np.cross(Vt[0], Vt[1])
    return c, Vt


def project_uv(V: np.ndarray, how: str, *, front=None, up=None, uv=None) -> np.ndarray:
    """Texture coordinates of each vertex, ``(n, 2)``.

    ``how``:
    ``"file"``: the file's own (``uv``, e.g. :attr:`Mesh.uv`);
    ``"view"``: the plane seen from direction ``front`` with ``up`` up (the studio passes its camera;
    by default the plane of the two most spread principal axes), the shape's extent fitted to [0, 1];
    ``"cylinder"``: around the most spread principal axis: ``u`` the angle (one turn = 1), ``v`` the height;
    ``"sphere"``: around the centre: ``u`` the longitude, ``v`` the latitude (poles on the main axis).
    """
    V = np.asarray(V, float)
    if how == "file":
        if uv is None:
            raise ValueError("the mesh file has no texture coordinates (OBJ vt): choose view, cylinder or sphere")
        return np.asarray(uv, float)
    c, axes = _principal_frame(V)
    if how == "view":
        if front is None or up is None:
            a, b = axes[0], axes[1]  # up along the main axis, right along the second
            right, upv = b, a
        else:
            f = np.asarray(front, float) / np.linalg.norm(front)
            upv = np.asarray(up, float) - np.dot(up, f) * f
            upv /= np.linalg.norm(upv)
            right = np.cross(upv, f)  # f points from the shape to the eye
        P = np.stack([(V - c) @ right, (V - c) @ upv], 1)
        lo, hi = P.min(0), P.max(0)
        span = float(max(hi - lo))
        return (P - lo) / (span if span > 0 else 1.0)
    X = (V - c) @ axes.T  # main axis first
    if how == "cylinder":
        u = (np.arctan2(X[:, 2], X[:, 1]) / (2 * np.pi)) % 1.0
        h = X[:, 0]
        v = (h - h.min()) / max(float(np.ptp(h)), 1e-12)
        return np.stack([u, v], 1)
    if how == "sphere":
        r = np.linalg.norm(X, axis=1)
        u = (np.arctan2(X[:, 2], X[:, 1]) / (2 * np.pi)) % 1.0
        v = np.arccos(np.clip(X[:, 0] / np.where(r > 0, r, 1), -1, 1)) / np.pi
        return np.stack([u, 1 - v], 1)
    raise ValueError(f"texture coordinates must come from one of {', '.join(PROJECTIONS)}, got {how!r}")


def corner_uv(uv: np.ndarray, F: np.ndarray, periodic: bool) -> np.ndarray:
    """Per-corner coordinates ``(n_faces, 3, 2)``; with a periodic ``u``, each corner moved by whole
    turns to within half a turn of its triangle's first corner (module docstring)."""
    T = np.asarray(uv, float)[np.asarray(F)]
    if periodic:
        T[:, 1:, 0] -= np.round(T[:, 1:, 0] - T[:, :1, 0])
    return T


def pull_back(uv_x: np.ndarray, p2p_yx: np.ndarray) -> np.ndarray:
    """The target's per-vertex texture coordinates through a map: those of each target vertex's preimage."""
    return np.asarray(uv_x)[np.asarray(p2p_yx)]


def sample(img: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """The image's colour at each (u, v) (nearest pixel, repeated outside [0, 1]), (n, 3) uint8."""
    h, w = img.shape[:2]
    u, v = np.mod(uv[:, 0], 1.0), np.mod(uv[:, 1], 1.0)
    return img[((1 - v) * (h - 1)).round().astype(int), (u * (w - 1)).round().astype(int)]


def broken_cells(T: np.ndarray, cells: int = CELLS) -> float:
    """Fraction of triangles whose corners' texture coordinates span more than one cell of a
    ``cells`` x ``cells`` image: where a checker cell is torn (a seam, or a jump of the map).
    Compare a target's figure with its source's own (a projection tears some cells by itself,
    near a cylinder's axis or a sphere's poles)."""
    T = np.asarray(T, float)
    if not len(T):
        return 0.0
    span = T.max(1) - T.min(1)
    return float(np.mean((span > 1.0 / cells).any(1)))


# ---------------------------------------------------------------- files for other tools
def _png_bytes(img: np.ndarray) -> bytes:
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.asarray(img, np.uint8)).save(buf, format="PNG")
    return buf.getvalue()


def write_textured_obj(path, V: np.ndarray, F: np.ndarray, T: np.ndarray, img: np.ndarray, *,
                       normals: np.ndarray | None = None) -> list:
    """The mesh with per-corner texture coordinates ``T`` as ``OUT.obj`` + ``OUT.mtl`` + ``OUT.png``
    (Blender and MeshLab open it with its texture; coordinates outside [0, 1] repeat the image).
    Each file is written atomically, the image and material first; returns the three paths."""
    from pathlib import Path

    from .io import atomic_write_bytes, atomic_write_text

    path = Path(path)
    if path.suffix.lower() != ".obj":
        path = path.with_suffix(".obj")
    png, mtl = path.with_suffix(".png"), path.with_suffix(".mtl")
    V, F, T = np.asarray(V, float), np.asarray(F, np.int64), np.asarray(T, float)
    if T.shape != (len(F), 3, 2):
        raise ValueError(f"texture coordinates must be (n_faces, 3, 2), got {T.shape}")
    atomic_write_bytes(png, _png_bytes(img))
    atomic_write_text(mtl, f"newmtl texture\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nillum 1\nmap_Kd {png.name}\n")
    lines = ["# ICSKM Studio: texture transferred through a map", f"mtllib {mtl.name}"]
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in V]
    lines += [f"vt {u:.7f} {v:.7f}" for u, v in T.reshape(-1, 2)]
    if normals is not None:
        lines += [f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in np.asarray(normals, float)]
    lines.append("usemtl texture")
    vt = np.arange(1, 3 * len(F) + 1).reshape(-1, 3)
    if normals is not None:
        lines += [f"f {a}/{ta}/{a} {b}/{tb}/{b} {c}/{tc}/{c}" for (a, b, c), (ta, tb, tc) in zip(F + 1, vt)]
    else:
        lines += [f"f {a}/{ta} {b}/{tb} {c}/{tc}" for (a, b, c), (ta, tb, tc) in zip(F + 1, vt)]
    atomic_write_text(path, "\n".join(lines) + "\n")
    return [path, mtl, png]


def write_colour_ply(path, V: np.ndarray, F: np.ndarray, rgb: np.ndarray) -> None:
    """The mesh with per-vertex colours (uint8 RGB) as a binary PLY (MeshLab, Blender, CloudCompare); atomic."""
    from .io import atomic_write_bytes

    V, F = np.asarray(V, "<f4"), np.asarray(F, "<i4")
    rgb = np.asarray(rgb, np.uint8)
    if rgb.shape != (len(V), 3):
        raise ValueError(f"colours must be (n_vertices, 3), got {rgb.shape}")
    head = ("ply\nformat binary_little_endian 1.0\ncomment ICSKM Studio\n"
            f"element vertex {len(V)}\nproperty float x\nproperty float y\nproperty float z\n"
            "property uchar red\nproperty uchar green\nproperty uchar blue\n"
            f"element face {len(F)}\nproperty list uchar int vertex_indices\nend_header\n").encode()
    vert = np.zeros(len(V), dtype=[("p", "<f4", 3), ("c", "u1", 3)])
    vert["p"], vert["c"] = V, rgb
    face = np.zeros(len(F), dtype=[("n", "u1"), ("i", "<i4", 3)])
    face["n"], face["i"] = 3, F
    atomic_write_bytes(path, head + vert.tobytes() + face.tobytes())
