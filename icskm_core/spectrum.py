"""Laplace-Beltrami spectrum: cotangent stiffness, lumped mass, eigenpairs.

Conventions: ``L`` is the cotangent stiffness matrix, positive
semi-definite (``L @ 1 = 0``); ``M`` the lumped (Voronoi) mass matrix.  The
mesh is scaled to unit area first, so eigenvalues of different shapes are
comparable.  Eigenvectors are M-orthonormal (``evecs.T @ M @ evecs = I``),
column 0 is the constant function.

The eigensolver is shift-invert Lanczos (ARPACK) with two changes over a
plain ``eigsh(L, k, M, sigma=...)``: a sparse LU with a symmetric ordering
and no pivoting, and, for large ``k``, *spectrum slicing*: the wanted range
is solved as consecutive overlapping windows, merged and checked (see
:func:`eigenpairs`).
"""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

log = logging.getLogger(__name__)

__all__ = ["laplacian", "eigenpairs", "Spectrum", "compute_spectrum", "compute_spectra"]

#: bump when the numerical recipe changes, to invalidate cached spectra
SPECTRUM_VERSION = 2  # 2: spectrum on the working set (largest component, clean faces)


def laplacian(V: np.ndarray, F: np.ndarray) -> tuple[sp.csc_matrix, sp.csc_matrix]:
    """Cotangent stiffness and Voronoi lumped mass.

    Parameters
    ----------
    V : (n, 3) float64 ndarray
    F : (m, 3) int64 ndarray

    Returns
    -------
    L : (n, n) csc_matrix
        Positive semi-definite stiffness, rows sum to zero.
    M : (n, n) csc_matrix
        Diagonal lumped mass; its trace is the surface area.
    """
    import igl

    L = -igl.cotmatrix(V, F)
    M = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)
    d = M.diagonal()
    if np.any(d <= 0):
        # unreferenced or fully degenerate vertices: give them a tiny mass so
        # the generalised problem stays definite (they decouple, eigenvalue large)
        tiny = max(float(d[d > 0].min()) if np.any(d > 0) else 1.0, 1e-300) * 1e-6
        d = np.where(d > 0, d, tiny)
        M = sp.diags(d).tocsc()
        L = (L + sp.diags(np.where(np.abs(L).sum(axis=1).A1 == 0, tiny, 0.0))).tocsc()
    return sp.csc_matrix(L), sp.csc_matrix(M)


# ---------------------------------------------------------------- eigensolver

#: below this many vertices one process does all the work (of one spectrum's
#: windows, or of several spectra): a worker process costs about a second to start
PARALLEL_MIN_VERTICES = 8000


def _solve_window(L, M, k, sigma, seed, ncv=None):
    """The ``k`` eigenpairs nearest ``sigma`` (a contiguous window), ascending."""
    A = (L - sigma * M).tocsc()
    # Symmetric ordering without pivoting: ~80x faster to factor than SuperLU's
    # default partial pivoting on these matrices.  Exact for sigma < 0 (A is
    # PD); for interior shifts the pairs are verified by their residuals.
    lu = sla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))
    op = sla.LinearOperator(A.shape, matvec=lu.solve, dtype=np.float64)
    v0 = np.random.default_rng(seed).standard_normal(A.shape[0])
    n = A.shape[0]
    ncv = min(n - 1, ncv or max(2 * k + 1, 20))
    evals, evecs = sla.eigsh(L, k=k, M=M, sigma=sigma, OPinv=op, v0=v0, ncv=ncv, tol=1e-10)
    order = np.argsort(evals)
    return evals[order], evecs[:, order]


def _complement(L, M, found, U):
    """Eigenpairs in span(U) that are M-orthogonal to span(found) (Rayleigh-Ritz).

    Handles degenerate clusters cut by a window edge: the new directions are
    found collectively (by the rank of the projected block), not vector by vector.
    """
    R = U - found @ (found.T @ (M @ U))  # (n, w): part of U outside span(found)
    G = R.T @ (M @ R)
    g, Z = np.linalg.eigh(0.5 * (G + G.T))
    sel = g > 0.25  # directions at least half outside the found space
    if not sel.any():
        return np.zeros(0), np.zeros((U.shape[0], 0))
    B = R @ (Z[:, sel] / np.sqrt(g[sel]))  # M-orthonormal basis of the new directions
    T = B.T @ (L @ B)
    theta, Y = np.linalg.eigh(0.5 * (T + T.T))
    return theta, B @ Y


