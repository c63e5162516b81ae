"""Spectral kernels: ``K(x, x') = sum_i g(lambda_i) phi_i(x) phi_i(x')``.

A kernel is given by its spectral filter ``g``: GPS uses ``1 / lambda``
(the constant function excluded), heat uses ``exp(-lambda t)``.  The
paper's normalised kernel is ``k(x, x') = K(x, x') / |K(x, x)|``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Kernel", "parse_kernel", "kernel_block", "normalised_block"]


@dataclass(frozen=True)
class Kernel:
    """A spectral kernel.

    Attributes
    ----------
    kind : {"gps", "heat"}
    t : float
        Diffusion time for ``heat`` (unit-area shapes), unused for ``gps``.
    """

    kind: str = "gps"
    t: float = 0.0

    def __post_init__(self):
        if self.kind not in ("gps", "heat"):
            raise ValueError(f"kernel must be 'gps' or 'heat:T', got {self.kind!r}")
        if self.kind == "heat" and not (np.isfinite(self.t) and self.t > 0):
            raise ValueError(f"heat kernel time must be a positive number, got {self.t!r}")

    def __str__(self) -> str:
        return "gps" if self.kind == "gps" else f"heat:{self.t:g}"

    def filter(self, evals: np.ndarray) -> np.ndarray:
        """Spectral weights ``g(lambda)``, (k,)."""
        evals = np.asarray(evals, dtype=np.float64)
        if self.kind == "gps":
            g = np.zeros_like(evals)
            nz = evals > 1e-9 * max(1.0, float(np.abs(evals).max(initial=0.0)))
            g[nz] = 1.0 / evals[nz]
            return g
        return np.exp(-evals * self.t)


def parse_kernel(spec: "str | Kernel") -> Kernel:
    """``"gps"`` or ``"heat:T"`` -> :class:`Kernel`."""
    if isinstance(spec, Kernel):
        return spec
    s = str(spec).strip().lower()
    if s == "gps":
        return Kernel("gps")
    if s.startswith("heat:"):
        try:
            t = float(s.split(":", 1)[1])
        except ValueError:
            raise ValueError(f"heat kernel needs a time, e.g. heat:0.01, got {spec!r}") from None
        return Kernel("heat", t)
    raise ValueError(f"kernel must be 'gps' or 'heat:T', got {spec!r}")


def kernel_block(P: np.ndarray, Q: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``K[a, b] = sum_i g_i P[a, i] Q[b, i]``: one GEMM.

    Parameters
    ----------
    P : (a, k) ndarray
        Eigenfunction values at the first set of points.
    Q : (b, k) ndarray
    g : (k,) ndarray
        Spectral filter.
    """
    return (P * g[None, :]) @ Q.T


def normalised_block(P: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Normalised kernel ``k(s, s') = K(s, s') / |K(s, s)|`` among rows of ``P``, (m, m)."""
    K = kernel_block(P, P, g)
    d = np.abs(np.diag(K)).copy()
    d[d == 0] = 1.0
    return K / d[:, None]
