"""Session state, free of Qt and VTK.

Widgets subscribe with :meth:`Session.subscribe` and turn clicks into calls
such as ``session.pick("source", vertex)``; the session notifies
``(event, payload)`` to every subscriber.  Events: ``mesh`` (side),
``landmarks``, ``map`` (iteration), ``history`` (replayed iteration),
``symmetry``.

Landmarks form pairs in order: the i-th pick on the source pairs with the
i-th pick on the target.  Every landmark edit is undoable and autosaved.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from icskm_core import PRESETS, Options, read_mesh
from icskm_core.errors import InputError, LandmarkError

from .state import COLOUR_MODES, Frame, Landmarks, Texture, same_triangulation

log = logging.getLogger(__name__)

ASSETS = Path(__file__).resolve().parents[1] / "assets"


@dataclass
class Session:
    source: object = None
    target: object = None
    options: Options = field(default_factory=lambda: PRESETS["paper"])
    landmarks: Landmarks = field(default_factory=Landmarks)
    p2p_xy: np.ndarray | None = None
    p2p_yx: np.ndarray | None = None
    frames: list = field(default_factory=list)
    symmetry: object = None  # SymmetryResult of the source, when computed
    preset: str = "paper"
    colour_mode: str = "texture"
    texture: Texture = field(default_factory=Texture)
    texture_uv: np.ndarray | None = None  # the source's texture coordinates for an image texture, (n_x, 2)
    truth_by_order: bool = False  # the user's (or the files') word that vertex i matches vertex i
    truth_map: np.ndarray | None = None  # a ground-truth map file, source -> target
    confidence: object = None  # the last run's Confidence
    landmark_check: tuple | None = None  # (pairs, LandmarkCheck) of the last run's landmarks
    evaluation: object = None  # the last run's Evaluation (the truth known)
    repick: bool = False  # the next pick moves the selected landmark instead of adding one
    autosave_path: Path | None = None
    dirty: bool = False
    _shown: int = -1  # the frame shown (the replay)
    _undo: list = field(default_factory=list, repr=False)
    _redo: list = field(default_factory=list, repr=False)
    _subs: list = field(default_factory=list, repr=False)

    # ------------------------------------------------------------ events
    def subscribe(self, fn) -> None:
        self._subs.append(fn)

    def _emit(self, event: str, payload=None) -> None:
        for fn in list(self._subs):
            fn(event, payload)

    # ------------------------------------------------------------ meshes
    def load(self, side: str, path) -> None:
        """Read a mesh; on error raise InputError and keep the session as it was."""
        if side not in ("source", "target"):
            raise ValueError(side)
        mesh = read_mesh(path)
        mesh.check_usable()
        self.set_mesh(side, mesh)

    def set_mesh(self, side: str, mesh) -> None:
        """A mesh already read: the map, the landmarks and the truth start afresh."""
        setattr(self, side, mesh)
        self.p2p_xy = self.p2p_yx = None
        self.frames = []
        self._shown = -1
        self.confidence = self.landmark_check = self.evaluation = None
        if side == "source":
            self.symmetry = None
            self.texture_uv = None
            if mesh.uv is not None:  # the file's own texture coordinates (OBJ vt) are what its author meant
                self.texture = Texture(self.texture.image, "file")
            elif self.texture.uv == "file":
                self.texture = Texture(self.texture.image, "cylinder")
        self.truth_map = None
        self.truth_by_order = same_triangulation(self.source, self.target)
        self._set_landmarks(Landmarks(), undoable=False)
        self._undo.clear()
        self._redo.clear()
        self.dirty = False
        if self.colour_mode == "error" and not self.ground_truth_known():
            self.colour_mode = "quality"
        self._emit("mesh", side)

    # ------------------------------------------------------------ truth and views
    def ground_truth_known(self) -> bool:
        """A truth to measure the map against: a ground-truth map file, or vertex order (the user's
        word, on by default when both files have the same triangles: :func:`same_triangulation`).
        Cheap: asked on every frame and panel refresh; :meth:`truth` builds the arrays."""
        if self.source is None or self.target is None:
            return False
        return self.truth_map is not None or (self.truth_by_order and self.source.n_vertices == self.target.n_vertices)

    def truth(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(truth_xy, truth_yx)``: the true match of every source vertex and of every target vertex."""
        if not self.ground_truth_known():
            return None
        if self.truth_map is not None:
            from scipy.spatial import cKDTree

            xy = self.truth_map
            yx = cKDTree(np.asarray(self.target.V)[xy]).query(np.asarray(self.target.V))[1]  # nearest true image
            return xy, np.asarray(yx, np.int64)
        ident = np.arange(self.source.n_vertices)
        return ident, ident

    def set_truth_by_order(self, on: bool) -> None:
        self.truth_by_order = bool(on)
        if self.colour_mode == "error" and not self.ground_truth_known():
            self.colour_mode = "quality"
        self._emit("truth")

    def load_truth(self, path) -> None:
        """A ground-truth map file (one target vertex per source vertex, as ``icskm eval`` reads)."""
        from icskm_core.io import read_map

        if self.source is None or self.target is None:
            raise LandmarkError("load both meshes before their ground truth")
        self.truth_map = read_map(path, self.source.n_vertices, self.target.n_vertices)
        self._emit("truth")

    def set_colour_mode(self, mode: str) -> None:
        if mode not in COLOUR_MODES:
            raise ValueError(mode)
        if mode == "error" and not self.ground_truth_known():
            raise InputError("no ground truth for these meshes: load a ground-truth map, or say that vertex order "
                             "is the correspondence (View panel); the quality view needs none")
        self.colour_mode = mode
        self._emit("mode", mode)

    def set_texture(self, texture: Texture) -> None:
        self.texture = texture
        self._emit("texture")

    def set_report(self, **kw) -> None:
        """What the last run reported: ``confidence=``, ``landmark_check=``, ``evaluation=``."""
        for k in set(kw) - {"confidence", "landmark_check", "evaluation"}:
            raise ValueError(k)
        self.__dict__.update(kw)
        self._emit("run")

    def suspect_landmarks(self) -> dict:
        """{row: message} of the pairs the last run's check found at odds with the others, while the landmarks
        are the ones checked (an edit makes the check stale)."""
        if self.landmark_check is None:
            return {}
        pairs, check = self.landmark_check
        current = self.landmark_array()
        if current.shape != pairs.shape or not np.array_equal(current, pairs):
            return {}
        return dict(zip(np.flatnonzero(check.suspect).tolist(), check.messages()))

    # ------------------------------------------------------------ landmarks
    def _set_landmarks(self, lm: Landmarks, *, undoable: bool = True) -> None:
        if undoable:
            self._undo.append(self.landmarks)
            self._redo.clear()
            self.dirty = True
        self.landmarks = lm
        self._autosave()
        self._emit("landmarks")

    def pick(self, side: str, vertex: int) -> None:
        """Add a landmark on one side (it pairs with the next pick on the other side)."""
        mesh = self.source if side == "source" else self.target
        if mesh is None:
            raise LandmarkError(f"load a {side} mesh first")
        vertex = int(vertex)
        if not 0 <= vertex < mesh.n_vertices:
            raise LandmarkError(f"vertex {vertex} is not on the {side} mesh ({mesh.n_vertices} vertices)")
        lm = self.landmarks
        if side == "source":
            self._set_landmarks(Landmarks(lm.source + (vertex,), lm.target, lm.names))
        else:
            self._set_landmarks(Landmarks(lm.source, lm.target + (vertex,), lm.names))

    def place(self, side: str, vertex: int, selected: int | None = None) -> None:
        """A click on a surface: a new pick, or, while :attr:`repick` is set and a row is selected,
        that landmark moved on this side (re-pick then ends)."""
        if self.repick and selected is not None:
            if selected >= len(self.landmarks.on(side)):
                raise LandmarkError(f"landmark {selected + 1} has no {side} vertex to move")
            self.move(side, selected, vertex)
            self.set_repick(False)
            return
        self.pick(side, vertex)

    def set_repick(self, on: bool) -> None:
        self.repick = bool(on)
        self._emit("repick", self.repick)

    def move(self, side: str, index: int, vertex: int) -> None:
        """Re-pick landmark ``index`` on one side."""
        lm = self.landmarks
        seq = list(lm.on(side))
        seq[index] = int(vertex)
        self._set_landmarks(Landmarks(tuple(seq), lm.target, lm.names) if side == "source" else Landmarks(lm.source, tuple(seq), lm.names))

    def rename(self, index: int, name: str) -> None:
        lm = self.landmarks
        names = list(lm.names) + [""] * (max(len(lm.source), len(lm.target)) - len(lm.names))
        names[index] = str(name)
        self._set_landmarks(Landmarks(lm.source, lm.target, tuple(names)))

    def delete(self, index: int) -> None:
        """Delete landmark ``index`` on both sides."""
        lm = self.landmarks
        drop = lambda t: tuple(v for i, v in enumerate(t) if i != index)  # noqa: E731
        self._set_landmarks(Landmarks(drop(lm.source), drop(lm.target), drop(lm.names)))

    def clear_landmarks(self) -> None:
        self._set_landmarks(Landmarks())

    def undo(self) -> bool:
        return self._step(self._undo, self._redo)

    def redo(self) -> bool:
        return self._step(self._redo, self._undo)

    def _step(self, back: list, forward: list) -> bool:
        """Restore the last state of ``back``, keeping the current one on ``forward``."""
        if not back:
            return False
        forward.append(self.landmarks)
        self.landmarks = back.pop()
        self.dirty = True
        self._autosave()
        self._emit("landmarks")
        return True

    def landmark_array(self) -> np.ndarray:
        return self.landmarks.pairs()

    def load_landmarks(self, path, path_target=None) -> None:
        """Read landmark pairs: the studio's JSON, ``i j`` text, or one file per shape: two ``.pid``
        files, or two of MeshLab's ``.pp`` / 3D Slicer's ``.mrk.json`` (points snapped to vertices,
        names kept).  Checked against the loaded meshes first; on error nothing changes."""
        from icskm_core.points import read_pairs
        from icskm_core.validation import check_landmarks

        if self.source is None or self.target is None:
            raise LandmarkError("load both meshes before their landmarks")
        pairs, names = read_pairs(path, path_target, self.source, self.target)
        pairs = check_landmarks(pairs, self.source.n_vertices, self.target.n_vertices, path=path)
        self._set_landmarks(Landmarks(tuple(int(i) for i in pairs[:, 0]), tuple(int(j) for j in pairs[:, 1]),
                                      tuple(n or "" for n in names)))

    def save_points(self, path_source, path_target=None) -> None:
        """The pairs as one ``.pp`` or ``.mrk.json`` file per shape (MeshLab, 3D Slicer); the target's
        file defaults to the source's name with ``_target``."""
        from icskm_core.points import write_pair

        if not self.landmarks.n_pairs:
            raise LandmarkError("no landmark pairs to export")
        lm = self.landmarks
        write_pair(path_source, path_target, self.source, self.target, lm.pairs(), [lm.name(i) for i in range(lm.n_pairs)])

    def save_landmarks(self, path) -> None:
        """Write the pairs as the studio's JSON (vertex ids, positions, mesh files); atomic."""
        from icskm_core.io import write_landmarks_json

        lm = self.landmarks
        n = lm.n_pairs
        write_landmarks_json(path, lm.pairs(), [lm.name(i) for i in range(n)], source=self.source, target=self.target)
        self.dirty = False

    def _autosave(self) -> None:
        if self.autosave_path is None or self.source is None or self.target is None:
            return
        try:
            self.save_landmarks(self.autosave_path)
            self.dirty = True  # the autosave is not the user's file
        except (InputError, OSError) as exc:  # never lose the edit because the autosave failed
            log.warning("autosave to %s failed: %s", self.autosave_path, exc)

    # ------------------------------------------------------------ runs
    def set_result(self, p2p_xy, p2p_yx, iteration: int, distortion: float, elapsed: float = 0.0, quality=None,
                   error=None) -> None:
        p2p_xy, p2p_yx = np.asarray(p2p_xy), np.asarray(p2p_yx)
        self.p2p_xy, self.p2p_yx = p2p_xy, p2p_yx
        if iteration == 1:
            self.frames = []
        self.frames.append(Frame(iteration, distortion, p2p_xy, p2p_yx, elapsed, quality, error))
        self._shown = len(self.frames) - 1
        self._emit("map", iteration)

    def show_frame(self, index: int) -> None:
        """Replay a stored iteration."""
        f = self.frames[index]
        self.p2p_xy, self.p2p_yx = f.p2p_xy, f.p2p_yx
        self._shown = index
        self._emit("history", index)

    @property
    def history(self) -> list:
        return [(f.iteration, f.distortion) for f in self.frames]

    @property
    def shown_index(self) -> int:
        """The index of the frame shown (-1 before a run)."""
        return self._shown

    def shown_frame(self) -> Frame | None:
        if not self.frames or self._shown < 0:
            return None
        return self.frames[min(self._shown, len(self.frames) - 1)]

    def quality_per_target_vertex(self) -> np.ndarray | None:
        """The shown iteration's local stretch per target vertex
        (:class:`icskm_core.distortion.LocalStretch`), or None before a run."""
        f = self.shown_frame()
        return None if f is None else f.quality

    def error_per_target_vertex(self) -> np.ndarray | None:
        """The shown iteration's error at each target vertex y: the geodesic distance on the source from its
        image to its true match (``truth()``) / sqrt(area), the larger of two lower bounds (Euclidean, and
        through 256 anchors: :class:`icskm_core.geodesic.AnchorBound`), computed by the engine; or None."""
        f = self.shown_frame()
        return None if f is None or not self.ground_truth_known() else f.error

    def set_symmetry(self, result) -> None:
        self.symmetry = result
        self._emit("symmetry")

    def restored(self) -> None:
        """Every piece of state was set from a session file (app.sessions): the views redraw it all."""
        self.dirty = False
        self._emit("session")


def demo_paths() -> tuple[Path, Path, Path]:
    return ASSETS / "demo_source.off", ASSETS / "demo_target.off", ASSETS / "demo_landmarks.txt"
