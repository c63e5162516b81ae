"""Landmarks as constraints: features anchored at the landmark pairs.

A landmark pair ``(i, j)`` says that source vertex ``i`` is target vertex
``j``.  Three things follow, and every stage that produces a point map
(the iterations' sample images, the dense maps, the bijective polish)
applies them through one :class:`Anchors`:

- **Pinned.**  ``p2p_xy[i] = j`` and ``p2p_yx[j] = i`` after every search
  (:meth:`Anchors.pin`): the map goes through its landmarks exactly.
- **Drawn.**  Each landmark gives a feature on both shapes,
  ``exp(-d^2 / 2 s^2)`` of the geodesic distance ``d`` to it (units of
  sqrt(area)); the nearest-neighbour searches compare these features beside
  the spectral embedding (:meth:`Anchors.augment`), so a vertex near a
  landmark is drawn towards the partner's neighbourhood.  The width ``s``
  is fixed (``rule="fixed"``): a landmark acts on its own neighbourhood,
  however many others there are, and far from every landmark the features
  vanish and the spectral embedding decides alone.  The other rule tried,
  ``s = width / sqrt(p)`` (``rule="count"``: the area each of ``p``
  landmarks answers for), is too broad for a few landmarks and lost
  accuracy there (BENCHMARKS.md).
- **Checked.**  :func:`inconsistent_landmarks` compares the geodesic
  distances among the landmarks on both shapes: a near-isometry keeps
  them, so a pair whose distances to the others disagree is reported
  (a swapped pair, a landmark on the wrong side).

The constants ``width`` and ``weight`` are chosen by a leave-one-class-out
table (``benchmarks/landmark_counts.py``; BENCHMARKS.md).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

log = logging.getLogger(__name__)

__all__ = ["Anchors", "landmark_anchors", "misfits", "inconsistent_landmarks", "LandmarkCheck", "WIDTH", "WEIGHT"]

#: feature width s (sqrt(area) units)
WIDTH = 0.05
#: the features' weight in a search, relative to sqrt(k) (the RMS norm of a k-function spectral row)
WEIGHT = 1.0


@dataclass(frozen=True, eq=False)
class Anchors:
    """Landmark pairs with their geodesic distance fields on both shapes.

    Attributes
    ----------
    pairs : (p, 2) int64 ndarray
    D_x : (n_x, p) float ndarray
        Geodesic distance to each source landmark / sqrt(source area).
    D_y : (n_y, p) float ndarray
        The same on the target.
    width, weight : float
        See the module constants.
    rule : {"fixed", "count"}
        ``s = width``, or ``s = width / sqrt(p)`` (see the module docstring).
    """

    pairs: np.ndarray
    D_x: np.ndarray
    D_y: np.ndarray
    width: float = WIDTH
    weight: float = WEIGHT
    rule: str = "fixed"

    @property
    def scale(self) -> float:
        """The features' width s (sqrt(area) units)."""
        return self.width if self.rule == "fixed" else self.width / np.sqrt(max(1, len(self.pairs)))

    def _features(self, D: np.ndarray) -> np.ndarray:
        s = self.scale
        return np.exp(-(D * D) / (2 * s * s))

    def features_x(self, rows=None) -> np.ndarray:
        return self._features(self.D_x if rows is None else self.D_x[rows])

    def features_y(self, rows=None) -> np.ndarray:
        return self._features(self.D_y if rows is None else self.D_y[rows])

    def augment(self, emb_x: np.ndarray, emb_y: np.ndarray, k: int, *, rows_x=None, rows_y=None) -> tuple[np.ndarray, np.ndarray]:
        """The two embeddings of a search with the landmark features appended.

        ``emb_x`` holds the source rows ``rows_x`` (default all), ``emb_y``
        the target rows ``rows_y``; ``k`` is the number of spectral
        functions in them (the features weigh ``weight * sqrt(k)``).
        """
        if self.weight == 0:
            return emb_x, emb_y
        a = self.weight * np.sqrt(k)
        return (np.hstack([emb_x, a * self.features_x(rows_x)]),
                np.hstack([emb_y, a * self.features_y(rows_y)]))

    def pin_xy(self, p2p_xy: np.ndarray, rows=None) -> np.ndarray:
        """``p2p_xy`` (of the source vertices ``rows``, default all) with every landmark sent to its partner."""
        out = np.array(p2p_xy, np.int64)
        if rows is None:
            out[self.pairs[:, 0]] = self.pairs[:, 1]
        else:
            where = {int(v): i for i, v in enumerate(np.asarray(rows).tolist())}
            for i, j in self.pairs.tolist():
                if i in where:
                    out[where[i]] = j
        return out

    def pin_yx(self, p2p_yx: np.ndarray) -> np.ndarray:
        """``p2p_yx`` with every target landmark sent to its (first) partner."""
        out = np.array(p2p_yx, np.int64)
        first = np.unique(self.pairs[:, 1], return_index=True)[1]
        out[self.pairs[first, 1]] = self.pairs[first, 0]
        return out

    def pin(self, p2p_xy: np.ndarray, p2p_yx: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None]:
        return self.pin_xy(p2p_xy), None if p2p_yx is None else self.pin_yx(p2p_yx)

    def misfit(self, p2p_xy: np.ndarray, rows: np.ndarray) -> float:
        """How far ``p2p_xy`` is from keeping the geodesic distances to the landmarks: the mean over the
        source vertices ``rows`` and the landmarks of ``|d_x(v, i) - d_y(p2p_xy[v], j)|`` (sqrt(area) units).

        A near-isometry keeps every distance, and the landmarks are the user's truth: a vertex sent
        ``e`` away from its true image changes its distances to the landmarks by up to ``e``, whatever
        the map was fitted by (kernels, descriptors).  Lower is better; the true map of a non-isometric
        pair is not 0 (its own distortion: BENCHMARKS.md, *truth_isometry*).
        """
        rows = np.asarray(rows)
        return float(np.abs(self.D_x[rows] - self.D_y[np.asarray(p2p_xy)[rows]]).mean())