def count_below(L, M, sigma: float) -> int:
    """Number of eigenvalues of ``L phi = lambda M phi`` below ``sigma`` (inertia of L - sigma M)."""
    lu = sla.splu((L - sigma * M).tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options=dict(SymmetricMode=True))
    return int((lu.U.diagonal() < 0).sum())


def residuals(L, M, evals, evecs) -> np.ndarray:
    """Residuals ``||L u - lambda M u||`` relative to ``(|lambda| + mean|lambda|) ||M u||``, (k,).

    The mean eigenvalue in the scale keeps the constant pair (lambda = 0)
    from dividing by zero.
    """
    Ls = sp.csr_matrix(L)
    m = M.diagonal()[:, None]
    num, mu = np.empty(len(evals)), np.empty(len(evals))
    for j in range(0, len(evals), 32):  # column blocks: the temporaries stay small
        U = np.ascontiguousarray(evecs[:, j : j + 32])
        MU = m * U
        R = Ls @ U
        R -= MU * evals[None, j : j + 32]
        num[j : j + 32] = np.sqrt(np.einsum("ij,ij->j", R, R))
        mu[j : j + 32] = np.sqrt(np.einsum("ij,ij->j", MU, MU))
    return num / ((np.abs(evals) + np.abs(evals).mean()) * mu + 1e-300)


