"""Named parameter sets for :class:`~icskm_core.icskm.Options`.

``paper``
    Algorithm 1 with the paper's settings (k = 200 fixed, 45 iterations,
    2000 samples, beta = 0.1, GPS).
``default``
    The recipe measured best on the TOSCA pairs tried: the same algorithm
    with a coarse-to-fine schedule for k (10 -> 200), beta = 1 (the notes
    measured the literal recipe short of the paper on cat0 -> cat6) and
    samples drawn by vertex area (45 TOSCA pairs, automatic init: 80.5 / 94.4
    within 0.025 / 0.05, against 78.6 / 93.0 drawn uniformly; BENCHMARKS.md
    has this preset's figures).
    For speed, the sample's images between iterations are searched among
    2000 random target vertices, and the dense maps by an inverted file
    (both measured not to change the accuracy; see BENCHMARKS.md).
``accurate``
    ``default`` followed by 3 iterations of the bijective refinement
    (:mod:`icskm_core.refine`) on every vertex: more accurate at the finest
    thresholds, slower on large meshes (see BENCHMARKS.md).
``thorough``
    ``accurate`` with 3 runs of the iterations (``restarts``): from the
    automatic init's runner-up starts when it has any (a human turned front
    to back fits the kernels about as well as the true map), else from a
    fresh automatic init with the next seed (its random probes decide, on
    dog1 -> dog0, whether the map folds the tail onto a leg).
    From landmarks, the second run starts from the automatic start and the
    later ones from fresh automatic inits, the landmarks kept in every sample
    (5 landmarks can leave a map mirrored).  Among the runs that keep
    orientation, the one with the lowest pullback residual is kept (after a
    landmark start the most confident, ``pipeline.LANDMARK_RANK``).  About 1.7x the time of ``accurate`` per TOSCA pair (BENCHMARKS.md).

Adaptive effort (``max_runs``): ``default`` and ``accurate`` make up to 3
runs, ``thorough`` up to 5: past the planned runs, the automatic init's
runner-up starts are always run (two confident runs that disagree lower
the confidence: the shape is ambiguous there), and more starts are tried
while the best run is unsure (confidence below ``UNSURE`` = 0.8 after an
automatic start, chosen leave one class out in BENCHMARKS.md; below ``LOW``
after a landmark start: :mod:`icskm_core.confidence`).
A pair whose first run is confident and whose init found no runner-up
costs what it cost before.  ``paper`` makes one run.

An automatic map below ``OTHER_WAY`` is checked the other way in every
preset but ``paper`` (``other_way``): the target matched to the source,
read back, kept when it disagrees and is the more confident
(:func:`~icskm_core.pipeline.other_way_wins`; BENCHMARKS.md, *The other way*).

A landmark start is read twice in every preset but ``paper``
(``landmark_zoomout``): ZoomOut from the run's map, refined, is a
candidate beside the run (:mod:`icskm_core.zoomout`, on every vertex, from
the run's 30 x 30 functional map; kept unless the run is more confident by
more than 0.04, ``pipeline.ZOOMOUT_MARGIN``).  It also has two starts
(``landmark_auto``): the automatic start, the landmarks pinned, runs beside
the landmarks' own, and the more confident of the two is kept
(``pipeline.LANDMARK_RANK``; BENCHMARKS.md, *Two starts*).  And a third
candidate (``landmark_fit="wks"``): ZoomOut from a 30 x 30 functional map
fitted to the landmarks' distance descriptors and the WKS (pyFM's pipeline,
with this engine's spectra and the landmarks pinned), refined, kept only when
it is more confident than the candidate kept before by 0.06 or more
(``pipeline.FIT_MARGIN``; BENCHMARKS.md, *The descriptor map*).  It costs
about 30 % more time per landmark start.
"""

from __future__ import annotations

from .icskm import Options

__all__ = ["PRESETS", "PRESET_NOTES", "describe_presets"]

PRESETS: dict[str, Options] = {
    "paper": Options(),
    "default": Options(k_start=10, beta=1.0, nn_points=2000, dense_nn="ivf", sampling="area", max_runs=3,
                       landmark_zoomout=True, landmark_auto=True, landmark_fit="wks", other_way=True),
    "accurate": Options(k_start=10, beta=1.0, nn_points=2000, dense_nn="ivf", sampling="area", polish=3, max_runs=3,
                        landmark_zoomout=True, landmark_auto=True, landmark_fit="wks", other_way=True),
    "thorough": Options(k_start=10, beta=1.0, nn_points=2000, dense_nn="ivf", sampling="area", polish=3, restarts=3,
                        max_runs=5, landmark_zoomout=True, landmark_auto=True, landmark_fit="wks", other_way=True),
}

#: one line per preset, for every place that offers the choice (CLI help, the studio's menu and tooltips)
PRESET_NOTES: dict[str, str] = {
    "paper": "Algorithm 1 as published (k = 200 fixed, 45 iterations, beta 0.1)",
    "default": "the measured best recipe: coarse-to-fine k, beta 1, area-weighted samples, up to 3 runs while unsure",
    "accurate": "default plus the bijective refinement of the final maps",
    "thorough": "accurate with 3 restarts (up to 5 while unsure), the smoothest map kept",
}
assert PRESET_NOTES.keys() == PRESETS.keys()


def describe_presets() -> str:
    """Every preset and its line, for help texts."""
    return "; ".join(f"{name}: {note}" for name, note in PRESET_NOTES.items())
