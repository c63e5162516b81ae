"""Session state, free of Qt and VTK.

Widgets subscribe with :meth:`Session.subscribe` and turn clicks into calls
such as ``session.add_landmark("source", v)``; the session notifies
``(event, payload)`` to every subscriber.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from icskm_core import PRESETS, Options, read_mesh

ASSETS = Path(__file__).resolve().parents[1] / "assets"


@dataclass
class Session:
    source: object = None
    target: object = None
    options: Options = field(default_factory=lambda: PRESETS["default"])
    pairs: list = field(default_factory=list)  # [(i, j, name)]
    p2p_xy: np.ndarray | None = None
    p2p_yx: np.ndarray | None = None
    history: list = field(default_factory=list)
    _subs: list = field(default_factory=list, repr=False)

    def subscribe(self, fn) -> None:
        self._subs.append(fn)

    def _emit(self, event: str, payload=None) -> None:
        for fn in list(self._subs):
            fn(event, payload)

    def load(self, side: str, path) -> None:
        """Read a mesh; on error raise InputError and keep the session as it was."""
        mesh = read_mesh(path)
        setattr(self, side, mesh)
        self.p2p_xy = self.p2p_yx = None
        self.history = []
        self.pairs = []
        self._emit("mesh", side)

    def load_landmarks(self, path) -> None:
        from icskm_core.io import read_landmarks
        from icskm_core.validation import check_landmarks

        lm = read_landmarks(path)
        pairs = check_landmarks(lm.pairs, self.source.n_vertices, self.target.n_vertices, path=path)
        self.pairs = [(int(i), int(j), n) for (i, j), n in zip(pairs, lm.names)]
        self._emit("landmarks")

    def landmark_array(self) -> np.ndarray:
        return np.array([(i, j) for i, j, _ in self.pairs], np.int64).reshape(-1, 2)

    def set_result(self, p2p_xy, p2p_yx, iteration: int, distortion: float) -> None:
        self.p2p_xy, self.p2p_yx = p2p_xy, p2p_yx
        self.history.append((iteration, distortion))
        self._emit("map", iteration)

    def ground_truth_known(self) -> bool:
        return self.source is not None and self.target is not None and self.source.n_vertices == self.target.n_vertices


def demo_paths() -> tuple[Path, Path, Path]:
    return ASSETS / "demo_source.off", ASSETS / "demo_target.off", ASSETS / "demo_landmarks.txt"
