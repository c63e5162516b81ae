"""The main window: two linked views (source | target) and a dock of panels, wired together.

The parts, each in its module: the state (:mod:`app.model`, Qt-free), the
views and what they draw (:mod:`app.views`), their cameras
(:mod:`app.cameras`), the panels that turn input into intents
(:mod:`app.panels`), the engine run off the GUI thread (:mod:`app.runner`,
:mod:`app.engine`, events in :mod:`app.events`), the menus
(:mod:`app.menus`), files written (:mod:`app.export`) and session files
(:mod:`app.sessions`).  This module connects them: an intent goes to the
session or the runner, a session event to the views and panels.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from qtpy import QtCore, QtGui, QtWidgets
from scipy.spatial import cKDTree

from icskm_core import PRESETS, InputError

from .drag import LandmarkDrag
from .cameras import CameraRig
from .dialogs import Dialogs
from .menus import build_menus
from .model import Session
from .state import Texture
from .panels import LandmarkPanel, RunPanel, ViewPanel
from .runner import Runner
from .runs import RunControl
from .views import ViewPair

log = logging.getLogger(__name__)

#: the side panels' share of the window's width at the start, and their narrowest
PANEL_SHARE = 0.24
PANEL_MIN_WIDTH = 240


class StudioWindow(QtWidgets.QMainWindow):
    run_finished = QtCore.Signal()
    symmetry_finished = QtCore.Signal()
    frame_rendered = QtCore.Signal(int)

    def __init__(self, session: Session):
        super().__init__()
        self.session = session
        self.quiet_dialogs = False
        self.frames_dir: Path | None = None
        self.last_error = None
        self.evaluate_runs = True
        self._trees = {}
        self.setWindowTitle("ICSKM Studio")
        screen = QtGui.QGuiApplication.primaryScreen()
        avail = screen.availableGeometry() if screen is not None else None
        if avail is not None and avail.width() > 0:  # a size that fits the screen, at most 1600 x 1000
            self.resize(min(1600, int(0.94 * avail.width())), min(1000, int(0.9 * avail.height())))
        else:
            self.resize(1500, 900)
        self.setAcceptDrops(True)

        split = QtWidgets.QSplitter()
        self.views = ViewPair(split, session)
        self.view_source, self.view_target = self.views.source, self.views.target
        split.addWidget(self.view_source.interactor)
        split.addWidget(self.view_target.interactor)
        self.setCentralWidget(split)
        self.cameras = CameraRig(self.views)
        self.runner = Runner(self)
        self.runs = RunControl(self, self.runner)
        self.dialogs = Dialogs(self)
        self._build_dock()
        self.actions = build_menus(self)
        self.statusBar().showMessage("right-click a surface to place a landmark; left-drag a landmark to move it")
        self.resizeDocks([self.panels], [max(PANEL_MIN_WIDTH, int(PANEL_SHARE * self.width()))],
                         QtCore.Qt.Orientation.Horizontal)
        self.cameras.link(True)
        self.drags = {}
        for side, view in self.views.both():
            view.enable_surface_point_picking(callback=lambda p, s=side: self.pick_point(s, p), show_message=False,
                                              show_point=False, left_clicking=False)
            self.drags[side] = LandmarkDrag(
                view, positions=lambda s=side: self._landmark_positions(s),
                surfaces=lambda s=side: [p] if (p := self.views.poly(s)) is not None else [],
                snap=lambda p, s=side: self.snap(s, p),
                moved=lambda row, v, s=side: self._drag_moved(s, row, v),
                clicked=lambda row: self.landmarks.table.selectRow(row),
                started=lambda: self.views.set_lod(True), ended=lambda: self.views.set_lod(False))
        session.subscribe(self._on_session)
        for side in ("source", "target"):
            if getattr(session, side) is not None:
                self.views.show(side)
        self.cameras.reset()
        self.run_panel.show_options(session.options, session.preset)
        self._refresh()

    # ------------------------------------------------------------- the dock
    def _build_dock(self):
        tabs = QtWidgets.QTabWidget()
        tabs.setMinimumWidth(PANEL_MIN_WIDTH)
        dock = QtWidgets.QDockWidget("Studio", self)
        dock.setObjectName("panels")
        dock.setWidget(tabs)
        f = QtWidgets.QDockWidget.DockWidgetFeature
        dock.setFeatures(f.DockWidgetMovable | f.DockWidgetFloatable | f.DockWidgetClosable)
        self.addDockWidget(QtCore.Qt.DockWidgetArea.RightDockWidgetArea, dock)
        self.panels, self.tabs = dock, tabs
        s = self.session
        self.landmarks = LandmarkPanel()
        self.landmarks.renamed.connect(s.rename)
        self.landmarks.repick_toggled.connect(s.set_repick)
        self.landmarks.pressed.connect(self._landmark_button)
        self.run_panel = RunPanel()
        self.run_panel.run_requested.connect(self.start_run)
        self.run_panel.cancel_requested.connect(self.cancel_run)
        self.run_panel.preset_chosen.connect(self.choose_preset)
        self.view_panel = ViewPanel()
        vp = self.view_panel
        vp.mode_chosen.connect(self.set_colour_mode)
        vp.texture_chosen.connect(self._texture_chosen)
        vp.truth_by_order.connect(s.set_truth_by_order)
        vp.truth_file_requested.connect(lambda: self.dialogs.open_truth())
        vp.link_toggled.connect(self.cameras.link)
        vp.frame_chosen.connect(self._on_slider)
        vp.symmetry_requested.connect(self.start_symmetry)
        for panel, name in ((self.landmarks, "Landmarks"), (self.run_panel, "Run"), (vp, "View")):
            tabs.addTab(panel, name)
        # the widgets the tests and benchmarks drive by name
        self.table, self.status, self.progress = self.landmarks.table, self.run_panel.status, self.run_panel.progress
        self.run_button, self.cancel_button = self.run_panel.run_button, self.run_panel.cancel_button
        self.preset, self.energy, self.slider = self.run_panel.preset, self.run_panel.energy, vp.slider

    # ------------------------------------------------------------- messages
    def show_error(self, message: str):
        self.last_error = message
        self.status.setText("error: " + message)
        self.statusBar().showMessage("error: " + message)
        if not self.quiet_dialogs and QtWidgets.QApplication.platformName() != "offscreen":
            QtWidgets.QMessageBox.warning(self, "ICSKM Studio", message)

    def confirm(self, question: str) -> bool:
        if self.quiet_dialogs or QtWidgets.QApplication.platformName() == "offscreen":
            return True
        b = QtWidgets.QMessageBox.question(self, "ICSKM Studio", question)
        return b == QtWidgets.QMessageBox.StandardButton.Yes

    def attempt(self, fn, *args) -> bool:
        """``fn(*args)``; a user error becomes one message, and False."""
        try:
            fn(*args)
            return True
        except InputError as exc:
            self.show_error(str(exc))
            return False

    # ------------------------------------------------------------- files
    def load(self, side, path) -> bool:
        if self.session.landmarks.n_pairs and self.session.dirty and not self.confirm("Discard the landmark edits?"):
            return False
        if not self.attempt(self.session.load, side, path):
            return False
        self.dialogs.remember(path)
        return True

    def load_landmarks(self, path, path_target=None) -> bool:
        return self.attempt(self.session.load_landmarks, path, path_target)

    def dragEnterEvent(self, event):
        if event.mimeData().hasUrls():
            event.acceptProposedAction()

    def dropEvent(self, event):
        urls = [u.toLocalFile() for u in event.mimeData().urls()]
        if len(urls) == 1 and urls[0].endswith(".icskm"):
            self.open_session(urls[0])
        elif len(urls) >= 2:
            self.load("source", urls[0]) and self.load("target", urls[1])
        elif urls:
            x = event.position().x() if hasattr(event, "position") else event.pos().x()
            self.load("source" if x < self.centralWidget().width() / 2 else "target", urls[0])

    def save_session(self, path) -> bool:
        from .sessions import save_session

        return self.attempt(save_session, path, self.session, self.cameras.state())

    def open_session(self, path) -> bool:
        from .sessions import read_session

        try:
            saved = read_session(path)
            saved.apply(self.session)
        except InputError as exc:
            self.show_error(str(exc))
            return False
        self.cameras.restore(saved.doc.get("cameras", {}))  # after the meshes are shown
        self.statusBar().showMessage(f"session {Path(path).name} opened")
        return True

    # ------------------------------------------------------------- landmarks
    def pick_point(self, side: str, point) -> int | None:
        """A click on a surface: snap to the nearest vertex and add (or, re-picking, move) a landmark."""
        if getattr(self.session, side) is None or point is None:
            return None
        v = self.snap(side, point)
        return v if self.attempt(self.session.place, side, v, self.landmarks.selected_row()) else None

    def snap(self, side: str, point) -> int:
        """The vertex of that side's mesh nearest a 3D point."""
        tree = self._trees.get(side)
        if tree is None:
            tree = self._trees[side] = cKDTree(getattr(self.session, side).V)
        return int(tree.query(np.asarray(point, float))[1])

    def _landmark_positions(self, side: str) -> np.ndarray:
        mesh, picks = getattr(self.session, side), self.session.landmarks.on(side)
        return np.zeros((0, 3)) if mesh is None or not picks else np.asarray(mesh.V)[list(picks)]

    def _drag_moved(self, side: str, row: int, vertex: int):
        """A landmark dragged along the surface (app.drag) lands on a vertex: one undoable move."""
        if self.session.landmarks.on(side)[row] != vertex:
            self.session.move(side, row, vertex)
        self.table.selectRow(row)
        self.statusBar().showMessage(f"landmark {row + 1} moved to {side} vertex {vertex}")

    def _landmark_button(self, text: str):
        s, row = self.session, self.landmarks.selected_row()
        if text == "Delete" and row is not None:
            s.delete(row)
        elif text == "Clear" and self.confirm("Remove every landmark?"):
            s.clear_landmarks()
        elif text == "Undo":
            s.undo()
        elif text == "Redo":
            s.redo()
        elif text == "Load...":
            self.dialogs.open_landmarks()
        elif text == "Save...":
            self.dialogs.save_landmarks()
        elif text == "Mirror":
            self.mirror_selected()

    def delete_selected(self):
        self._landmark_button("Delete")

    def mirror_selected(self):
        sym, r, lm = self.session.symmetry, self.landmarks.selected_row(), self.session.landmarks
        if sym is None:
            self.show_error("compute the symmetry of the source first (View > Symmetry)")
        elif r is None or r >= len(lm.source):
            self.show_error("select a landmark placed on the source")
        else:
            self.session.pick("source", int(sym.p2p[lm.source[r]]))

    # ------------------------------------------------------------- views
    def reset_view(self):
        self.cameras.reset()

    def set_view_up(self, axis: str | None):
        self.cameras.set_view_up(axis)

    def set_colour_mode(self, mode: str) -> bool:
        if mode != "symmetry" and "target" not in self.views.actors and self.session.target is not None:
            self.views.show("target")  # leaving the symmetry view: the target comes back
        return self.attempt(self.session.set_colour_mode, mode)

    def set_texture(self, image: str, uv: str | None = None) -> bool:
        """Carry ``image`` ("colours", "checker", "uvgrid" or a file) through coordinates ``uv``."""
        t = Texture(image, uv or self.session.texture.uv)
        old = self.session.texture
        self.session.texture = t
        front, up = self.cameras.source_direction()
        try:
            self.views.set_texture(front=front, up=up)
        except (InputError, ValueError) as exc:
            self.session.texture = old
            self.views.set_texture()
            self.show_error(str(exc))
            self._refresh()
            return False
        self.session.set_texture(t)
        return True

    def _texture_chosen(self, image: str, uv: str):
        if not image:
            path, _ = QtWidgets.QFileDialog.getOpenFileName(self, "Texture image", "", "Images (*.png *.jpg *.jpeg *.bmp)")
            if not path:
                self._refresh()
                return
            image = path
        self.set_texture(image, uv)

    def _on_session(self, event, payload):
        if event in ("mesh", "session"):
            for side in (("source", "target") if event == "session" else (payload,)):
                self._trees.pop(side, None)
                if getattr(self.session, side) is not None:
                    self.views.show(side)
            self.cameras.reset()
            self.run_panel.show_options(self.session.options, self.session.preset)
        if event in ("mode", "texture", "truth", "session"):
            self.views.apply_mode()  # which actor shows: both views render
        if event in ("map", "history", "mode", "texture", "truth", "session"):
            self.views.update_colours()  # the target's arrays in place: the target view renders once
        if event == "map":
            self.energy.set_data(self.session.history)
        if event not in ("map", "history"):
            self._refresh(replay=event in ("mesh", "session"), markers=event in ("mesh", "session", "landmarks"))

    def _refresh(self, replay: bool = True, markers: bool = True):
        """The panels from the session; the landmark markers (both views render) and the replay slider
        only when they may have changed (a run's reports arrive mid-run: no render for them)."""
        self.landmarks.show_session(self.session)
        self.view_panel.show_session(self.session)
        if markers:
            self.views.show_landmarks()
        if replay:
            self.view_panel.arm_replay(self.session.frames)

    def _on_slider(self, i):
        if 0 <= i < len(self.session.frames):
            self.session.show_frame(i)
            f = self.session.frames[i]
            self.view_panel.slider_label.setText(f"iteration {f.iteration}: distortion {f.distortion:.3e}")

    def screenshot(self, path, which: str = "both"):
        """PNG of the source view, the target view, or both side by side (atomic)."""
        from .export import write_png

        write_png(path, self.views.screenshot(which))

    def export_frames(self, folder) -> int:
        """Replay the stored iterations into ``folder/frame_NNN.png``; the count (0 and a message on failure)."""
        from .export import export_frames

        try:
            return export_frames(self.session, self.views, folder)
        except InputError as exc:
            self.show_error(str(exc))
            return 0

    def export_map(self, path) -> bool:
        from .export import export_map

        return self.attempt(export_map, self.session, path)

    def export_textured_obj(self, path) -> bool:
        from .export import export_textured_obj

        return self.attempt(export_textured_obj, self.session, self.views, path)

    def export_colour_ply(self, path, side: str = "target") -> bool:
        from .export import export_colour_ply

        return self.attempt(export_colour_ply, self.session, self.views, path, side)

    # ------------------------------------------------------------- running (app.runs)
    def choose_preset(self, name: str):
        self.session.preset = name
        self.run_panel.show_options(PRESETS[name], name)

    def options_from_panel(self):
        return self.run_panel.options()

    def start_run(self):
        self.runs.start_match()

    def start_symmetry(self):
        self.runs.start_symmetry()

    def cancel_run(self):
        self.runs.cancel()

    def on_engine_event(self, e):
        self.runs.on_event(e)

    @property
    def failure(self):
        """The last run's :class:`app.events.EngineFailure`, if it failed."""
        return self.runs.failure

    # ------------------------------------------------------------- the window itself
    def showEvent(self, event):
        super().showEvent(event)
        if not getattr(self, "_shown_once", False):
            self._shown_once = True
            QtCore.QTimer.singleShot(0, self.cameras.reset)  # the views have their sizes now: fit them
            self.views.tune_for_software_gl()

    def closeEvent(self, event):
        self.runner.shutdown()
        self.views.close()
        super().closeEvent(event)
