"""The stress set's truth (benchmarks/stress_set.py): exact when a mesh is rewritten to itself, near when remeshed."""

import sys

import numpy as np
import pytest

from tests.conftest import ROOT

sys.path.insert(0, str(ROOT / "benchmarks"))
import stress_set  # noqa: E402


def test_the_truth_is_exact_on_a_mesh_rewritten_to_itself(blob_pair):
    X, _ = blob_pair
    assert np.array_equal(stress_set.truth_through_nearest(X.V, X.V), np.arange(X.n_vertices))
    # the same mesh with its vertices renumbered: the truth is the renumbering
    order = np.random.default_rng(0).permutation(X.n_vertices)  # new vertex r is old vertex order[r]
    truth = stress_set.truth_through_nearest(X.V, X.V[order])
    assert np.array_equal(order[truth], np.arange(X.n_vertices))


def test_a_remeshed_target_has_its_own_triangulation_and_a_near_truth(blob_pair):
    pytest.importorskip("gpytoolbox")
    _, Y = blob_pair
    V2, F2, truth = stress_set.make_variant(Y.V, Y.F, "remeshed", np.random.default_rng(0))
    assert len(V2) != len(Y.V) or not np.array_equal(F2, Y.F)
    edge = stress_set.mean_edge(Y.V, Y.F)
    gap = np.linalg.norm(V2[truth] - Y.V, axis=1)
    assert gap.max() < edge, (gap.max(), edge)  # every original vertex has a remeshed vertex within an edge
    assert 0.5 < len(V2) / len(Y.V) < 2.0, (len(V2), len(Y.V))  # about the same resolution
