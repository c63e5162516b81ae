"""The studio's colours, free of Qt and VTK: the source's texture and the scales of the scalar views."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["source_texture", "position_colours", "Scale", "SCALE"]


@dataclass(frozen=True)
class Scale:
    """A scalar view's colour bar: its title and its fixed range (fixed, so that frames compare)."""

    title: str
    range: tuple


SCALE = {
    # the map's local stretch (icskm_core.distortion.LocalStretch): 0 rigid, 1 distances doubled or collapsed
    "quality": Scale("local stretch of the map (no truth needed)", (0.0, 1.0)),
    # error / sqrt(area): the protocol's thresholds are 0.025 to 0.25
    "error": Scale("geodesic error / sqrt(area)", (0.0, 0.1)),
    "symmetry": Scale("d(x, mirror x) / sqrt(area)", (0.0, 0.1)),
}


def source_texture(mesh) -> np.ndarray:
    """The source's per-vertex RGB (uint8): the file's own vertex colours (COFF,
    PLY ``red/green/blue``) when it has them, else :func:`position_colours`."""
    if getattr(mesh, "colors", None) is not None:
        return (255 * np.asarray(mesh.colors)).round().astype(np.uint8)
    return position_colours(mesh.V)


def position_colours(V: np.ndarray) -> np.ndarray:
    """Per-vertex RGB (uint8) from normalised positions, banded along the height
    so that sliding shows: the studio's 'texture'."""
    lo, hi = V.min(0), V.max(0)
    c = (V - lo) / np.where(hi > lo, hi - lo, 1)
    stripes = 0.5 + 0.5 * np.sign(np.sin(12 * c[:, 2]))
    rgb = np.stack([c[:, 0], 0.35 + 0.5 * stripes * c[:, 1], 1 - c[:, 0]], 1)
    return (255 * np.clip(rgb, 0, 1)).astype(np.uint8)