def eigenpairs(L, M, k: int, *, window: int | None = 70, workers: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The ``k`` smallest eigenpairs of ``L phi = lambda M phi``.

    Parameters
    ----------
    L, M : (n, n) sparse
        Stiffness (PSD) and mass (diagonal, PD).
    k : int
        Number of eigenpairs, ``1 <= k < n``.
    window : int or None
        Pairs per spectral window (spectrum slicing); ``None`` solves all
        ``k`` in one shift-invert run (the plain method).
    workers : int or None
        Processes solving windows (1 or 2).  ``None``: 2 for a mesh of at
        least ``PARALLEL_MIN_VERTICES`` vertices on a machine with two or
        more cores, when called from a main process (not from a worker of
        :func:`compute_spectra` or of ``icskm bench``).

    Returns
    -------
    evals : (k,) float64 ndarray, ascending, ``evals[0] ~ 0``.
    evecs : (n, k) float64 ndarray, M-orthonormal.

    Notes
    -----
    ARPACK's work grows faster than linearly in the pairs wanted, so the
    range is cut into windows of ``window`` pairs: the first nearest a small
    negative shift (the lowest pairs), each next one centred just above the
    highest pair found, using the eigenvalue density seen so far, and
    overlapping it.  Windows are merged by M-projection (pairs already
    spanned are dropped, so degenerate clusters split by a window edge are
    completed, not duplicated); every pair's residual is checked at the end.

    With two workers, a helper process solves the window after the one
    being solved, placed by extrapolating the eigenvalue density (Weyl's law
    for the second window); a guess that misses the found range is dropped.
    """
    n = L.shape[0]
    if not 1 <= k < n:
        raise ValueError(f"k must be in [1, {n - 1}] for a mesh of {n} vertices, got {k}")
    t0 = time.perf_counter()
    shift = -1e-6 * float(np.mean(L.diagonal()) / np.mean(M.diagonal()))  # just below 0: L - shift M is PD
    if window is None or k <= window + 20 or n < 3 * window:
        evals, evecs = _solve_window(L, M, k, shift, 0)
        how = "1 window"
    else:
        if workers is None:
            import multiprocessing as mp

            workers = 2 if (n >= PARALLEL_MIN_VERTICES and (os.cpu_count() or 1) >= 2
                            and mp.parent_process() is None) else 1
        helper = _helper_pool() if workers >= 2 else None
        try:
            if helper is None:
                evals, evecs, nwin = _sliced(L, M, k, window, shift)
            else:
                from threadpoolctl import threadpool_limits

                with threadpool_limits(1):  # the helper takes the other core
                    evals, evecs, nwin = _sliced(L, M, k, window, shift, helper)
            how = f"{nwin} windows" + (", 2 processes" if helper is not None else "")
        except _SlicingFailed as exc:
            log.warning("spectrum slicing failed (%s); solving in one window", exc)
            evals, evecs = _solve_window(L, M, k, shift, 0)
            how = "1 window (fallback)"
        finally:
            if helper is not None:
                helper.close()
    if abs(evals[0]) < 1e-8 * max(1.0, abs(evals[-1])):
        evals[0] = 0.0
    log.info("eigenpairs: n=%d k=%d (%s) in %.2fs", n, k, how, time.perf_counter() - t0)
    return evals, evecs


class _SlicingFailed(RuntimeError):
    pass


class _Found:
    """The eigenpairs found so far: ``evals`` ascending; the eigenvectors kept
    in the blocks they were found in, gathered once at the end."""

    def __init__(self, L, M):
        self._L, self._M = sp.csr_matrix(L), M
        self._blocks: list[tuple[np.ndarray, np.ndarray]] = []
        self.evals = np.zeros(0)

    def __len__(self) -> int:
        return len(self.evals)

    def merge(self, w: np.ndarray, U: np.ndarray) -> int:
        """Add the pairs of a window (``w``, ``U``) not spanned yet; returns how many were new."""
        if self._blocks:
            # only pairs near the window's range can overlap it; the rest are M-orthogonal to U already
            lo = w[0] - 1e-3 * max(abs(w[0]), 1.0) - 0.05 * (w[-1] - w[0])
            near = np.concatenate([vecs[:, vals >= lo] for vals, vecs in self._blocks], axis=1)
            w, U = _complement(self._L, self._M, near, U)
        if len(w):
            self._blocks.append((w, U))
            self.evals = np.sort(np.concatenate([self.evals, w]))
        return len(w)

    def first(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The ``k`` lowest pairs, ascending, eigenvectors C-contiguous."""
        vals = np.concatenate([v for v, _ in self._blocks])
        which = np.concatenate([np.full(len(v), i) for i, (v, _) in enumerate(self._blocks)])
        col = np.concatenate([np.arange(len(v)) for v, _ in self._blocks])
        order = np.argsort(vals, kind="stable")[:k]
        out = np.empty((self._blocks[0][1].shape[0], len(order)))
        for i, (_, vecs) in enumerate(self._blocks):
            sel = np.flatnonzero(which[order] == i)
            out[:, sel] = vecs[:, col[order[sel]]]
        return vals[order], out


def _submit(helper, L, M, k, sigma, seed):
    try:
        return helper.submit("window", L, M, k, sigma, seed, k + 30)
    except Exception as exc:  # noqa: BLE001 - a broken helper: the caller solves alone
        log.warning("eigenpairs: the helper process is unavailable (%s)", exc)
        return None


def _collect(future):
    try:
        return future.result()
    except Exception as exc:  # noqa: BLE001 - any failure of the helper only costs its window
        log.warning("eigenpairs: a window solved in the helper process failed (%s)", exc)
        return None


class Helper:
    """A second process for the eigensolver (``python -m icskm_core._helper``):
    spectral windows of one spectrum, or whole spectra of other meshes.

    :meth:`submit` returns a future; the pickles travel on the helper's
    pipes from a thread of this process, so the caller keeps solving
    (see :mod:`icskm_core.subprocess_io` for why a plain subprocess).
    """

    def __init__(self):
        from concurrent.futures import ThreadPoolExecutor

        from .subprocess_io import start_child

        self._proc = start_child("icskm_core._helper", blas_threads=1)
        self._io = ThreadPoolExecutor(1, thread_name_prefix="icskm-eigen-helper")

    def submit(self, request: str, *args):
        """``request`` is ``"window"`` (the arguments of ``_solve_window``) or ``"spectrum"`` (of ``_spectrum_worker``)."""
        return self._io.submit(self._call, (request, args))

    def _call(self, args):
        import pickle

        pickle.dump(args, self._proc.stdin, protocol=pickle.HIGHEST_PROTOCOL)
        self._proc.stdin.flush()
        status, payload = pickle.load(self._proc.stdout)
        if status != "ok":
            raise RuntimeError(payload)
        return payload

    def close(self) -> None:
        """Stop the process at once (a window still being solved is dropped)."""
        self._proc.kill()
        self._proc.wait()
        for f in (self._proc.stdin, self._proc.stdout):
            try:
                f.close()
            except OSError:
                pass
        self._io.shutdown(wait=False, cancel_futures=True)


def _helper_pool() -> Helper | None:
    """A helper process, or None where one cannot start."""
    try:
        return Helper()
    except Exception as exc:  # noqa: BLE001
        log.warning("eigenpairs: no helper process (%s); solving in one process", exc)
        return None


def _sliced(L, M, k, window, shift, helper=None):
    n = L.shape[0]
    overlap = max(8, window // 7)
    if helper is not None:  # windows in pairs, one per process, as few rounds as ``window`` allows
        rounds = 1
        while (k + (2 * rounds - 1) * 2 * overlap) / (2 * rounds) > window:
            rounds += 1
        window = int(np.ceil((k + (2 * rounds - 1) * 2 * overlap) / (2 * rounds)))
    found = _Found(L, M)
    pending = None  # a window solved ahead by the helper process
    if helper is not None:
        # Weyl's law (N(lambda) ~ area lambda / 4 pi) places the second window
        # before the first is known; a wrong guess is only wasted work
        density = float(M.diagonal().sum()) / (4 * np.pi)
        pending = _submit(helper, L, M, window, (window - 2 * overlap + window / 2) / density, 1)
    found.merge(*_solve_window(L, M, window, shift, 0, window + 30))
    nwin = 1
    while len(found) < k:
        evals = found.evals
        top = evals[-1]
        # the found set is complete below the cluster at its top (a window edge
        # may have cut that cluster): the next window must reach below it
        edge = evals[np.searchsorted(evals, top * (1 - 2e-3))]
        if pending is not None:
            got, pending = _collect(pending), None
            if got is not None:
                nwin += 1
                if got[0][0] < edge * (1 - 1e-3) and got[0][-1] > top:
                    found.merge(*got)
                    continue
                log.debug("eigenpairs: a window solved ahead missed the found range (%.1f > %.1f)", got[0][0], edge)
        half = evals[len(evals) // 2 :]
        density = (len(half) - 1) / max(half[-1] - half[0], 1e-12)  # pairs per unit lambda
        want = min(window, k - len(evals) + 2 * overlap)
        centre = top + (want / 2 - overlap) / density
        ahead = len(evals) + want - overlap  # pairs known after this window, roughly
        if helper is not None and ahead < k:
            want2 = min(window, k - ahead + 4 * overlap)
            top2 = top + (want - overlap) / density
            pending = _submit(helper, L, M, want2, top2 + (want2 / 2 - 2 * overlap) / density, nwin + 1)
        for attempt in range(6):
            w, U = _solve_window(L, M, want, centre, nwin, want + 30)
            nwin += 1
            if w[0] < edge * (1 - 1e-3):
                break
            if attempt % 2:  # clusters wider than the window: widen it
                want = min(2 * want, n - 2)
            centre = edge + (centre - edge) / 3  # too little overlap: pull the window down
        else:
            raise _SlicingFailed("could not place an overlapping window")
        if not found.merge(w, U):
            raise _SlicingFailed("a window found no new eigenpairs")
    if pending is not None:
        pending.cancel()
    evals = found.evals
    # completeness: Sylvester's law of inertia counts the eigenvalues below a
    # shift in a gap; a Krylov window can miss members of a degenerate cluster
    j = k
    while j < len(evals) and evals[j] - evals[j - 1] <= 1e-6 * max(1.0, evals[j]):
        j += 1
    if j < len(evals):
        below = count_below(L, M, 0.5 * (evals[j - 1] + evals[j]))
        if below != j:
            raise _SlicingFailed(f"{below} eigenvalues lie below the shift, {j} were found")
    evals, evecs = found.first(k)
    res = residuals(L, M, evals, evecs)
    if res.max() > 1e-6:
        raise _SlicingFailed(f"inaccurate pairs (residual {res.max():.1e})")
    return evals, evecs, nwin


# ---------------------------------------------------------------- Spectrum

@dataclass(frozen=True)
class Spectrum:
    """Eigenpairs of a unit-area-normalised mesh.

    Attributes
    ----------
    evals : (k,) float64 ndarray
    evecs : (n, k) float64 ndarray
        M-orthonormal for the unit-area mass ``mass``.
    mass : (n,) float64 ndarray
        Lumped vertex areas of the unit-area mesh (sum to 1).
    scale : float
        Factor applied to the mesh (1 / sqrt(original area)).
    timings : dict
    """

    evals: np.ndarray
    evecs: np.ndarray
    mass: np.ndarray
    scale: float
    timings: dict = field(default_factory=dict, compare=False)
    from_cache: bool = field(default=False, compare=False)

    @property
    def k(self) -> int:
        return self.evals.shape[0]

    def truncated(self, k: int) -> "Spectrum":
        """The first ``k`` eigenpairs."""
        if k > self.k:
            raise ValueError(f"the spectrum has {self.k} eigenpairs, {k} were asked for")
        return Spectrum(self.evals[:k], self.evecs[:, :k], self.mass, self.scale, self.timings, self.from_cache)


#: fewest surface vertices a spectrum (and so a match) is computed for
MIN_VERTICES = 20


def working_set(mesh) -> tuple[np.ndarray, np.ndarray]:
    """The vertices and faces the spectrum is computed on.

    Degenerate (zero-area) and duplicate faces are dropped, since their
    cotangent weights are undefined or counted twice; of several connected
    components only the largest by area is kept (each component adds a zero
    eigenvalue, which would make the kernels meaningless); unreferenced
    vertices are left out.  The vertex order of the mesh is never changed:
    the rest of the vertices follow their nearest kept vertex (see
    :func:`compute_spectrum`).

    Returns
    -------
    core : (c,) int64 ndarray
        Kept vertex indices, increasing.
    F : (f, 3) int64 ndarray
        Kept faces, indexing into ``core``.
    """
    from scipy.sparse.csgraph import connected_components

    from .validation import face_defects

    V, F = np.asarray(mesh.V), np.asarray(mesh.F)
    degenerate, duplicate, dbl = face_defects(V, F)
    good = ~(degenerate | duplicate)
    F, dbl = F[good], dbl[good]
    n = len(V)
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]]])
    adj = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    n_comp, label = connected_components(adj, directed=False)
    if n_comp > 1 or len(F) < len(mesh.F):
        face_label = label[F[:, 0]]
        area = np.bincount(face_label, weights=dbl, minlength=n_comp)
        main = int(np.argmax(area))
        F = F[face_label == main]
        if n_comp > 1 and np.count_nonzero(area) > 1:
            log.warning("%s: the spectrum uses the largest of %d components (%.1f%% of the area); the other vertices "
                        "follow their nearest vertex on it", mesh.name, np.count_nonzero(area), 100 * area[main] / area.sum())
    core = np.unique(F)
    remap = np.full(n, -1, np.int64)
    remap[core] = np.arange(len(core))
    if len(core) < MIN_VERTICES:
        from .errors import MeshError

        raise MeshError(f"the mesh is too small for a spectrum: {len(core)} vertices on its surface, "
                        f"at least {MIN_VERTICES} are needed", mesh.path)
    return core, remap[F]


