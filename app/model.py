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

log = logging.getLogger(__name__)

ASSETS = Path(__file__).resolve().parents[1] / "assets"


@dataclass(frozen=True)
class Landmarks:
    """An immutable landmark state: vertex picks per side and pair names.

    ``source[i]`` pairs with ``target[i]``; the longer list holds picks still
    waiting for their partner.
    """

    source: tuple = ()
    target: tuple = ()
    names: tuple = ()

    @property
    def n_pairs(self) -> int:
        return min(len(self.source), len(self.target))

    def pairs(self) -> np.ndarray:
        n = self.n_pairs
        return np.array([self.source[:n], self.target[:n]], np.int64).T.reshape(-1, 2)

    def name(self, i: int) -> str:
        return self.names[i] if i < len(self.names) and self.names[i] else f"#{i + 1}"

    def on(self, side: str) -> tuple:
        """The picks on one side ("source" or "target")."""
        return self.source if side == "source" else self.target


@dataclass
class Frame:
    """One stored iteration of a run (for the replay slider)."""

    iteration: int
    distortion: float
    p2p_xy: np.ndarray
    p2p_yx: np.ndarray
    elapsed: float
    distortion_map: np.ndarray | None = None  # per target vertex, when there is no ground truth
    error_map: np.ndarray | None = None  # per target vertex: geodesic error (a lower bound), when the truth is known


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
    autosave_path: Path | None = None
    dirty: bool = False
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
        setattr(self, side, mesh)
        self.p2p_xy = self.p2p_yx = None
        self.frames = []
        if side == "source":
            self.symmetry = None
        self._set_landmarks(Landmarks(), undoable=False)
        self._undo.clear()
        self._redo.clear()
        self.dirty = False
        self._emit("mesh", side)

    def ground_truth_known(self) -> bool:
        """Same vertex count: the benchmark's convention that vertex i matches vertex i."""
        return self.source is not None and self.target is not None and self.source.n_vertices == self.target.n_vertices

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
        """Read landmark pairs: the studio's JSON, ``i j`` text, or two ``.pid`` files.

        Checked against the loaded meshes first; on error nothing changes.
        """
        from icskm_core.io import read_landmarks, read_pid
        from icskm_core.validation import check_landmarks

        if self.source is None or self.target is None:
            raise LandmarkError("load both meshes before their landmarks")
        if path_target is not None or str(path).endswith(".pid"):
            if path_target is None:
                raise LandmarkError("a .pid file lists one shape's points: give the source's and the target's", path)
            px, py = read_pid(path), read_pid(path_target)
            if len(px) != len(py):
                raise LandmarkError(f"the .pid files list {len(px)} and {len(py)} points", path)
            pairs, names = np.stack([px, py], 1), [""] * len(px)
        else:
            lmk = read_landmarks(path)
            pairs, names = lmk.pairs, list(lmk.names)
        pairs = check_landmarks(pairs, self.source.n_vertices, self.target.n_vertices, path=path)
        self._set_landmarks(Landmarks(tuple(int(i) for i in pairs[:, 0]), tuple(int(j) for j in pairs[:, 1]),
                                      tuple(n or "" for n in names)))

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
    def set_result(self, p2p_xy, p2p_yx, iteration: int, distortion: float, elapsed: float = 0.0, distortion_map=None,
                   error_map=None) -> None:
        p2p_xy, p2p_yx = np.asarray(p2p_xy), np.asarray(p2p_yx)
        self.p2p_xy, self.p2p_yx = p2p_xy, p2p_yx
        if iteration == 1:
            self.frames = []
        self.frames.append(Frame(iteration, distortion, p2p_xy, p2p_yx, elapsed, distortion_map, error_map))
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

    _shown: int = -1

    def distortion_per_target_vertex(self) -> np.ndarray | None:
        """The shown iteration's per-vertex kernel distortion (computed by the
        worker when there is no ground truth), or None."""
        if not self.frames or self._shown < 0:
            return None
        return self.frames[min(self._shown, len(self.frames) - 1)].distortion_map

    def error_per_target_vertex(self) -> np.ndarray | None:
        """The shown iteration's error of each target vertex y: the geodesic
        distance on the source from its image to its true match (vertex y, the
        same index), divided by sqrt(area).  It is the largest of two lower
        bounds (Euclidean, and through 256 anchors:
        :class:`icskm_core.geodesic.AnchorBound`), computed by the worker.
        None without ground truth."""
        if not self.ground_truth_known() or not self.frames or self._shown < 0:
            return None
        return self.frames[min(self._shown, len(self.frames) - 1)].error_map

    def set_symmetry(self, result) -> None:
        self.symmetry = result
        self._emit("symmetry")


def demo_paths() -> tuple[Path, Path, Path]:
    return ASSETS / "demo_source.off", ASSETS / "demo_target.off", ASSETS / "demo_landmarks.txt"
