"""What the engine tells the studio: one dataclass per kind of event, no Qt, no VTK.

The engine process (:mod:`app.engine`) yields these; they cross its pipe as
pickles unchanged and the window dispatches on their type
(:meth:`app.window.StudioWindow.on_engine_event`).  Nothing is parsed from
text: the status line is made from the fields.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Progress:
    """A step of the run began or ended (spectra, init, restart, ...): ``text`` for the status line."""

    step: str
    text: str


@dataclass(frozen=True)
class MapFrame:
    """The maps after one frame of a run (an iteration, the kept run, a polish step).

    ``quality`` is the map's local stretch per target vertex
    (:class:`icskm_core.distortion.LocalStretch`), ``error`` its geodesic error
    per target vertex when the truth is known (else None).
    """

    frame: int
    n_frames: int
    label: str
    distortion: float
    p2p_xy: np.ndarray
    p2p_yx: np.ndarray
    elapsed: float
    quality: np.ndarray | None = None
    error: np.ndarray | None = None


@dataclass(frozen=True)
class Evaluation:
    """The protocol's figures for the final map (the truth known): the keys of
    :func:`icskm_core.evaluate.summarise`."""

    summary: dict

    def line(self) -> str:
        e = self.summary
        return (f"geodesic error at 1024 samples: {e['within_0.025']:.1f} / {e['within_0.05']:.1f} / "
                f"{e['within_0.1']:.1f} % within 0.025 / 0.05 / 0.1, mean {e['mean']:.4f}")


@dataclass(frozen=True)
class ConfidenceReady:
    """The final map's :class:`icskm_core.confidence.Confidence`."""

    confidence: object


@dataclass(frozen=True)
class LandmarkReport:
    """The landmark pairs used and which of them disagree with the rest
    (:class:`icskm_core.anchors.LandmarkCheck`)."""

    pairs: np.ndarray
    check: object


@dataclass(frozen=True)
class SymmetryStep:
    """One refinement step of the self-map."""

    iteration: int
    n_iterations: int


@dataclass(frozen=True)
class SymmetryDone:
    """The self-map: a :class:`icskm_core.symmetry.SymmetryResult`."""

    result: object


@dataclass(frozen=True)
class EngineFailure:
    """Why the engine ended a run early, as the window shows it.

    Attributes
    ----------
    kind : {"died", "input", "raised"}
        The process ended without a word (killed, out of memory, a crash in
        native code); the input was refused (an :class:`~icskm_core.errors.InputError`);
        any other exception in the engine.
    message : str
        What happened, in one sentence.
    hint : str
        What to try.
    """

    kind: str
    message: str
    hint: str

    def text(self) -> str:
        return f"{self.message}. {self.hint}"
