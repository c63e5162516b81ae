"""Symmetry floors of the symmetry issue on the first pose of every TOSCA class and a SCAPE shape.

For the landmark pairs of ``landmarks/<class>.sym.info``: at least 90 % are
sent within 0.05 sqrt(area) of their partner, and the axis landmarks within
0.05 of themselves.  Shapes that do not meet the floor are marked
``xfail(strict=True)`` with the measured figure, so a change shows up as an
unexpected pass.

Why they do not: a few annotated pairs are not mirror pairs of the shape.
``trilaterate_mirrors`` places the mirror of each landmark from its
geodesic distances to the other landmarks alone; on cat0 the outer leg
junctions (4-10, 6-8) and on horse0 the outer back-leg junctions (6-8) lie
0.05-0.10 from their annotated partners, and the map lands on the
trilaterated point instead.  The second test holds every shape to the floor on
the pairs whose annotation agrees with the trilaterated mirrors, and asks
that every miss be such a pair, with the map nearer the trilaterated mirror
than the annotation.
"""

import functools

import numpy as np
import pytest

from icskm_core import read_mesh
from icskm_core.bench import Dataset, read_sym_info
from icskm_core.evaluate import symmetry_landmark_errors
from icskm_core.io import read_pid
from icskm_core.symmetry import symmetry_map

pytestmark = [pytest.mark.data, pytest.mark.slow]

SHAPES = [("tosca", "wolf0"), ("tosca", "centaur0"), ("tosca", "horse0"), ("tosca", "dog0"), ("tosca", "gorilla1"),
          ("tosca", "cat0"), ("tosca", "david0"), ("scape", "mesh000")]
KNOWN_SHORT = {  # shape -> measured figure (benchmarks/symmetry_tosca.py, BENCHMARKS.md)
    "cat0": "12 of 16 pair directions within 0.05: the annotated outer leg junctions are 0.09-0.10 off their mirrors",
    "horse0": "14 of 16 pair directions within 0.05: the annotated outer back-leg junctions are 0.05-0.08 off",
}


@functools.lru_cache(maxsize=None)
def _scores(data, ds, name):
    mesh = read_mesh(data / ds / "meshes" / f"{name}.off")
    r = symmetry_map(mesh)
    dset = Dataset(data / ds)
    pairs, axis = read_sym_info(dset.landmark_file(name, ".sym.info"))
    return dict(symmetry_landmark_errors(mesh, r.p2p, read_pid(dset.landmark_file(name, ".pid")), pairs, axis),
                orientation=r.orientation)


@pytest.mark.parametrize("ds, name", [pytest.param(*s, marks=pytest.mark.xfail(strict=True, reason=KNOWN_SHORT[s[1]]))
                                      if s[1] in KNOWN_SHORT else s for s in SHAPES])
def test_symmetry_floor(data, ds, name):
    r = _scores(data, ds, name)
    assert r["orientation"] < -0.5  # orientation-reversing
    assert np.mean(r["pairs"] <= 0.05) >= 0.9, np.round(r["pairs"], 3)
    assert np.all(r["axis"] <= 0.05), np.round(r["axis"], 3)


@pytest.mark.parametrize("ds, name", SHAPES)
def test_symmetry_floor_against_the_annotations_own_mirrors(data, ds, name):
    r = _scores(data, ds, name)
    ok = r["offset"] <= 0.05  # directions whose annotated partner is where the other landmarks put it
    miss = r["pairs"] > 0.05
    assert ok.mean() >= 0.6, np.round(r["offset"], 3)  # the check keeps most of the annotation
    assert np.mean(r["pairs"][ok] <= 0.05) >= 0.9, np.round(r["pairs"][ok], 3)
    # every miss is explained: its annotation is off the mirror, and the map is nearer the mirror than it
    assert np.all(r["offset"][miss] > 0.05), np.round(r["offset"][miss], 3)
    assert np.all(r["mirror"][miss] < r["pairs"][miss]), (np.round(r["mirror"][miss], 3), np.round(r["pairs"][miss], 3))
    assert np.all(r["axis"] <= 0.05), np.round(r["axis"], 3)
