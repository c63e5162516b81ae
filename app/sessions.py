"""Session files: a studio's whole state in one file, and the autosave offered back after a crash.

A session file is a zip (``.icskm``) of ``session.json`` and ``arrays.npz``:

- ``session.json``: ``format`` and ``version``; both meshes by path,
  vertex count and SHA-256 of the file's bytes; the landmark pairs with
  their names; the preset and every option; the colour mode, the texture
  choice, the truth by vertex order; the cameras; the last run's
  confidence;
- ``arrays.npz``: the map shown both ways (``p2p_xy``, ``p2p_yx``), a
  loaded ground-truth map (``truth_map``) and the source's texture
  coordinates (``texture_uv``), when there are.  The quality map is
  recomputed on opening; the error map comes back with the next run.

A mesh that moved or changed on disk since the session was saved is
reported (:class:`~icskm_core.errors.InputError`), never silently used.
No Qt, no VTK: the window passes the cameras in and applies them back.
"""

from __future__ import annotations

import hashlib
import io
import json
import logging
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from icskm_core.errors import InputError
from icskm_core.icskm import Options
from icskm_core.io import atomic_write_bytes

from .state import COLOUR_MODES, Landmarks, Texture

log = logging.getLogger(__name__)

__all__ = ["FORMAT", "VERSION", "SUFFIX", "save_session", "read_session", "SessionFile", "file_hash"]

FORMAT = "icskm-studio session"
VERSION = 1
SUFFIX = ".icskm"


def file_hash(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _mesh_entry(mesh) -> dict | None:
    if mesh is None or getattr(mesh, "path", None) is None:
        return None
    path = Path(mesh.path).resolve()
    return {"path": str(path), "n_vertices": int(mesh.n_vertices), "sha256": file_hash(path)}


def save_session(path, session, cameras: dict | None = None) -> None:
    """Write ``session`` (an :class:`app.model.Session`) and the cameras to ``path``, atomically."""
    lm = session.landmarks
    doc = {
        "format": FORMAT, "version": VERSION,
        "meshes": {side: _mesh_entry(getattr(session, side)) for side in ("source", "target")},
        "landmarks": {"source": list(lm.source), "target": list(lm.target), "names": list(lm.names)},
        "preset": session.preset,
        "options": session.options.as_dict(),
        "colour_mode": session.colour_mode,
        "texture": {"image": session.texture.image, "uv": session.texture.uv},
        "truth_by_order": bool(session.truth_by_order),
        "cameras": cameras or {},
        "confidence": None if session.confidence is None else session.confidence.as_dict(),
        "frame": None if (f := session.shown_frame()) is None else {"iteration": f.iteration, "distortion": f.distortion},
    }
    arrays = {k: np.asarray(v) for k, v in (("p2p_xy", session.p2p_xy), ("p2p_yx", session.p2p_yx),
                                            ("truth_map", session.truth_map), ("texture_uv", session.texture_uv))
              if v is not None}
    npz = io.BytesIO()
    np.savez_compressed(npz, **arrays)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("session.json", json.dumps(doc, indent=1))
        z.writestr("arrays.npz", npz.getvalue())
    atomic_write_bytes(path, buf.getvalue())


@dataclass
class SessionFile:
    """A session file read and checked: what :meth:`apply` puts into a session."""

    path: Path
    doc: dict
    arrays: dict = field(default_factory=dict)

    def mesh_paths(self) -> dict:
        return {side: (None if e is None else e["path"]) for side, e in self.doc["meshes"].items()}

    def apply(self, session) -> None:
        """Load the meshes (checked against their hashes first) and every saved state into ``session``."""
        from icskm_core import read_mesh

        meshes = {}
        for side, entry in self.doc["meshes"].items():
            if entry is None:
                continue
            p = Path(entry["path"])
            if not p.exists():
                raise InputError(f"the session's {side} mesh {p} is not there any more (moved or deleted): "
                                 "put it back, or open the meshes anew", self.path)
            if file_hash(p) != entry["sha256"]:
                raise InputError(f"the session's {side} mesh {p} changed on disk since the session was saved "
                                 "(its content differs): its landmarks and map would not fit it", self.path)
            meshes[side] = read_mesh(p)
            meshes[side].check_usable()
        for side in ("source", "target"):
            if side in meshes:
                session.set_mesh(side, meshes[side])
        d = self.doc
        opts = dict(d["options"])
        try:
            session.options = Options(**{k: v for k, v in opts.items() if k in Options.__dataclass_fields__})
        except (TypeError, ValueError) as exc:
            raise InputError(f"the session's options are not valid here ({exc})", self.path) from None
        session.preset = d.get("preset", session.preset)
        lm = d["landmarks"]
        session.landmarks = Landmarks(tuple(lm["source"]), tuple(lm["target"]), tuple(lm.get("names", ())))
        session.truth_by_order = bool(d.get("truth_by_order", False))
        if "truth_map" in self.arrays:
            session.truth_map = self.arrays["truth_map"]
        t = d.get("texture", {})
        session.texture = Texture(t.get("image", "colours"), t.get("uv", "cylinder"))
        uv = self.arrays.get("texture_uv")
        session.texture_uv = uv if uv is not None and session.source is not None and len(uv) == session.source.n_vertices \
            else None
        if "p2p_xy" in self.arrays and "p2p_yx" in self.arrays and session.target is not None:
            from icskm_core.distortion import LocalStretch

            f = d.get("frame") or {"iteration": 1, "distortion": 0.0}
            yx = self.arrays["p2p_yx"]
            quality = LocalStretch(session.target.V, session.target.area)(session.source.V, session.source.area, yx)
            # the error map is not saved: it needs the geodesic distances again, and comes with the next run
            session.set_result(self.arrays["p2p_xy"], yx, f["iteration"], f["distortion"], 0.0, quality, None)
        if d.get("confidence"):
            from icskm_core.confidence import Confidence

            c = dict(d["confidence"])
            value = c.pop("value")
            c.pop("low", None)
            session.confidence = Confidence(value, c)
        mode = d.get("colour_mode", "texture")
        session.colour_mode = mode if mode in COLOUR_MODES and mode != "symmetry" else "texture"
        if session.colour_mode == "error" and not session.ground_truth_known():
            session.colour_mode = "quality"
        session.restored()


def read_session(path) -> SessionFile:
    """Read and check a session file (one clear message for anything else)."""
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as z:
            doc = json.loads(z.read("session.json"))
            arrays = {}
            if "arrays.npz" in z.namelist():
                with np.load(io.BytesIO(z.read("arrays.npz")), allow_pickle=False) as a:
                    arrays = {k: np.asarray(a[k]) for k in a.files}
    except FileNotFoundError:
        raise InputError("no such file", path) from None
    except (zipfile.BadZipFile, KeyError, ValueError, OSError) as exc:
        raise InputError(f"not a session file of this studio ({exc})", path) from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise InputError("not a session file of this studio", path)
    if int(doc.get("version", 0)) > VERSION:
        raise InputError(f"a session file of a newer studio (version {doc['version']}; this one reads {VERSION})", path)
    for side in ("source", "target"):
        n = (doc.get("meshes", {}).get(side) or {}).get("n_vertices")
        if side == "source" and n is not None and "p2p_xy" in arrays and len(arrays["p2p_xy"]) != n:
            raise InputError("the session's map does not fit its source mesh", path)
    return SessionFile(path, doc, arrays)
