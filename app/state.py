"""The values a studio session is made of, free of Qt and VTK: landmark picks, stored frames, the
texture choice, the colour modes, and the rule that says when vertex order is the truth."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Landmarks", "Frame", "COLOUR_MODES", "Texture", "same_triangulation"]


@dataclass(frozen=True)
class Landmarks:
    """An immutable landmark state: vertex picks per side and pair names.

    ``source[i]`` pairs with ``target[i]``; the longer list holds picks still
    waiting for their partner.
    """

    source: tuple = ()
    target: tuple = ()
    names: tuple = ()

    @property
    def n_pairs(self) -> int:
        return min(len(self.source), len(self.target))

    def pairs(self) -> np.ndarray:
        n = self.n_pairs
        return np.array([self.source[:n], self.target[:n]], np.int64).T.reshape(-1, 2)

    def name(self, i: int) -> str:
        return self.names[i] if i < len(self.names) and self.names[i] else f"#{i + 1}"

    def on(self, side: str) -> tuple:
        """The picks on one side ("source" or "target")."""
        return self.source if side == "source" else self.target


@dataclass
class Frame:
    """One stored iteration of a run (for the replay slider)."""

    iteration: int
    distortion: float
    p2p_xy: np.ndarray
    p2p_yx: np.ndarray
    elapsed: float
    quality: np.ndarray | None = None  # per target vertex: the map's local stretch (no truth needed)
    error: np.ndarray | None = None  # per target vertex: geodesic error (a lower bound), when the truth is known


#: how the target is coloured: the source's texture carried across, the map's local stretch (no truth
#: needed), the error against a known truth, or the source's self-map (symmetry)
COLOUR_MODES = ("texture", "quality", "error", "symmetry")


@dataclass(frozen=True)
class Texture:
    """What the texture view carries: ``image`` is ``"colours"`` (the file's vertex colours, else a
    colour ramp), ``"checker"``, ``"uvgrid"`` or an image file; ``uv`` where the source's texture
    coordinates come from (:data:`icskm_core.texture.PROJECTIONS`)."""

    image: str = "colours"
    uv: str = "cylinder"

    @property
    def is_image(self) -> bool:
        return self.image != "colours"


def same_triangulation(a, b) -> bool:
    """The two meshes share vertex count and triangles: their files say vertex i matches vertex i
    (a benchmark class, a body registration)."""
    return a is not None and b is not None and a.n_vertices == b.n_vertices and a.F.shape == b.F.shape \
        and bool(np.array_equal(a.F, b.F))
