"""Landmark points of one shape in other tools' files: MeshLab's PickedPoints ``.pp`` and
3D Slicer's markups ``.mrk.json``.

Both store 3D positions with names, one file per shape; a pair of files (the
source's, the target's) makes landmark pairs, in file order.  Positions are
snapped to the nearest vertex (the distance is logged when it is large).

3D Slicer writes markups in LPS coordinates by default (``coordinateSystem``
``"LPS"``), and since Slicer 4.11 it also reads and writes model files in LPS:
the positions of an LPS markups file are in the mesh file's own coordinates.
A file that says ``"RAS"`` has its first two coordinates negated back.
Written files say ``"LPS"``.
"""

from __future__ import annotations

import json
import logging
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .errors import LandmarkError
from .io import atomic_write_text

log = logging.getLogger(__name__)

__all__ = ["POINT_SUFFIXES", "read_points", "write_points", "snap", "read_pairs", "write_pair"]

POINT_SUFFIXES = (".pp", ".mrk.json")
#: snapping farther than this (units of sqrt(area)) is logged: the file may belong to another mesh
FAR = 0.02


def _kind(path) -> str:
    name = str(path).lower()
    if name.endswith(".pp"):
        return "pp"
    if name.endswith(".mrk.json") or name.endswith(".json"):
        return "mrk"
    raise LandmarkError("landmark points must be MeshLab .pp or 3D Slicer .mrk.json", path)


def _read_pp(path) -> tuple[np.ndarray, list]:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise LandmarkError(f"not a MeshLab PickedPoints file ({exc})", path) from None
    pts, names = [], []
    for p in root.iter("point"):
        if p.get("active", "1") == "0":
            continue
        try:
            pts.append([float(p.get("x")), float(p.get("y")), float(p.get("z"))])
        except (TypeError, ValueError):
            raise LandmarkError("a <point> without numeric x, y, z", path) from None
        names.append(p.get("name") or "")
    return np.array(pts, float).reshape(-1, 3), names


def _read_mrk(path) -> tuple[np.ndarray, list]:
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
        markups = doc["markups"]
    except (ValueError, KeyError, TypeError) as exc:
        raise LandmarkError(f"not a 3D Slicer markups file ({exc})", path) from None
    pts, names = [], []
    for m in markups:
        ras = str(m.get("coordinateSystem", "LPS")).upper() == "RAS"
        for c in m.get("controlPoints", []):
            pos = c.get("position")
            if pos is None or len(pos) != 3:
                continue  # an undefined point (Slicer keeps placeholders)
            p = np.asarray(pos, float)
            pts.append(p * np.array([-1.0, -1.0, 1.0]) if ras else p)
            names.append(c.get("label") or "")
    return np.array(pts, float).reshape(-1, 3), names


def snap(mesh, points: np.ndarray, path=None) -> np.ndarray:
    """The vertex nearest each point."""
    from scipy.spatial import cKDTree

    d, idx = cKDTree(np.asarray(mesh.V)).query(np.asarray(points, float))
    far = d / np.sqrt(mesh.area) > FAR
    if far.any():
        log.warning("%s: %d of %d points are over %.2f sqrt(area) from %s (the largest %.3f): another mesh's?",
                    path, int(far.sum()), len(d), FAR, mesh.name, float(d.max() / np.sqrt(mesh.area)))
    return idx.astype(np.int64)


def read_points(path, mesh) -> tuple[np.ndarray, list]:
    """``(vertex ids, names)`` of the points in a ``.pp`` or ``.mrk.json`` file, snapped to ``mesh``."""
    if not Path(path).exists():
        raise LandmarkError("no such file", path)
    pts, names = (_read_pp if _kind(path) == "pp" else _read_mrk)(path)
    if not len(pts):
        raise LandmarkError("the file holds no points", path)
    return snap(mesh, pts, path), names


def write_points(path, mesh, vertices, names=None) -> None:
    """The vertices' positions as a ``.pp`` or ``.mrk.json`` file (by its name), atomically."""
    P = np.asarray(mesh.V, float)[np.asarray(vertices, np.int64)]
    names = list(names or [""] * len(P))
    names = [n or f"F-{i + 1}" for i, n in enumerate(names)]
    if _kind(path) == "pp":
        root = ET.Element("PickedPoints")
        doc = ET.SubElement(root, "DocumentData")
        ET.SubElement(doc, "DataFileName", name=Path(getattr(mesh, "path", "") or mesh.name).name)
        for p, n in zip(P, names):
            ET.SubElement(root, "point", x=f"{p[0]:.9g}", y=f"{p[1]:.9g}", z=f"{p[2]:.9g}", active="1", name=n)
        atomic_write_text(path, '<!DOCTYPE PickedPoints>\n' + ET.tostring(root, encoding="unicode") + "\n")
        return
    doc = {"@schema": "https://raw.githubusercontent.com/slicer/slicer/master/Modules/Loadable/Markups/Resources/"
                      "Schema/markups-schema-v1.0.3.json#",
           "markups": [{"type": "Fiducial", "coordinateSystem": "LPS", "coordinateUnits": "mm",
                        "controlPoints": [{"id": str(i + 1), "label": n, "position": [float(v) for v in p],
                                           "positionStatus": "defined"} for i, (p, n) in enumerate(zip(P, names))]}]}
    atomic_write_text(path, json.dumps(doc, indent=2) + "\n")


def read_pairs(path, path_target, mesh_x, mesh_y) -> tuple[np.ndarray, list]:
    """Landmark pairs ``(p, 2)`` and names from the studio's JSON or ``i j`` text (one file), or from one
    file per shape: two ``.pid`` files, or two ``.pp`` / ``.mrk.json`` files (snapped to the meshes)."""
    from .io import read_landmarks, read_pid

    name = str(path).lower()
    per_shape = name.endswith(".pid") or name.endswith(POINT_SUFFIXES)
    if path_target is None and not per_shape:
        lmk = read_landmarks(path)
        return lmk.pairs, list(lmk.names)
    if path_target is None:
        raise LandmarkError("this file lists one shape's points: give the source's and the target's", path)
    if name.endswith(".pid"):
        (px, nx), (py, ny) = (read_pid(path), []), (read_pid(path_target), [])
    else:
        (px, nx), (py, ny) = read_points(path, mesh_x), read_points(path_target, mesh_y)
    if len(px) != len(py):
        raise LandmarkError(f"the two files list {len(px)} and {len(py)} points", path)
    names = [a or b for a, b in zip(nx or [""] * len(px), ny or [""] * len(px))]
    return np.stack([px, py], 1), names


def write_pair(path_x, path_y, mesh_x, mesh_y, pairs, names=None) -> None:
    """Landmark pairs as one ``.pp`` or ``.mrk.json`` file per shape; ``path_y`` None: the source's name
    with ``_target`` (``_source`` dropped)."""
    p = Path(path_x)
    if path_y is None:
        suffix = ".mrk.json" if p.name.lower().endswith(".mrk.json") else p.suffix
        stem = p.name[: len(p.name) - len(suffix)].replace("_source", "")
        path_y = p.with_name(stem + "_target" + suffix)
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    write_points(path_x, mesh_x, pairs[:, 0], names)
    write_points(path_y, mesh_y, pairs[:, 1], names)
