"""Multiscale point descriptors from a spectrum, and how well a map keeps them.

The wave kernel signature (Aubry, Schlickewei and Cremers 2011) of a vertex
is, per energy ``e``, the mean over eigenpairs of ``phi_i(x)^2`` weighted by
a log-normal band ``exp(-(e - log lambda_i)^2 / 2 sigma^2)``.  Low energies
see the shape's large parts, high ones its fine detail; an isometry keeps
every one.  ICSKM itself never uses them: they are a cue independent of
the kernels it fits, for telling two maps apart that the kernels and the
distances rank alike (a body turned front to back keeps both).

Eleven lines of numpy are simpler than a dependency: pyFM has a WKS too,
but it is a benchmark peer here, not a dependency of the core.
"""

from __future__ import annotations

import numpy as np

__all__ = ["wks", "descriptor_distance", "DESCRIPTOR_ROWS", "compare_rows"]

#: how many random source vertices two maps are compared at (the runs' ranking and the init's careful probe)
DESCRIPTOR_ROWS = 3000


def compare_rows(n_x: int, seed: int) -> np.ndarray:
    """The source vertices two maps are compared at: ``DESCRIPTOR_ROWS`` of them (all if fewer), seeded."""
    return np.random.default_rng(seed).choice(n_x, min(DESCRIPTOR_ROWS, n_x), replace=False)


def wks(evals: np.ndarray, evecs: np.ndarray, *, n_energies: int = 32, k: int = 100, variance: float = 7.0) -> np.ndarray:
    """(n, n_energies) WKS over eigenpairs 1..k-1, each column scaled to unit RMS (so each energy counts alike).

    ``variance`` is the band's width in units of the spacing of the energies (Aubry et al.'s choice).
    """
    k = min(k, len(evals))
    lam, phi = np.maximum(np.asarray(evals[1:k]), 1e-12), np.asarray(evecs[:, 1:k])
    e = np.linspace(np.log(lam[0]), np.log(lam[-1]), n_energies)
    sigma = variance * (e[1] - e[0])
    W = np.exp(-(e[None, :] - np.log(lam)[:, None]) ** 2 / (2 * sigma**2))
    D = (phi**2) @ (W / W.sum(0)[None, :])
    return D / np.maximum(np.linalg.norm(D, axis=0)[None, :], 1e-300) * np.sqrt(len(D))


def descriptor_distance(D_x: np.ndarray, D_y: np.ndarray, p2p_xy: np.ndarray, rows: np.ndarray) -> float:
    """Mean distance between the descriptors of the source vertices ``rows`` and of their images (lower: kept)."""
    rows = np.asarray(rows)
    return float(np.mean(np.linalg.norm(D_x[rows] - D_y[np.asarray(p2p_xy)[rows]], axis=1)))
