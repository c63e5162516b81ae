"""On-disk cache of eigen-decompositions, and of other per-mesh arrays.

Entries live in ``$ICSKM_CACHE_DIR`` or the user's cache folder
(platformdirs), one ``.npz`` per (mesh fingerprint, k, recipe version); the
distance fields below are the ``fields-*.npz``.  They are written atomically
and carry a checksum of their arrays; an entry that fails to load or to
verify is deleted and recomputed.

Beside the spectra the same store keeps the confidence's geodesic distance
fields from a mesh's own probe points (:class:`~icskm_core.confidence.IsometryProbe`):
a mesh matched again (the studio's loop, a benchmark's other pairs) does not
solve them again (:func:`load_arrays`, :func:`store_arrays`).
"""

from __future__ import annotations

import hashlib
import io
import logging
import os
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

__all__ = ["cache_dir", "spectrum_key", "fields_key", "load_spectrum", "store_spectrum", "load_arrays", "store_arrays", "clear"]


def cache_dir() -> Path:
    """The folder holding cached spectra."""
    env = os.environ.get("ICSKM_CACHE_DIR")
    if env:
        return Path(env)
    import platformdirs

    return Path(platformdirs.user_cache_dir("icskm", appauthor=False)) / "spectra"


def spectrum_key(fingerprint: str, k: int, version: int) -> str:
    return hashlib.sha256(f"{fingerprint}|k={k}|v={version}".encode()).hexdigest()[:40]


def fields_key(fingerprint: str, recipe: str, *index_arrays: np.ndarray) -> str:
    """The key of a mesh's distance fields: its fingerprint, the recipe (versions) and the vertices they
    are solved from and read at; the ``fields-`` prefix tells them from spectra (``icskm cache info``)."""
    h = hashlib.sha256(f"{fingerprint}|{recipe}".encode())
    for a in index_arrays:
        h.update(np.asarray(a, np.int64).tobytes())
    return "fields-" + h.hexdigest()[:40]


def _checksum(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def load_arrays(key: str, names: tuple[str, ...], checked: tuple[str, ...] | None = None) -> dict | None:
    """The arrays ``names`` stored under ``key`` (:func:`store_arrays`), or None (absent or corrupt: a
    corrupt entry is deleted).  ``checked``: the arrays the checksum covers, as stored (default all).
    The caller checks their shapes."""
    path = cache_dir() / f"{key}.npz"
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {n: z[n] for n in names}
            ok = str(z["checksum"]) == _checksum(*(arrays[n] for n in (checked or names)))
    except Exception as exc:  # any unreadable entry is a cache miss, never an error
        log.warning("cache entry %s is unreadable (%s); recomputing", path.name, exc)
        ok = False
    if not ok:
        log.warning("cache entry %s is corrupt; recomputing", path.name)
        _forget(path)
        return None
    return arrays


def store_arrays(key: str, checked: tuple[str, ...] | None = None, **arrays) -> None:
    """Store ``arrays`` under ``key`` with the checksum of ``checked`` (default all; atomic; a cache that
    cannot be written only logs)."""
    from .io import atomic_write_bytes

    buf = io.BytesIO()
    np.savez(buf, **arrays, checksum=np.str_(_checksum(*(arrays[n] for n in (checked or arrays)))))
    try:
        atomic_write_bytes(cache_dir() / f"{key}.npz", buf.getvalue())
    except Exception as exc:  # a read-only cache folder must not fail the computation
        log.warning("could not write the cache (%s)", exc)


def _forget(path: Path) -> None:
    try:
        path.unlink()
    except OSError:
        pass


#: a spectrum's checksum covers these (the entries written before the other arrays joined the store stay valid)
_SPECTRUM_CHECKED = ("evals", "evecs", "mass")


def load_spectrum(key: str, n: int, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, float] | None:
    """``(evals (k,), evecs (n, k), mass (n,), scale)`` stored under ``key``, or None (absent or corrupt:
    a corrupt entry is deleted).  An array store: :mod:`icskm_core.spectrum` builds the Spectrum."""
    hit = load_arrays(key, ("evals", "evecs", "mass", "scale"), checked=_SPECTRUM_CHECKED)
    if hit is None:
        return None
    evals, evecs, mass = hit["evals"], hit["evecs"], hit["mass"]
    if not (evals.shape == (k,) and evecs.shape == (n, k) and mass.shape == (n,)):
        log.warning("cache entry %s is corrupt; recomputing", f"{key}.npz")
        _forget(cache_dir() / f"{key}.npz")
        return None
    return evals, evecs, mass, float(hit["scale"])


def store_spectrum(key: str, evals: np.ndarray, evecs: np.ndarray, mass: np.ndarray, scale: float) -> None:
    """Store the arrays under ``key`` (atomic; a cache that cannot be written only logs)."""
    store_arrays(key, checked=_SPECTRUM_CHECKED, evals=evals, evecs=evecs, mass=mass, scale=np.float64(scale))


def clear() -> int:
    """Delete every cached spectrum; returns how many files were removed."""
    d = cache_dir()
    count = 0
    for p in d.glob("*.npz") if d.exists() else []:
        p.unlink()
        count += 1
    return count
