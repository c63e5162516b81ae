"""Where the studio's cameras look: a first view guessed from the mesh, and two views linked
relative to their own meshes.  Plain numpy (no Qt, no VTK): the window applies the results.

- :func:`guess_view` looks at a figure upright and from the front.  Up is
  the coordinate direction (+-X, +-Y, +-Z, files differ: TOSCA +Z, SCAPE
  +X, scans often +Y), other than the figure's thinnest, opposite the end
  the figure stands on: the extreme slice that is most spread out (feet,
  several of them, apart) rather than a single tip (a head, a tail, a nose,
  a finger).  The view looks along the
  thinnest principal direction across up (a body's front to back, an
  animal's side).  The *View up* menu overrides the guess.
- :func:`relative_camera` carries one view's camera onto the other: the
  same direction, up and view angle, the distance and the focal point
  scaled from one mesh's bounding sphere to the other's, so that two meshes
  of different sizes and places stay fitted, each in its own view, while
  the cameras move together.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Sphere", "bounding_sphere", "guess_up", "guess_view", "fit_distance", "relative_camera", "AXES"]

AXES = {"+X": (1.0, 0.0, 0.0), "+Y": (0.0, 1.0, 0.0), "+Z": (0.0, 0.0, 1.0)}


@dataclass(frozen=True)
class Sphere:
    center: np.ndarray
    radius: float


def bounding_sphere(V: np.ndarray) -> Sphere:
    """The bounding box's centre and half diagonal."""
    V = np.asarray(V, float)
    lo, hi = V.min(0), V.max(0)
    return Sphere(0.5 * (lo + hi), max(float(np.linalg.norm(hi - lo)) / 2, 1e-12))


#: the extreme slice a figure stands on: this share of its extent along the candidate axis
FOOT_SLICE = 0.04


def guess_up(V: np.ndarray) -> np.ndarray:
    """The coordinate direction opposite the most spread-out extreme slice (see the module docstring)."""
    V = np.asarray(V, float)
    diag = float(np.linalg.norm(np.ptp(V, 0))) or 1.0
    _, U = np.linalg.eigh(np.cov((V - V.mean(0)).T))
    thin = int(np.argmax(np.abs(U[:, 0])))  # the coordinate axis of the thinnest direction: never up
    best, spread_best = np.array([0.0, 0.0, 1.0]), -1.0
    for a in (b for b in range(3) if b != thin):
        lo, hi = V[:, a].min(), V[:, a].max()
        others = [b for b in range(3) if b != a]
        for sign, sel in ((1.0, V[:, a] <= lo + FOOT_SLICE * (hi - lo)), (-1.0, V[:, a] >= hi - FOOT_SLICE * (hi - lo))):
            if sel.sum() < 3:
                continue
            P = V[sel][:, others]
            extent = np.percentile(P, 95, axis=0) - np.percentile(P, 5, axis=0)  # robust to a stray vertex
            spread = float(np.linalg.norm(extent)) / diag
            if spread > spread_best:
                best, spread_best = sign * np.eye(3)[a], spread  # standing on this end: up points away from it
    return best


def guess_view(V: np.ndarray, up: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(front, up)`` unit vectors: the camera sits at ``center + front * distance`` looking back.

    ``up`` forces one of :data:`AXES`; otherwise it is guessed (module docstring).
    """
    V = np.asarray(V, float)
    up_vec = guess_up(V) if up is None else np.asarray(AXES[up], float)
    # the thinnest direction across up: the principal axes of the points projected on the plane normal to up
    P = V - V.mean(0)
    P = P - np.outer(P @ up_vec, up_vec)
    _, U = np.linalg.eigh(np.cov(P.T))
    thin = next(u for u in U.T if abs(u @ up_vec) < 0.5)  # the smallest-variance axis in the plane
    front = thin - up_vec * float(thin @ up_vec)  # perpendicular to up
    if np.linalg.norm(front) < 1e-6:  # looking along up: any horizontal direction
        front = np.cross(up_vec, [1.0, 0, 0]) if abs(up_vec[0]) < 0.9 else np.cross(up_vec, [0, 1.0, 0])
    front /= np.linalg.norm(front)
    if front @ np.array([1.0, 1.0, 1.0]) < 0:  # a fixed sign: the same view for the same file
        front = -front
    return front, up_vec


def fit_distance(radius: float, view_angle_deg: float, aspect: float) -> float:
    """Distance at which a sphere of ``radius`` fills the view, whichever of its height (``view_angle``)
    or width (``aspect`` = width / height) is the narrower: VTK's own reset fits the height only, and cut
    a wide figure in a tall view."""
    half_v = np.radians(view_angle_deg) / 2
    half_h = np.arctan(np.tan(half_v) * max(aspect, 1e-3))
    return radius / np.sin(min(half_v, half_h))


def relative_camera(position, focal_point, view_up, sphere_from: Sphere, sphere_to: Sphere):
    """``(position, focal_point, view_up)`` on ``sphere_to`` that frames it as the given camera frames ``sphere_from``."""
    s = sphere_to.radius / sphere_from.radius
    focal = sphere_to.center + s * (np.asarray(focal_point, float) - sphere_from.center)
    pos = focal + s * (np.asarray(position, float) - np.asarray(focal_point, float))
    return pos, focal, np.asarray(view_up, float)
