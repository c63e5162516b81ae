"""What the studio writes: screenshots, iteration frames, the map, textured and coloured meshes.

Every file is written atomically (:func:`icskm_core.io.atomic_write_bytes`):
a failed or interrupted export leaves the old file or none, never half of
one.  Failures raise :class:`~icskm_core.errors.InputError` with one
sentence; the window shows it.  No Qt here; VTK only through the views'
screenshots.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from icskm_core import texture as tex
from icskm_core.errors import InputError
from icskm_core.io import atomic_write_bytes, write_map

__all__ = ["write_png", "export_frames", "export_map", "export_textured_obj", "export_colour_ply"]


def write_png(path, rgb: np.ndarray) -> None:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.asarray(rgb, np.uint8)).save(buf, format="PNG")
    atomic_write_bytes(path, buf.getvalue())


def _writable(folder: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot write here ({exc.strerror})", folder) from None


def export_frames(session, views, folder) -> int:
    """Replay the stored iterations into ``folder/frame_NNN.png`` and ``iterations.gif``; the count."""
    from PIL import Image

    folder = Path(folder)
    _writable(folder)
    names = []
    shown = session.shown_index
    try:
        for i, f in enumerate(session.frames):
            session.show_frame(i)
            names.append(folder / f"frame_{f.iteration:03d}.png")
            write_png(names[-1], views.screenshot())
    finally:
        if session.frames:
            session.show_frame(len(session.frames) - 1 if shown < 0 else shown)
    if names:
        imgs = [Image.open(p).convert("RGB").quantize(colors=128) for p in names]
        buf = io.BytesIO()
        imgs[0].save(buf, format="GIF", save_all=True, append_images=imgs[1:], duration=150, loop=0)
        atomic_write_bytes(folder / "iterations.gif", buf.getvalue())
    return len(names)


def export_map(session, path) -> None:
    if session.p2p_xy is None:
        raise InputError("no map yet: run ICSKM first")
    write_map(path, session.p2p_xy)


def export_textured_obj(session, views, path) -> list:
    """The target with the texture carried through the map shown: OBJ + MTL + PNG (Blender, MeshLab)."""
    T = views.target_corner_uv()
    if T is None:
        raise InputError("choose an image texture (View panel) and run ICSKM first: the OBJ carries an image")
    y = session.target
    return tex.write_textured_obj(path, y.V, y.F, T, views.image, normals=y.vertex_normals)


def export_colour_ply(session, views, path, side: str) -> None:
    """One shape with its colours as shown in the texture view as a PLY with vertex colours."""
    if side == "source":
        mesh, rgb = session.source, (views.source_rgb() if views.uv_x is None
                                     else tex.sample(views.image, views.uv_x))
    else:
        mesh, rgb = session.target, views.target_rgb()
    if mesh is None or rgb is None:
        raise InputError("no map yet: run ICSKM first" if mesh is not None else f"load a {side} mesh first")
    tex.write_colour_ply(path, mesh.V, mesh.F, rgb)

