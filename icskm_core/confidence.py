"""How much to trust a map, with no ground truth.

The shapes ICSKM matches are near-isometric (poses of one body), and a map
between them that is right keeps two things a wrong one breaks:

- **distances** (:class:`IsometryProbe`): geodesic distances from a few
  evenly spread source points to every other source point, compared with
  the distances between their images.  A map turned end for end or front
  to back, or one that folds a limb onto another, tears them.  The part is
  the share of (source point, vertex) pairs whose distance ``d`` is kept
  within ``KEPT + STRETCH x d`` (sqrt(area) units): the protocol's own
  scale, plus the stretch of a real body between poses.  Measured on the
  ground-truth maps of six development pairs, an absolute 0.05 alone kept
  only 47 % (cat0 -> cat6) to 92 % of the distances of a map that is right;
  with the stretch 82 % to 100 %.
- **orientation** (:class:`~icskm_core.orientation.OrientationProbe`): a
  mirror image keeps every distance (an intrinsic symmetry is an isometry)
  but reverses orientation.  The part is ``(score + 1) / 2``.

The confidence is their product, in [0, 1]: either part alone can condemn
a map.  A third part, **agreement**, joins them when a match made several
confident runs (the automatic init's runner-up starts are always run when
``max_runs`` allows) and one of them is at least as confident as the map
kept: the share of sample vertices whose images under the kept map and
under each such run's map lie within :data:`AGREE` x sqrt(area).  A body
turned front to back keeps its distances and its orientation (on SCAPE's
humans it kept them better than the truth did), so the two parts above
cannot see it; two maps that both fit as well, and disagree, can.  A
rival less confident than the map kept does not count: it lowered right
maps only (BENCHMARKS.md, *Adaptive effort*).  A map is flagged *low* below :data:`LOW`, chosen with the
calibration in BENCHMARKS.md (``benchmarks/confidence_calibration.py``:
how well the number separates maps within 0.05 at >= 80 % from the others,
on the development pairs and on the stress set, leave one class out).

An automatic map below :data:`OTHER_WAY` is also checked the other way
(``Options.other_way``, :meth:`~icskm_core.pipeline._Matcher.other_way`):
the pair matched from the target to the source, read back, and scored by
the same probes of the source.  Two readings that disagree cannot both be
right; the more confident is kept.  Between two people the automatic start
of one side can settle on a body turned front to back that the other side
reads right (BENCHMARKS.md, *The other way*).

A map can be right and still worth another run: below :data:`UNSURE`
(above ``LOW``) a match makes more runs while ``max_runs`` allows (adaptive
effort), and keeps the best.  The two thresholds answer two questions:
``LOW`` when to tell the user, ``UNSURE`` when another run pays for its
time (``benchmarks/effort_policy.py``, leave one class out).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

log = logging.getLogger(__name__)

__all__ = ["Confidence", "IsometryProbe", "map_confidence", "map_agreement", "with_agreement", "KEPT", "STRETCH", "AGREE",
           "LOW", "UNSURE", "OTHER_WAY", "HINT"]

#: a distance d is kept when it changes by less than KEPT + STRETCH * d (sqrt(area) units)
KEPT = 0.05
STRETCH = 0.1
#: two maps agree at a vertex when its images lie within this (sqrt(area) units)
AGREE = 0.1
#: below this the confidence is low: the CLI and the studio say so
LOW = 0.7
#: below this a match makes another run while max_runs allows (adaptive effort)
UNSURE = 0.8
#: below this an automatic match is made the other way too (``Options.other_way``), and the map that reads
#: better from both sides is kept
OTHER_WAY = 0.85
HINT = "add 3 to 5 landmarks where the map looks wrong (icskm match ... --landmarks FILE, or in the studio)"


@dataclass(frozen=True)
class Confidence:
    """A map's confidence and its parts (each in [0, 1]).

    Attributes
    ----------
    value : float
        ``isometry * orientation``.
    parts : dict
        ``isometry``: share of sampled distances kept; ``orientation``: the
        orientation score mapped to [0, 1].
    """

    value: float
    parts: dict = field(default_factory=dict)

    @property
    def low(self) -> bool:
        return self.value < LOW

    @property
    def unsure(self) -> bool:
        """Worth another run (adaptive effort): below :data:`UNSURE`."""
        return self.value < UNSURE

    def as_dict(self) -> dict:
        return {"value": round(self.value, 4), "low": self.low, **{k: round(v, 4) for k, v in self.parts.items()}}

    def line(self) -> str:
        """One line for a user: the number, its parts, and what to do when it is low."""
        parts = ", ".join(f"{k} {v:.2f}" for k, v in self.parts.items())
        text = f"confidence {self.value:.2f} ({parts})"
        return f"{text}: LOW, the map may be wrong; {HINT}" if self.low else text


class IsometryProbe:
    """Geodesic distances from ``n_sources`` evenly spread source points, kept for scoring maps.

    :meth:`kept` scores a map X -> Y: the share of pairs (source point s,
    sample vertex x) with ``|d_X(s, x) - d_Y(f(s), f(x))| < KEPT + STRETCH d``
    (``d`` the mean of the two distances).  Solving on the target costs
    ``n_sources`` heat-method solves per map (fewer when images repeat).
    ``cache``: the source side's distance fields from the on-disk cache
    (written there when missing), as the spectra are.
    """

    def __init__(self, mesh_x, mesh_y, *, n_sources: int = 16, n_samples: int = 2000, seed: int = 0,
                 cache: bool = False):
        from .geodesic import DistanceSolver, farthest_point_sampling

        rng = np.random.default_rng(seed)
        self.sources = farthest_point_sampling(np.asarray(mesh_x.V), n_sources, start=int(rng.integers(mesh_x.n_vertices)))
        self.samples = np.sort(rng.choice(mesh_x.n_vertices, size=min(n_samples, mesh_x.n_vertices), replace=False))
        self._Dx = _source_fields(mesh_x, self.sources, self.samples, cache) / np.sqrt(mesh_x.area)
        self._solver_y = DistanceSolver(mesh_y.V, mesh_y.F)
        self._scale_y = np.sqrt(mesh_y.area)
        self.rows = np.unique(np.concatenate([self.sources, self.samples]))
        self._cache_y: dict[int, np.ndarray] = {}  # distance fields from target vertices already solved

    def kept(self, p2p_xy: np.ndarray, stretch: float = STRETCH) -> float:
        """Share of the sampled distances the map keeps (see the class docstring)."""
        p2p_xy = np.asarray(p2p_xy)
        return self._kept(p2p_xy[self.sources], p2p_xy[self.samples], stretch)

    def kept_at(self, images: np.ndarray, stretch: float = STRETCH) -> float:
        """:meth:`kept` from the images of :attr:`rows` only (``images[i]`` is the target vertex of ``rows[i]``)."""
        where = np.searchsorted(self.rows, np.concatenate([self.sources, self.samples]))
        img = np.asarray(images)[where]
        return self._kept(img[: len(self.sources)], img[len(self.sources):], stretch)

    def _kept(self, img_s: np.ndarray, img_x: np.ndarray, stretch: float) -> float:
        kept = 0
        for r, y in enumerate(img_s.tolist()):
            if y not in self._cache_y:
                if len(self._cache_y) > 256:
                    self._cache_y.clear()
                self._cache_y[y] = self._solver_y.from_vertex(y) / self._scale_y
            dy, dx = self._cache_y[y][img_x], self._Dx[r]
            kept += int(np.count_nonzero(np.abs(dy - dx) < KEPT + stretch * 0.5 * (dx + dy)))
        return kept / self._Dx.size


#: bump when the source fields' recipe changes, to invalidate the cached ones
FIELDS_VERSION = 1


def _source_fields(mesh, sources: np.ndarray, samples: np.ndarray, cache: bool) -> np.ndarray:
    """Heat-method distances from each of ``sources`` to ``samples`` on ``mesh`` (mesh units),
    (len(sources), len(samples)); read from and written to the on-disk cache when ``cache``
    (:mod:`icskm_core.cache`): a mesh matched again costs no solver and no solves on its side."""
    from importlib.metadata import version

    from . import cache as _cache
    from .geodesic import DistanceSolver

    key = None
    if cache:
        key = _cache.fields_key(mesh.fingerprint, f"isometry|v={FIELDS_VERSION}|pp3d={version('potpourri3d')}",
                                sources, samples)
        hit = _cache.load_arrays(key, ("D",))
        if hit is not None and hit["D"].shape == (len(sources), len(samples)):
            return hit["D"]
    solver = DistanceSolver(mesh.V, mesh.F)
    D = np.stack([solver.from_vertex(int(s))[samples] for s in sources])
    if key is not None:
        _cache.store_arrays(key, D=D)
    return D


def map_confidence(mesh_x, mesh_y, p2p_xy: np.ndarray, *, isometry: IsometryProbe | None = None,
                   orientation=None, seed: int = 0) -> Confidence:
    """The :class:`Confidence` of a map X -> Y (probes built unless given)."""
    from .orientation import OrientationProbe

    isometry = isometry or IsometryProbe(mesh_x, mesh_y, seed=seed)
    orientation = orientation or OrientationProbe(mesh_x, seed=seed)
    iso = isometry.kept(p2p_xy)
    o = orientation.score(mesh_y, np.asarray(p2p_xy)[orientation.rows])
    o01 = float(np.clip((o + 1) / 2, 0, 1))
    return Confidence(iso * o01, {"isometry": iso, "orientation": o01})


def map_agreement(mesh_y, p2p_a: np.ndarray, p2p_b: np.ndarray, rows: np.ndarray) -> float:
    """Share of the source vertices ``rows`` whose images under two maps lie within :data:`AGREE` x sqrt(area)."""
    Vy = np.asarray(mesh_y.V)
    d = np.linalg.norm(Vy[np.asarray(p2p_a)[rows]] - Vy[np.asarray(p2p_b)[rows]], axis=1) / np.sqrt(mesh_y.area)
    return float(np.mean(d < AGREE))


def with_agreement(conf: Confidence, agreement: float) -> Confidence:
    """``conf`` with the agreement part (its value multiplied by it)."""
    parts = {k: v for k, v in conf.parts.items() if k != "agreement"}
    base = float(np.prod(list(parts.values())))
    return Confidence(base * agreement, {**parts, "agreement": agreement})
