"""Exceptions for bad user input.

Every error a user can cause by handing the library a bad file or a bad
argument is an :class:`InputError` (a ``ValueError``).  Front ends (the CLI,
the studio) catch exactly this class and show its message; anything else is
a bug and keeps its traceback.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["InputError", "MeshError", "LandmarkError", "MapFileError"]


class InputError(ValueError):
    """A problem with user input, with the file it came from when known."""

    def __init__(self, message: str, path: str | Path | None = None):
        self.path = None if path is None else str(path)
        self.problem = message
        super().__init__(f"{self.path}: {message}" if self.path else message)


class MeshError(InputError):
    """A mesh file that cannot be read or is not a usable triangle mesh."""


class LandmarkError(InputError):
    """A landmark file or landmark list that is malformed or out of range."""


class MapFileError(InputError):
    """A map file that is malformed or does not fit the meshes."""