def _extend(mesh, core, evecs, mass):
    """Eigenvector rows for vertices outside the working set: those of the nearest kept vertex; mass 0."""
    from scipy.spatial import cKDTree

    n = mesh.n_vertices
    V = np.asarray(mesh.V)
    rest = np.setdiff1d(np.arange(n), core)
    near = core[cKDTree(V[core]).query(V[rest])[1]]
    full = np.empty((n, evecs.shape[1]))
    full[core] = evecs
    full[rest] = full[near]
    m = np.zeros(n)
    m[core] = mass
    return full, m


def _cached(mesh, k: int) -> Spectrum | None:
    """The cached spectrum of ``mesh`` for ``k`` (already clipped below the vertex count), or None."""
    from . import cache as _cache

    hit = _cache.load_spectrum(_cache.spectrum_key(mesh.fingerprint, k, SPECTRUM_VERSION), mesh.n_vertices, k)
    if hit is None:
        return None
    log.info("%s: spectrum (k=%d) from cache", mesh.name, k)
    evals, evecs, mass, scale = hit
    return Spectrum(evals, evecs, mass, scale, {"laplacian": 0.0, "eigen": 0.0}, from_cache=True)


def compute_spectrum(mesh, k: int = 200, *, cache: bool = True, window: int | None = 70,
                     workers: int | None = None) -> Spectrum:
    """Eigenpairs of ``mesh`` scaled to unit area, cached on disk.

    Parameters
    ----------
    mesh : Mesh
    k : int
        Eigenpairs wanted (clipped to ``n_vertices - 1`` with a warning).
    cache : bool
        Read and write the on-disk cache (see :mod:`icskm_core.cache`).
    window, workers : int or None
        See :func:`eigenpairs`.
    """
    from . import cache as _cache

    mesh.check_usable()
    n = mesh.n_vertices
    if k >= n:
        log.warning("%s: k=%d is not below the vertex count %d; using k=%d", mesh.name, k, n, n - 1)
        k = n - 1
    key = _cache.spectrum_key(mesh.fingerprint, k, SPECTRUM_VERSION)
    if cache:
        hit = _cached(mesh, k)
        if hit is not None:
            return hit
    t0 = time.perf_counter()
    scale = 1.0 / np.sqrt(mesh.area)
    core, F_core = working_set(mesh)
    k = min(k, len(core) - 1)
    L, M = laplacian(np.asarray(mesh.V)[core] * scale, F_core)
    t1 = time.perf_counter()
    evals, evecs = eigenpairs(L, M, k, window=window, workers=workers)
    t2 = time.perf_counter()
    mass = M.diagonal().copy()
    if evecs[:, 0] @ mass < 0:
        evecs[:, 0] *= -1  # the constant eigenfunction is positive, on every shape
    if len(core) < n:
        evecs, mass = _extend(mesh, core, evecs, mass)
    spec = Spectrum(evals, evecs, mass, float(scale), {"laplacian": t1 - t0, "eigen": t2 - t1})
    if cache:
        _cache.store_spectrum(key, spec.evals, spec.evecs, spec.mass, spec.scale)
    return spec


