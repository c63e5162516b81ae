"""The studio's side panels: widgets only.

Each panel shows the :class:`app.model.Session` it is given and turns a
user's input into a signal (an intent); the window (:mod:`app.window`)
connects the intents to the session and the runner.  No panel changes the
session itself.
"""

from .landmarks import LandmarkPanel
from .run import EnergyPlot, RunPanel
from .view import ViewPanel

__all__ = ["LandmarkPanel", "RunPanel", "ViewPanel", "EnergyPlot"]
