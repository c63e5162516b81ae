"""Dragging a landmark along the surface in a 3D view.

A left press on a landmark's marker grabs it: while the button is held, a
marker follows the surface point under the cursor, and the release moves the
landmark to the vertex nearest that point (one undoable step).  A press and
release without moving selects the landmark instead.  A left press anywhere
else turns the camera as usual: the observers here run before the
interactor style's and stop the event only when they grab a landmark.

This module imports VTK (through PyVista) but not Qt.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pyvista as pv

__all__ = ["LandmarkDrag"]

GRAB_PIXELS = 12.0  # a press this close to a marker (on screen) grabs it
PRIORITY = 10.0  # above the interactor style's observers (0)


class LandmarkDrag:
    """Left-drag of the landmarks shown in one view.

    Parameters
    ----------
    view : pyvista.Plotter
        The view (a pyvistaqt ``QtInteractor`` in the studio).
    positions : callable
        ``positions() -> (n, 3) array``: the landmarks' current 3D positions on this side.
    surfaces : callable
        ``surfaces() -> list of pyvista.PolyData``: the full-resolution meshes to pick on.
    snap : callable
        ``snap(point) -> int``: the vertex nearest a surface point.
    moved, clicked : callable
        ``moved(row, vertex)`` when a drag ends somewhere new, ``clicked(row)`` for a press and release in place.
    started, ended : callable, optional
        Called when a drag starts moving and when it ends (the studio draws coarse stand-ins meanwhile).
    """

    def __init__(self, view: pv.Plotter, positions: Callable, surfaces: Callable, snap: Callable,
                 moved: Callable, clicked: Callable, started: Callable = lambda: None, ended: Callable = lambda: None):
        self.view = view
        self._positions, self._surfaces, self._snap = positions, surfaces, snap
        self._moved, self._clicked, self._started, self._ended = moved, clicked, started, ended
        self._locators: dict[int, tuple] = {}  # id(mesh) -> (mesh, its vtkStaticCellLocator)
        self._marker = pv.PolyData(np.zeros((1, 3)))  # the point that follows the cursor during a drag
        self._marker_actor = None
        self.row: int | None = None  # the landmark being dragged
        self.vertex: int | None = None  # where it would land now
        self._start = (0, 0)
        self._dragged = False
        iren = view.iren.interactor
        self._tags = {}
        for event, fn in (("LeftButtonPressEvent", self._press), ("MouseMoveEvent", self._move),
                          ("LeftButtonReleaseEvent", self._release)):
            self._tags[event] = iren.AddObserver(event, fn, PRIORITY)

    # ------------------------------------------------------------- geometry
    def _display(self, p) -> np.ndarray:
        ren = self.view.renderer
        ren.SetWorldPoint(*map(float, p), 1.0)
        ren.WorldToDisplay()
        return np.array(ren.GetDisplayPoint())

    def _world(self, d) -> np.ndarray:
        ren = self.view.renderer
        ren.SetDisplayPoint(*map(float, d))
        ren.DisplayToWorld()
        w = np.array(ren.GetWorldPoint())
        return w[:3] / w[3]

    def pick(self, x: int, y: int) -> np.ndarray | None:
        """The nearest surface point under display pixel (x, y), or None off the surfaces.

        A ray through the pixel meets each full-resolution mesh in its cell locator: exact even while
        the view draws a coarse stand-in, and a few milliseconds on a 200k-triangle mesh.
        """
        from vtkmodules.vtkCommonCore import vtkIdList, vtkPoints
        from vtkmodules.vtkCommonDataModel import vtkStaticCellLocator

        near, far = self._world((x, y, 0.0)), self._world((x, y, 1.0))
        best, best_t = None, np.inf
        surfaces = [d for d in self._surfaces() if d is not None and d.n_cells > 0]
        # one locator per mesh shown, built at its first pick; a mesh no longer shown lets its locator go
        self._locators = {id(d): (d, loc) for d, loc in self._locators.values() if any(d is e for e in surfaces)}
        for data in surfaces:
            if id(data) not in self._locators:
                loc = vtkStaticCellLocator()
                loc.SetDataSet(data)
                loc.BuildLocator()
                self._locators[id(data)] = (data, loc)
            loc = self._locators[id(data)][1]
            points, cells = vtkPoints(), vtkIdList()
            if not loc.IntersectWithLine(near, far, 0.0, points, cells) or points.GetNumberOfPoints() == 0:
                continue
            hits = np.array([points.GetPoint(i) for i in range(points.GetNumberOfPoints())])
            t = np.linalg.norm(hits - near, axis=1)
            if t.min() < best_t:
                best_t, best = float(t.min()), hits[int(np.argmin(t))]
        return best

    def grab(self, x: int, y: int) -> int | None:
        """The landmark whose marker is under display pixel (x, y) and not hidden behind the surface."""
        P = np.asarray(self._positions(), float).reshape(-1, 3)
        if len(P) == 0:
            return None
        D = np.array([self._display(p) for p in P])
        dist = np.hypot(D[:, 0] - x, D[:, 1] - y)
        order = [i for i in np.argsort(dist) if dist[i] <= GRAB_PIXELS]
        if not order:
            return None
        hit = self.pick(x, y)
        if hit is None:  # on a silhouette: the nearest marker
            return int(order[0])
        d = self._display(hit)
        per_pixel = np.linalg.norm(self._world((d[0] + 1.0, d[1], d[2])) - hit)
        for i in order:  # a marker on the far side of the shape lies deeper than the surface hit
            if np.linalg.norm(P[i] - hit) <= 2.0 * GRAB_PIXELS * per_pixel:
                return int(i)
        return None

    # ------------------------------------------------------------- events
    def _stop(self, event: str) -> None:
        self.view.iren.interactor.GetCommand(self._tags[event]).SetAbortFlag(1)

    def _press(self, iren, _event):
        x, y = iren.GetEventPosition()
        row = self.grab(x, y)
        if row is None:
            return  # the camera style takes the press
        self.row, self.vertex, self._start, self._dragged = row, None, (x, y), False
        self._stop("LeftButtonPressEvent")

    def _move(self, iren, _event):
        if self.row is None:
            return
        self._stop("MouseMoveEvent")
        x, y = iren.GetEventPosition()
        if not self._dragged and np.hypot(x - self._start[0], y - self._start[1]) < 3:
            return
        if not self._dragged:
            self._started()
        self._dragged = True
        hit = self.pick(x, y)
        if hit is None:
            return  # off the surface: the marker waits where it was
        self.vertex = int(self._snap(hit))
        if self._marker_actor is None or self.view.actors.get("landmark-drag") is not self._marker_actor:
            self._marker_actor = self.view.add_mesh(self._marker, name="landmark-drag", color="yellow", point_size=14,
                                                    render_points_as_spheres=True, reset_camera=False, pickable=False)
        self._marker.points = np.atleast_2d(hit)  # the same actor: no new actor per mouse move
        self._marker_actor.SetVisibility(True)
        self.view.render()

    def _release(self, _iren, _event):
        if self.row is None:
            return
        self._stop("LeftButtonReleaseEvent")
        row, vertex, dragged = self.row, self.vertex, self._dragged
        self.row = self.vertex = None
        if self._marker_actor is not None:
            self._marker_actor.SetVisibility(False)
        if not dragged:
            self._clicked(row)
        else:
            self._ended()
            if vertex is not None:
                self._moved(row, vertex)
        self.view.render()
