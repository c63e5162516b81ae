"""Map and landmark files, and atomic writes.

Every file the project writes goes through :func:`atomic_write_bytes`: a
temporary file in the same folder, flushed and fsync'ed, then renamed over
the target.  A killed process leaves either the old file or the new one,
never half of one.

Formats
-------
Map file
    Text, one line per source vertex: the 0-based target vertex it maps to.
    ``#`` comments allowed.
Landmark text file
    Lines ``i j`` (0-based source and target vertex), ``#`` comments allowed.
Landmark JSON file (the studio's)
    ``{"format": "icskm-landmarks", "version": 1, "source": {...},
    "target": {...}, "pairs": [{"name", "source", "target",
    "source_xyz", "target_xyz"}, ...]}``.
``.pid`` file (Princeton benchmark)
    One feature point per line, first column the 0-based vertex.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError, LandmarkError, MapFileError

__all__ = [
    "atomic_write_bytes",
    "atomic_write_text",
    "write_map",
    "read_map",
    "Landmarks",
    "read_landmarks",
    "write_landmarks_json",
    "read_pid",
]

LANDMARK_FORMAT = "icskm-landmarks"


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers never see a partial file."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise InputError(f"cannot write here ({exc.strerror})", path) from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Text flavour of :func:`atomic_write_bytes` (UTF-8)."""
    atomic_write_bytes(path, text.encode("utf-8"))


def _numeric_lines(path: Path, error_cls) -> list[list[str]]:
    if not path.exists():
        raise error_cls("no such file", path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise error_cls("not a text file", path) from None
    except OSError as exc:
        raise error_cls(f"cannot read the file ({exc.strerror})", path) from None
    return [ln.split("#", 1)[0].split() for ln in text.splitlines()]


# ---------------------------------------------------------------- maps

def write_map(path: str | os.PathLike, p2p: np.ndarray) -> None:
    """Write a point-to-point map (n,) of target indices, one per line."""
    p2p = np.asarray(p2p, dtype=np.int64).ravel()
    atomic_write_text(path, "\n".join(map(str, p2p.tolist())) + "\n")


def read_map(path: str | os.PathLike, n_source: int | None = None, n_target: int | None = None) -> np.ndarray:
    """Read a map file; check its length and range when the sizes are given.

    Raises
    ------
    MapFileError
        Missing file, non-integer entries, wrong length, indices out of range.
    """
    from .validation import check_map

    path = Path(path)
    rows = [r for r in _numeric_lines(path, MapFileError) if r]
    if not rows:
        raise MapFileError("the map file is empty", path)
    if any(len(r) != 1 for r in rows):
        i = next(i for i, r in enumerate(rows) if len(r) != 1)
        raise MapFileError(f"line {i + 1}: expected one target vertex index per line", path)
    try:
        p2p = np.array([int(r[0]) for r in rows], dtype=np.int64)
    except (ValueError, OverflowError):
        raise MapFileError("map entries must be integers", path) from None
    if n_source is not None and n_target is not None:
        p2p = check_map(p2p, n_source, n_target, path)
    return p2p


# ---------------------------------------------------------------- landmarks

@dataclass(frozen=True)
class Landmarks:
    """Landmark pairs and their names.

    Attributes
    ----------
    pairs : (p, 2) int64 ndarray
        Source vertex, target vertex.
    names : tuple of str
    """

    pairs: np.ndarray
    names: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.pairs)


def read_landmarks(path: str | os.PathLike) -> Landmarks:
    """Read landmark pairs from a text ``i j`` file or the studio's JSON file.

    Range checks need the meshes: see
    :func:`~icskm_core.validation.check_landmarks`.
    """
    path = Path(path)
    if not path.exists():
        raise LandmarkError("no such file", path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise LandmarkError(f"cannot read the file ({exc.strerror})", path) from None
    if raw.lstrip().startswith(b"{"):
        return _landmarks_from_json(raw, path)
    rows = _numeric_lines(path, LandmarkError)
    pairs, names = [], []
    for i, r in enumerate(rows):
        if not r:
            continue
        if len(r) < 2:
            raise LandmarkError(f"line {i + 1}: expected two vertex indices 'i j'", path)
        try:
            a, b = int(r[0]), int(r[1])
        except ValueError:
            raise LandmarkError(f"line {i + 1}: expected two integer vertex indices, got {' '.join(r[:2])!r}", path) from None
        pairs.append((a, b))
        names.append(" ".join(r[2:]) or f"L{len(pairs)}")
    if not pairs:
        raise LandmarkError("no landmark pairs in the file", path)
    return Landmarks(_index_array(pairs, path), tuple(names))


def _index_array(pairs, path) -> np.ndarray:
    try:
        return np.asarray(pairs, np.int64).reshape(-1, 2)
    except OverflowError:
        raise LandmarkError("a vertex index is far too large", path) from None


def _landmarks_from_json(raw: bytes, path: Path) -> Landmarks:
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise LandmarkError(f"not valid JSON ({exc})", path) from None
    if not isinstance(doc, dict) or doc.get("format") != LANDMARK_FORMAT:
        raise LandmarkError(f"JSON landmark files must have \"format\": \"{LANDMARK_FORMAT}\"", path)
    items = doc.get("pairs")
    if not isinstance(items, list):
        raise LandmarkError("\"pairs\" must be a list", path)
    pairs, names = [], []
    for i, it in enumerate(items):
        try:
            a, b = it["source"], it["target"]
            if not (isinstance(a, int) and isinstance(b, int)):
                raise TypeError
        except (KeyError, TypeError):
            raise LandmarkError(f"pair {i + 1}: needs integer \"source\" and \"target\" vertices", path) from None
        pairs.append((a, b))
        names.append(str(it.get("name") or f"L{i + 1}"))
    return Landmarks(_index_array(pairs, path), tuple(names))


def write_landmarks_json(path, pairs, names=None, *, source=None, target=None) -> None:
    """Write landmark pairs in the studio's JSON format.

    Parameters
    ----------
    pairs : (p, 2) int array
    names : sequence of str, optional
    source, target : Mesh, optional
        When given, file names, vertex counts and 3D positions are stored too.
    """
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    names = list(names) if names is not None else [f"L{i + 1}" for i in range(len(pairs))]
    doc = {"format": LANDMARK_FORMAT, "version": 1}
    for key, mesh in (("source", source), ("target", target)):
        if mesh is not None:
            doc[key] = {"file": mesh.path and os.path.basename(mesh.path), "n_vertices": mesh.n_vertices}
    items = []
    for (a, b), nm in zip(pairs.tolist(), names):
        it = {"name": nm, "source": a, "target": b}
        if source is not None:
            it["source_xyz"] = [round(float(c), 7) for c in source.V[a]]
        if target is not None:
            it["target_xyz"] = [round(float(c), 7) for c in target.V[b]]
        items.append(it)
    doc["pairs"] = items
    atomic_write_text(path, json.dumps(doc, indent=1) + "\n")


def read_pid(path: str | os.PathLike) -> np.ndarray:
    """Read a Princeton benchmark ``.pid`` file: (p,) int64 vertex indices."""
    path = Path(path)
    rows = [r for r in _numeric_lines(path, LandmarkError) if r]
    try:
        return np.array([int(float(r[0])) for r in rows], dtype=np.int64)
    except (ValueError, OverflowError):
        raise LandmarkError("the first column must hold vertex indices", path) from None
