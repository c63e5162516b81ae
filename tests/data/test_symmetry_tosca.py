"""Symmetry floors of the symmetry issue on the first pose of every TOSCA class and a SCAPE shape.

For the landmark pairs of ``landmarks/<class>.sym.info``: at least 90 % are
sent within 0.05 sqrt(area) of their partner, and the axis landmarks within
0.05 of themselves.  Shapes that do not meet the floor yet are marked
``xfail(strict=True)`` with the measured figure, so a fix shows up as an
unexpected pass.
"""

import numpy as np
import pytest

from icskm_core import read_mesh
from icskm_core.bench import Dataset, read_sym_info
from icskm_core.geodesic import DistanceSolver
from icskm_core.io import read_pid
from icskm_core.symmetry import symmetry_map

pytestmark = [pytest.mark.data, pytest.mark.slow]

SHAPES = [("tosca", "wolf0"), ("tosca", "centaur0"), ("tosca", "horse0"), ("tosca", "dog0"), ("tosca", "gorilla1"),
          ("tosca", "cat0"), ("tosca", "david0"), ("scape", "mesh000")]
KNOWN_SHORT = {  # shape -> measured figure (benchmarks/symmetry_tosca.py, BENCHMARKS.md)
    "cat0": "12 of 16 pair directions within 0.05: the outer front- and back-leg junctions land 0.10 off",
    "horse0": "14 of 16 pair directions within 0.05",
}


@pytest.mark.parametrize("ds, name", [pytest.param(*s, marks=pytest.mark.xfail(strict=True, reason=KNOWN_SHORT[s[1]]))
                                      if s[1] in KNOWN_SHORT else s for s in SHAPES])
def test_symmetry_floor(data, ds, name):
    mesh = read_mesh(data / ds / "meshes" / f"{name}.off")
    r = symmetry_map(mesh)
    dset = Dataset(data / ds)
    pid = read_pid(dset.landmark_file(name, ".pid"))
    pairs, axis = read_sym_info(dset.landmark_file(name, ".sym.info"))
    sol = DistanceSolver(mesh.V, mesh.F)
    s = np.sqrt(mesh.area)
    d_pairs = np.r_[sol.between(pid[pairs[:, 1]], r.p2p[pid[pairs[:, 0]]]), sol.between(pid[pairs[:, 0]], r.p2p[pid[pairs[:, 1]]])] / s
    d_axis = sol.between(pid[axis], r.p2p[pid[axis]]) / s
    assert r.orientation < -0.5  # orientation-reversing
    assert np.mean(d_pairs <= 0.05) >= 0.9, np.round(d_pairs, 3)
    assert np.all(d_axis <= 0.05), np.round(d_axis, 3)