def landmark_anchors(mesh_x, mesh_y, pairs: np.ndarray, *, width: float = WIDTH, weight: float = WEIGHT,
                     rule: str = "fixed") -> Anchors:
    """Geodesic distance fields (heat method) from the landmarks on both meshes."""
    from .geodesic import DistanceSolver

    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    dx, dy = DistanceSolver(mesh_x.V, mesh_x.F), DistanceSolver(mesh_y.V, mesh_y.F)
    D_x = np.maximum(np.stack([dx.from_vertex(int(i)) for i in pairs[:, 0]], 1), 0) / np.sqrt(mesh_x.area)
    D_y = np.maximum(np.stack([dy.from_vertex(int(j)) for j in pairs[:, 1]], 1), 0) / np.sqrt(mesh_y.area)
    if rule not in ("fixed", "count"):
        raise ValueError(f"rule must be 'fixed' or 'count', got {rule!r}")
    return Anchors(pairs, D_x, D_y, width, weight, rule)


@dataclass(frozen=True)
class LandmarkCheck:
    """Which landmark pairs disagree with the others.

    Attributes
    ----------
    misfit : (p,) float ndarray
        Per pair, the median over the other pairs of
        ``|d_x(i, i') - d_y(j, j')| / mean(d_x, d_y)``: how far, relative to
        their length, its distances to the other landmarks differ between
        the shapes.
    suspect : (p,) bool ndarray
        Pairs whose misfit stands out (see :func:`inconsistent_landmarks`).
    """

    misfit: np.ndarray
    suspect: np.ndarray

    def messages(self, names=None) -> list[str]:
        out = []
        for r in np.flatnonzero(self.suspect):
            name = f" ({names[r]})" if names is not None and names[r] else ""
            out.append(f"landmark {r + 1}{name}: its distances to the other landmarks differ by {100 * self.misfit[r]:.0f} % "
                       f"between the shapes (the median landmark: {100 * np.median(self.misfit):.0f} %); "
                       "a swapped pair or a point on the wrong side?")
        return out


#: a pair is suspect when its relative misfit exceeds this and SUSPECT_RATIO x the median misfit
SUSPECT_ABOVE = 0.1
SUSPECT_RATIO = 4.0
#: distances below this (sqrt(area) units) count as this in the relative misfit
NEAR = 0.05


def misfits(anchors: Anchors) -> dict:
    """Per landmark pair, how its geodesic distances to the other landmarks
    differ between the shapes (median over the others): ``absolute``
    (sqrt(area) units) and ``relative`` (each difference divided by the
    mean of the two distances, at least :data:`NEAR`), (p,) arrays."""
    dx = anchors.D_x[anchors.pairs[:, 0]]  # (p, p): d_x(i_r, i_s)
    dy = anchors.D_y[anchors.pairs[:, 1]]
    dx, dy = 0.5 * (dx + dx.T), 0.5 * (dy + dy.T)  # heat-method distances are not exactly symmetric
    diff = np.abs(dx - dy)
    rel = diff / np.maximum(0.5 * (dx + dy), NEAR)
    for a in (diff, rel):
        np.fill_diagonal(a, np.nan)
    return {"absolute": np.nanmedian(diff, axis=1), "relative": np.nanmedian(rel, axis=1)}


def inconsistent_landmarks(anchors: Anchors) -> LandmarkCheck:
    """Compare the landmarks' mutual geodesic distances on the two shapes.

    An isometry keeps geodesic distances, and the shapes the project matches
    are near-isometric (poses of one body): a pair ``(i, j)`` whose
    distances to the other landmarks differ, relative to their length,
    between source and target (median over the others, :func:`misfits`)
    does not fit the rest.  The idea of the symmetry annotation check
    (:func:`~icskm_core.evaluate.trilaterate_mirrors`).  A pair is suspect
    when its relative misfit exceeds :data:`SUSPECT_ABOVE` and
    :data:`SUSPECT_RATIO` times the median pair's; the rates of false alarms
    and of bad pairs found on the benchmark's own landmarks are in
    BENCHMARKS.md (``benchmarks/landmark_check.py``).  Needs 4 pairs or
    more (fewer: nothing is suspect).
    """
    p = len(anchors.pairs)
    if p < 4:
        return LandmarkCheck(np.zeros(p), np.zeros(p, bool))
    m = misfits(anchors)["relative"]
    suspect = (m > SUSPECT_ABOVE) & (m > SUSPECT_RATIO * np.median(m))
    return LandmarkCheck(m, suspect)