def _spectrum_worker(mesh, k, cache, window):
    """A spectrum solved in a helper process (whose BLAS has one thread): its windows one after the other."""
    return compute_spectrum(mesh, k, cache=cache, window=window, workers=1)


def compute_spectra(meshes, k: int = 200, *, cache: bool = True, window: int | None = 70,
                    parallel: bool = True) -> list[Spectrum]:
    """:func:`compute_spectrum` for several meshes, solved side by side.

    Each spectrum's ``timings`` are its own: the solve's phases, or
    ``{"load": seconds}`` for a cache hit.

    The shift-invert solve is mostly single-threaded sparse factorisation and
    solves under Python's GIL, so two threads were measured slower than one
    after the other; of several large uncached meshes every second one is
    solved in a helper process (:class:`Helper`) while this process solves
    the others (the cold ``icskm match`` of ``BENCHMARKS.md``).  Cached or
    small meshes are done in process.
    """
    meshes = list(meshes)
    out: list[Spectrum | None] = [None] * len(meshes)
    todo = []
    for i, mesh in enumerate(meshes):
        mesh.check_usable()
        t0 = time.perf_counter()
        hit = _cached(mesh, min(k, mesh.n_vertices - 1)) if cache else None
        if hit is not None:
            out[i] = replace(hit, timings={"load": time.perf_counter() - t0})
        else:
            todo.append(i)
    big = [i for i in todo if meshes[i].n_vertices >= PARALLEL_MIN_VERTICES]
    helper = _helper_pool() if parallel and len(big) >= 2 and (os.cpu_count() or 1) >= 2 else None
    if helper is not None:
        from threadpoolctl import threadpool_limits

        try:
            away = {i: helper.submit("spectrum", meshes[i], k, cache, window) for i in big[1::2]}
            with threadpool_limits(1):  # the helper takes the other core
                for i in big[::2]:
                    out[i] = compute_spectrum(meshes[i], k, cache=cache, window=window, workers=1)
            for i, f in away.items():
                out[i] = _collect(f)  # None on a failure: solved below, in process
        finally:
            helper.close()
        log.info("spectra of %d meshes solved in 2 processes", len(big))
    for i in todo:
        if out[i] is None:
            out[i] = compute_spectrum(meshes[i], k, cache=cache, window=window)
    return out
