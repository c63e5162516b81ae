"""On-disk cache of eigen-decompositions.

Entries live in ``$ICSKM_CACHE_DIR`` or the user's cache folder
(platformdirs), one ``.npz`` per (mesh fingerprint, k, recipe version).  They
are written atomically and carry a checksum of their arrays; an entry that
fails to load or to verify is deleted and recomputed.
"""

from __future__ import annotations

import hashlib
import io
import logging
import os
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

__all__ = ["cache_dir", "spectrum_key", "load_spectrum", "store_spectrum", "clear"]


def cache_dir() -> Path:
    """The folder holding cached spectra."""
    env = os.environ.get("ICSKM_CACHE_DIR")
    if env:
        return Path(env)
    import platformdirs

    return Path(platformdirs.user_cache_dir("icskm", appauthor=False)) / "spectra"


def spectrum_key(fingerprint: str, k: int, version: int) -> str:
    return hashlib.sha256(f"{fingerprint}|k={k}|v={version}".encode()).hexdigest()[:40]


def _checksum(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def load_spectrum(key: str, n: int, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, float] | None:
    """``(evals (k,), evecs (n, k), mass (n,), scale)`` stored under ``key``, or None (absent or corrupt:
    a corrupt entry is deleted).  An array store: :mod:`icskm_core.spectrum` builds the Spectrum."""
    path = cache_dir() / f"{key}.npz"
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            evals, evecs, mass = z["evals"], z["evecs"], z["mass"]
            scale, digest = float(z["scale"]), str(z["checksum"])
        ok = evals.shape == (k,) and evecs.shape == (n, k) and mass.shape == (n,) and digest == _checksum(evals, evecs, mass)
    except Exception as exc:  # any unreadable entry is a cache miss, never an error
        log.warning("cache entry %s is unreadable (%s); recomputing", path.name, exc)
        ok = False
    if not ok:
        log.warning("cache entry %s is corrupt; recomputing", path.name)
        try:
            path.unlink()
        except OSError:
            pass
        return None
    return evals, evecs, mass, scale


def store_spectrum(key: str, evals: np.ndarray, evecs: np.ndarray, mass: np.ndarray, scale: float) -> None:
    """Store the arrays under ``key`` (atomic; a cache that cannot be written only logs)."""
    from .io import atomic_write_bytes

    buf = io.BytesIO()
    np.savez(buf, evals=evals, evecs=evecs, mass=mass, scale=np.float64(scale),
             checksum=np.str_(_checksum(evals, evecs, mass)))
    try:
        atomic_write_bytes(cache_dir() / f"{key}.npz", buf.getvalue())
    except Exception as exc:  # a read-only cache folder must not fail the computation
        log.warning("could not write the spectrum cache (%s)", exc)


def clear() -> int:
    """Delete every cached spectrum; returns how many files were removed."""
    d = cache_dir()
    count = 0
    for p in d.glob("*.npz") if d.exists() else []:
        p.unlink()
        count += 1
    return count
