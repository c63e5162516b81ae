"""Main window: two linked views (source | target), landmark, run and view panels.

VTK is touched only here, on the GUI thread.  Per iteration the worker
sends numpy arrays; the colours of the meshes already shown are overwritten
in place and each view renders once (no actor is re-added).
"""

from __future__ import annotations

import io
import logging
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pyvista as pv
from pyvistaqt import QtInteractor
from qtpy import QtCore, QtGui, QtWidgets
from scipy.spatial import cKDTree
from superqt.utils import thread_worker

from icskm_core import PRESETS, InputError
from icskm_core.icskm import Options
from icskm_core.kernels import parse_kernel

from .camera import AXES, bounding_sphere, fit_distance, guess_view, relative_camera
from .engine import EngineProcess, frame_count, frame_label, match_events, symmetry_events
from .drag import LandmarkDrag
from .lod import LOD_MIN_TRIANGLES, Proxy
from .model import Session

log = logging.getLogger(__name__)

#: fixed range of the error colour map (error / sqrt(area))
ERROR_RANGE = (0.0, 0.1)
#: above this many vertices the studio asks before starting a run
LARGE_MESH = 100_000
# seconds: a run's updates draw a large target's stand-in when one full frame takes longer (a GPU draws david
# in 1-3 ms; Mesa's llvmpipe on the 2-core VM in about 27 ms, 45-65 ms per update with the colours)
RUN_FRAME_BUDGET = 0.015
#: the side panels' share of the window's width at the start, and their narrowest
PANEL_SHARE = 0.24
PANEL_MIN_WIDTH = 240
#: seconds after Cancel within which the window is ready again, whatever the engine does
CANCEL_WITHIN = 2.0


def source_texture(mesh) -> np.ndarray:
    """The source's per-vertex RGB (uint8): the file's own vertex colours (COFF,
    PLY ``red/green/blue``) when it has them, else :func:`position_colours`."""
    if getattr(mesh, "colors", None) is not None:
        return (255 * np.asarray(mesh.colors)).round().astype(np.uint8)
    return position_colours(mesh.V)


def position_colours(V: np.ndarray) -> np.ndarray:
    """Per-vertex RGB (uint8) from normalised positions, banded along the height
    so that sliding shows: the studio's 'texture'."""
    lo, hi = V.min(0), V.max(0)
    c = (V - lo) / np.where(hi > lo, hi - lo, 1)
    stripes = 0.5 + 0.5 * np.sign(np.sin(12 * c[:, 2]))
    rgb = np.stack([c[:, 0], 0.35 + 0.5 * stripes * c[:, 1], 1 - c[:, 0]], 1)
    return (255 * np.clip(rgb, 0, 1)).astype(np.uint8)


SOFTWARE_GL = ("llvmpipe", "softpipe", "swrast", "OSMesa", "SwiftShader")


def software_renderer(view) -> bool:
    """Whether a view renders through a software OpenGL (Mesa llvmpipe and the like)."""
    caps = view.ren_win.ReportCapabilities() or ""
    renderer = next((line for line in caps.splitlines() if "renderer string" in line), "")
    return any(name.lower() in renderer.lower() for name in SOFTWARE_GL)


def _faces(mesh) -> np.ndarray:
    return np.hstack([np.full((mesh.n_faces, 1), 3), mesh.F]).ravel()


def _display_poly(mesh) -> pv.PolyData:
    """The mesh as VTK sees it, with its vertex normals given.

    Without normals, smooth shading makes VTK recompute them on every change
    of a colour array: 45 ms of each per-iteration update of david12 under
    llvmpipe, against 5 ms with them (``benchmarks/studio_latency.py``).
    The meshes are added with Gouraud interpolation rather than PyVista's
    ``smooth_shading``, whose normals filter would still run on every change
    (2.5 ms a frame on david12, same pixels).
    """
    poly = pv.PolyData(np.asarray(mesh.V, float), _faces(mesh))
    poly.point_data.active_normals = np.asarray(mesh.vertex_normals, float)
    return poly


class EnergyPlot(QtWidgets.QWidget):
    """Distortion per iteration, log scale (pyqtgraph).

    pyqtgraph draws with Qt's own painter; a matplotlib canvas with a log
    axis was, after the render, the largest cost on the GUI thread per
    iteration when the studio was profiled on david.
    """

    def __init__(self, parent=None):
        super().__init__(parent)
        import pyqtgraph as pg

        self.widget = pg.PlotWidget(background="w")
        self.widget.setMinimumHeight(140)
        self.widget.setLogMode(x=False, y=True)
        self.widget.setLabel("bottom", "iteration")
        self.widget.setLabel("left", "distortion")
        self.widget.setMouseEnabled(x=False, y=False)
        self.widget.hideButtons()
        self.line = self.widget.plot([], [], pen=pg.mkPen("#1f77b4", width=1.5), symbol="o", symbolSize=3,
                                     symbolBrush="#1f77b4", symbolPen=None)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.widget)

    def set_data(self, history):
        x = np.array([h[0] for h in history], float)
        y = np.array([max(h[1], 1e-16) for h in history], float)
        self.line.setData(x, y)

    def data(self) -> tuple[np.ndarray, np.ndarray]:
        """The curve shown: (iterations, distortions)."""
        x, y = self.line.getOriginalDataset()  # getData() is in log10 under the log axis
        return (np.array([]), np.array([])) if x is None else (np.asarray(x), np.asarray(y))


class StudioWindow(QtWidgets.QMainWindow):
    run_finished = QtCore.Signal()
    symmetry_finished = QtCore.Signal()
    frame_rendered = QtCore.Signal(int)

    def __init__(self, session: Session):
        super().__init__()
        self.session = session
        self.quiet_dialogs = False
        self.frames_dir: Path | None = None
        self.updates = 0
        self.update_seconds: list[float] = []
        self.update_started: list[float] = []  # perf_counter at the start of each update (for the latency benchmark)
        self.last_error = None
        self._worker = None
        self._engine = None  # the process the worker relays (app.engine)
        self._running_match = True  # what the worker runs: a match (else the symmetry)
        self.failure = None  # the last run's EngineFailure, if it failed
        self.landmark_check = None  # (pairs, LandmarkCheck) of the last run's landmarks
        self.confidence = None  # the last run's Confidence
        self._mesh, self._err_mesh, self._actor, self._err_actor = {}, {}, {}, {}
        self._trees = {}
        self._proxy: dict[str, Proxy] = {}  # coarse stand-ins of large meshes while a camera moves (app.lod)
        self._lod_reasons: set[str] = set()  # why the stand-ins are drawn now (camera, run)
        self._colour_mode = "texture"
        self._distortion_range = None
        self._gl_tuned = False
        self._source_rgb = np.zeros((0, 3), np.uint8)
        self._run_status = ""
        self.evaluation = None  # the protocol's figures for the last run's final map, when the truth is known
        self.evaluate_runs = True
        self.run_stand_in = None  # the last run's updates drew the target's stand-in: why (full frame ms) and its size
        self.setWindowTitle("ICSKM Studio")
        self.view_up: str | None = None  # "+X", "+Y", "+Z", or None: guessed from each mesh (app.camera)
        self._linked = False
        self._closed = False
        screen = QtGui.QGuiApplication.primaryScreen()
        avail = screen.availableGeometry() if screen is not None else None
        if avail is not None and avail.width() > 0:  # a size that fits the screen, at most 1600 x 1000
            self.resize(min(1600, int(0.94 * avail.width())), min(1000, int(0.9 * avail.height())))
        else:
            self.resize(1500, 900)
        self.setAcceptDrops(True)

        split = QtWidgets.QSplitter()
        # no auto_update: pyvistaqt's default re-renders each view 5 times a second whatever changed, which
        # under a software renderer held the GUI thread 200-600 ms at a time; every change here renders itself
        self.view_source = QtInteractor(split, auto_update=False)
        self.view_target = QtInteractor(split, auto_update=False)
        split.addWidget(self.view_source.interactor)
        split.addWidget(self.view_target.interactor)
        self.setCentralWidget(split)
        self._build_panels()
        self._build_menu()
        self._build_view_menu()
        self.statusBar().showMessage("right-click a surface to place a landmark; left-drag a landmark to move it")

        # the views take most of the window: the panels start at PANEL_SHARE of its width
        self.resizeDocks([self.panels], [max(PANEL_MIN_WIDTH, int(PANEL_SHARE * self.width()))],
                         QtCore.Qt.Orientation.Horizontal)
        self._cam_observers = []
        self.link_cameras(True)
        for view in (self.view_source, self.view_target):
            view.iren.add_observer("StartInteractionEvent", lambda *_: self._set_lod(True))
            view.iren.add_observer("EndInteractionEvent", lambda *_: self._set_lod(False))
        self._drag = {}
        for side, view in (("source", self.view_source), ("target", self.view_target)):
            view.enable_surface_point_picking(callback=lambda p, s=side: self.pick_point(s, p), show_message=False,
                                              show_point=False, left_clicking=False)
            self._drag[side] = LandmarkDrag(
                view, positions=lambda s=side: self._landmark_positions(s),
                surfaces=lambda s=side: [self._mesh[s]] if s in self._mesh else [],
                snap=lambda p, s=side: self._snap(s, p),
                moved=lambda row, v, s=side: self._drag_moved(s, row, v),
                clicked=lambda row: self.table.selectRow(row),
                started=lambda: self._set_lod(True), ended=lambda: self._set_lod(False))
        session.subscribe(self._on_session)
        for side in ("source", "target"):
            if getattr(session, side) is not None:
                self._show(side)
        self._refresh_landmarks()
        self._sync_params_from(session.options)

    # ------------------------------------------------------------- panels
    def _build_panels(self):
        tabs = QtWidgets.QTabWidget()
        tabs.setMinimumWidth(PANEL_MIN_WIDTH)
        dock = QtWidgets.QDockWidget("Studio", self)
        dock.setObjectName("panels")
        dock.setWidget(tabs)
        f = QtWidgets.QDockWidget.DockWidgetFeature
        dock.setFeatures(f.DockWidgetMovable | f.DockWidgetFloatable | f.DockWidgetClosable)
        self.addDockWidget(QtCore.Qt.DockWidgetArea.RightDockWidgetArea, dock)
        self.panels = dock

        # landmarks
        lm = QtWidgets.QWidget()
        v = QtWidgets.QVBoxLayout(lm)
        self.table = QtWidgets.QTableWidget(0, 4)
        self.table.setHorizontalHeaderLabels(["#", "source", "target", "name"])
        self.table.horizontalHeader().setStretchLastSection(True)
        self.table.setSelectionBehavior(QtWidgets.QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.itemChanged.connect(self._on_table_edit)
        v.addWidget(self.table)
        row = QtWidgets.QGridLayout()
        buttons = [("Delete", self.delete_selected), ("Clear", self._clear_landmarks), ("Undo", self.session_undo),
                   ("Redo", self.session_redo), ("Load...", self._open_landmarks), ("Save...", self._save_landmarks),
                   ("Mirror", self.mirror_selected), ("Re-pick", None)]
        self.landmark_buttons = {}
        for i, (text, fn) in enumerate(buttons):
            b = QtWidgets.QPushButton(text)
            if fn is None:
                b.setCheckable(True)
            else:
                b.clicked.connect(fn)
            row.addWidget(b, i // 4, i % 4)
            self.landmark_buttons[text] = b
        self.landmark_buttons["Mirror"].setToolTip("place the symmetric partner of the selected source landmark (needs Symmetry)")
        self.landmark_buttons["Re-pick"].setToolTip("the next right-click moves the selected landmark on that side")
        v.addLayout(row)
        tabs.addTab(lm, "Landmarks")

        # run
        run = QtWidgets.QWidget()
        form = QtWidgets.QFormLayout(run)
        self.preset = QtWidgets.QComboBox()
        self.preset.addItems(["paper", "default", "accurate", "thorough"])
        self.preset.setToolTip("paper: Algorithm 1 as published; default: the measured best recipe (coarse-to-fine k, beta 1, "
                               "area-weighted samples); accurate: default plus the bijective refinement of the final maps; "
                               "thorough: accurate with 3 restarts, the smoothest map kept")
        self.preset.currentTextChanged.connect(lambda name: self._sync_params_from(PRESETS[name]))
        form.addRow("preset", self.preset)
        self.p_k = QtWidgets.QSpinBox(minimum=2, maximum=500)
        self.p_iters = QtWidgets.QSpinBox(minimum=1, maximum=1000)
        self.p_samples = QtWidgets.QSpinBox(minimum=3, maximum=100_000)
        self.p_beta = QtWidgets.QDoubleSpinBox(minimum=0.0, maximum=1e4, decimals=4, singleStep=0.1)
        self.p_kernel = QtWidgets.QLineEdit()
        self.p_method = QtWidgets.QComboBox()
        self.p_method.addItems(["icskm", "icp"])
        self.p_orient = QtWidgets.QCheckBox("drop flipped triangles")
        self.p_seed = QtWidgets.QSpinBox(minimum=0, maximum=2**31 - 1)
        self.p_restarts = QtWidgets.QSpinBox(minimum=1, maximum=20)
        self.p_restarts.setToolTip("runs of the iterations with seeds seed, seed + 1, ...; the smoothest map is kept")
        self.p_polish = QtWidgets.QSpinBox(minimum=0, maximum=50)
        self.p_polish.setToolTip("iterations of the bijective refinement after the last ICSKM iteration (0: none)")
        for label, w in (("k", self.p_k), ("iterations", self.p_iters), ("samples", self.p_samples), ("beta", self.p_beta),
                         ("kernel", self.p_kernel), ("method", self.p_method), ("orientation", self.p_orient), ("seed", self.p_seed),
                         ("restarts", self.p_restarts), ("polish", self.p_polish)):
            form.addRow(label, w)
        h = QtWidgets.QHBoxLayout()
        self.run_button = QtWidgets.QPushButton("Run ICSKM")
        self.cancel_button = QtWidgets.QPushButton("Cancel")
        self.cancel_button.setEnabled(False)
        self.run_button.clicked.connect(self.start_run)
        self.cancel_button.clicked.connect(self.cancel_run)
        h.addWidget(self.run_button)
        h.addWidget(self.cancel_button)
        form.addRow(h)
        self.progress = QtWidgets.QProgressBar()
        self.status = QtWidgets.QLabel("ready")
        self.status.setWordWrap(True)
        form.addRow(self.progress)
        form.addRow(self.status)
        self.energy = EnergyPlot()
        form.addRow(self.energy)
        tabs.addTab(run, "Run")

        # view
        view = QtWidgets.QWidget()
        vf = QtWidgets.QFormLayout(view)
        self.mode_texture = QtWidgets.QRadioButton("texture transfer")
        self.mode_error = QtWidgets.QRadioButton("error map")
        self.mode_texture.setChecked(True)
        self.mode_texture.toggled.connect(lambda on: self.set_colour_mode("texture" if on else "error"))
        vf.addRow("target colours", self.mode_texture)
        vf.addRow("", self.mode_error)
        self.link_box = QtWidgets.QCheckBox("link cameras")
        self.link_box.setChecked(True)
        self.link_box.toggled.connect(self.link_cameras)
        vf.addRow(self.link_box)
        self.slider = QtWidgets.QSlider(QtCore.Qt.Orientation.Horizontal)
        self.slider.setEnabled(False)
        self.slider.valueChanged.connect(self._on_slider)
        self.slider_label = QtWidgets.QLabel("no run yet")
        vf.addRow("replay", self.slider)
        vf.addRow("", self.slider_label)
        self.symmetry_button = QtWidgets.QPushButton("Symmetry of the source")
        self.symmetry_button.clicked.connect(self.start_symmetry)
        vf.addRow(self.symmetry_button)
        tabs.addTab(view, "View")
        self.tabs = tabs

    def _build_view_menu(self):
        m = self.menuBar().addMenu("&View")
        a = m.addAction("Reset view")
        a.setShortcut(QtGui.QKeySequence("R"))
        a.triggered.connect(self.reset_view)
        self.reset_view_action = a
        panels = self.panels.toggleViewAction()
        panels.setText("Panels")
        panels.setShortcut(QtGui.QKeySequence("F9"))
        m.addAction(panels)
        self.addAction(panels)
        up = m.addMenu("View up")
        group = QtGui.QActionGroup(self)
        for name in ("auto", *AXES):
            act = up.addAction(name)
            act.setCheckable(True)
            act.setChecked(name == "auto")
            group.addAction(act)
            act.triggered.connect(lambda _=False, n=name: self.set_view_up(None if n == "auto" else n))
        m.addSeparator()
        m.addAction("Run", QtGui.QKeySequence("Ctrl+Return")).triggered.connect(self.start_run)
        m.addAction("Cancel run", QtGui.QKeySequence("Escape")).triggered.connect(self.cancel_run)
        self._shortcuts_everywhere()

    def _shortcuts_everywhere(self):
        """Every menu shortcut works wherever the focus is (a 3D view takes the keyboard focus, and a
        floating panel is a window of its own); a modal dialog still shadows them."""
        for menu in self.menuBar().findChildren(QtWidgets.QMenu):
            for act in menu.actions():
                if not act.shortcut().isEmpty():
                    act.setShortcutContext(QtCore.Qt.ShortcutContext.ApplicationShortcut)
        self.panels.toggleViewAction().setShortcutContext(QtCore.Qt.ShortcutContext.ApplicationShortcut)

    def _build_menu(self):
        m = self.menuBar().addMenu("&File")
        for side, key in (("source", "Ctrl+O"), ("target", "Ctrl+Shift+O")):
            m.addAction(f"Open {side}...", QtGui.QKeySequence(key)).triggered.connect(lambda _=False, s=side: self._open_dialog(s))
        self.recent_menu = m.addMenu("Recent files")
        self._fill_recent()
        m.addSeparator()
        m.addAction("Open landmarks...").triggered.connect(self._open_landmarks)
        m.addAction("Import .pid pair...").triggered.connect(self._import_pid)
        m.addAction("Save landmarks...", QtGui.QKeySequence.StandardKey.Save).triggered.connect(self._save_landmarks)
        m.addSeparator()
        m.addAction("Export map...").triggered.connect(self._save_map)
        m.addAction("Screenshot...", QtGui.QKeySequence("Ctrl+Shift+S")).triggered.connect(self._screenshot_dialog)
        m.addAction("Export iteration frames...").triggered.connect(self._export_frames_dialog)
        m.addSeparator()
        m.addAction("Quit", QtGui.QKeySequence.StandardKey.Quit).triggered.connect(self.close)
        e = self.menuBar().addMenu("&Edit")
        e.addAction("Undo", QtGui.QKeySequence.StandardKey.Undo).triggered.connect(self.session_undo)
        e.addAction("Redo", QtGui.QKeySequence.StandardKey.Redo).triggered.connect(self.session_redo)
        e.addAction("Delete landmark", QtGui.QKeySequence.StandardKey.Delete).triggered.connect(self.delete_selected)

    # ------------------------------------------------------------- messages
    def show_error(self, message: str):
        self.last_error = message
        self.status.setText("error: " + message)
        self.statusBar().showMessage("error: " + message)
        if not self.quiet_dialogs and QtWidgets.QApplication.platformName() != "offscreen":
            QtWidgets.QMessageBox.warning(self, "ICSKM Studio", message)

    def _confirm(self, question: str) -> bool:
        if self.quiet_dialogs or QtWidgets.QApplication.platformName() == "offscreen":
            return True
        b = QtWidgets.QMessageBox.question(self, "ICSKM Studio", question)
        return b == QtWidgets.QMessageBox.StandardButton.Yes

    # ------------------------------------------------------------- loading
    def _open_dialog(self, side):
        path, _ = QtWidgets.QFileDialog.getOpenFileName(self, f"Open {side} mesh", "", "Meshes (*.off *.obj *.ply *.stl)")
        if path:
            self.load(side, path)

    def load(self, side, path) -> bool:
        if self.session.landmarks.n_pairs and self.session.dirty and not self._confirm("Discard the landmark edits?"):
            return False
        try:
            self.session.load(side, path)
        except InputError as exc:
            self.show_error(str(exc))
            return False
        self._remember(path)
        return True

    def _remember(self, path):
        s = QtCore.QSettings("icskm", "studio")
        recent = [str(Path(path).resolve())] + [p for p in (s.value("recent") or []) if p != str(Path(path).resolve())]
        s.setValue("recent", recent[:10])
        self._fill_recent()

    def _fill_recent(self):
        self.recent_menu.clear()
        for p in QtCore.QSettings("icskm", "studio").value("recent") or []:
            sub = self.recent_menu.addMenu(Path(p).name)
            sub.addAction("as source").triggered.connect(lambda _=False, q=p: self.load("source", q))
            sub.addAction("as target").triggered.connect(lambda _=False, q=p: self.load("target", q))

    def dragEnterEvent(self, event):
        if event.mimeData().hasUrls():
            event.acceptProposedAction()

    def dropEvent(self, event):
        urls = [u.toLocalFile() for u in event.mimeData().urls()]
        if len(urls) >= 2:
            self.load("source", urls[0]) and self.load("target", urls[1])
        elif urls:
            x = event.position().x() if hasattr(event, "position") else event.pos().x()
            self.load("source" if x < self.centralWidget().width() / 2 else "target", urls[0])

    # ------------------------------------------------------------- landmarks
    def pick_point(self, side: str, point) -> int | None:
        """A click on a surface: snap to the nearest vertex and add (or move) a landmark."""
        mesh = getattr(self.session, side)
        if mesh is None or point is None:
            return None
        v = self._snap(side, point)
        repick = self.landmark_buttons["Re-pick"]
        row = self._selected_row()
        try:
            if repick.isChecked() and row is not None:
                picks = self.session.landmarks.on(side)
                if row >= len(picks):
                    raise InputError(f"landmark {row + 1} has no {side} vertex to move")
                self.session.move(side, row, v)
                repick.setChecked(False)
                return v
            self.session.pick(side, v)
        except InputError as exc:
            self.show_error(str(exc))
            return None
        return v

    def _snap(self, side: str, point) -> int:
        """The vertex of that side's mesh nearest a 3D point."""
        tree = self._trees.get(side)
        if tree is None:
            tree = self._trees[side] = cKDTree(getattr(self.session, side).V)
        return int(tree.query(np.asarray(point, float))[1])

    def _landmark_positions(self, side: str) -> np.ndarray:
        mesh = getattr(self.session, side)
        picks = self.session.landmarks.on(side)
        if mesh is None or not picks:
            return np.zeros((0, 3))
        return np.asarray(mesh.V)[list(picks)]

    def _drag_moved(self, side: str, row: int, vertex: int):
        """A landmark dragged along the surface (app.drag) lands on a vertex: one undoable move."""
        picks = self.session.landmarks.on(side)
        if picks[row] != vertex:
            self.session.move(side, row, vertex)
        self.table.selectRow(row)
        self.statusBar().showMessage(f"landmark {row + 1} moved to {side} vertex {vertex}")

    def _selected_row(self) -> int | None:
        rows = sorted({i.row() for i in self.table.selectedIndexes()})
        return rows[0] if rows else None

    def delete_selected(self):
        r = self._selected_row()
        if r is not None:
            self.session.delete(r)

    def _clear_landmarks(self):
        if self._confirm("Remove every landmark?"):
            self.session.clear_landmarks()

    def session_undo(self):
        self.session.undo()

    def session_redo(self):
        self.session.redo()

    def mirror_selected(self):
        sym = self.session.symmetry
        r = self._selected_row()
        lm = self.session.landmarks
        if sym is None:
            self.show_error("compute the symmetry of the source first (View > Symmetry)")
            return
        if r is None or r >= len(lm.source):
            self.show_error("select a landmark placed on the source")
            return
        self.session.pick("source", int(sym.p2p[lm.source[r]]))

    def _on_table_edit(self, item):
        if item.column() == 3 and not self._filling_table:
            self.session.rename(item.row(), item.text())

    _filling_table = False

    def _suspect_landmarks(self) -> dict:
        """Rows the last run's consistency check found at odds with the others: {row: message}.
        Only while the landmarks are the ones checked (an edit makes the check stale)."""
        if self.landmark_check is None:
            return {}
        pairs, check = self.landmark_check
        current = self.session.landmark_array()
        if current.shape != pairs.shape or not np.array_equal(current, pairs):
            return {}
        return dict(zip(np.flatnonzero(check.suspect).tolist(), check.messages()))

    def _refresh_landmarks(self):
        lm = self.session.landmarks
        n = max(len(lm.source), len(lm.target))
        suspect = self._suspect_landmarks()
        self._filling_table = True
        self.table.setRowCount(n)
        for i in range(n):
            vals = [str(i + 1), str(lm.source[i]) if i < len(lm.source) else "-",
                    str(lm.target[i]) if i < len(lm.target) else "-", lm.name(i)]
            for c, val in enumerate(vals):
                it = QtWidgets.QTableWidgetItem(val)
                if c != 3:
                    it.setFlags(it.flags() & ~QtCore.Qt.ItemFlag.ItemIsEditable)
                if i in suspect:
                    it.setBackground(QtGui.QColor(255, 200, 190))
                    it.setToolTip(suspect[i])
                self.table.setItem(i, c, it)
        self._filling_table = False
        for side, view, picks in (("source", self.view_source, lm.source), ("target", self.view_target, lm.target)):
            mesh = getattr(self.session, side)
            view.remove_actor("landmarks")
            if mesh is None or not picks:
                view.render()
                continue
            pts = np.asarray(mesh.V)[list(picks)]
            view.add_point_labels(pts, [str(i + 1) for i in range(len(picks))], name="landmarks", point_size=10,
                                  point_color="red", font_size=14, shape_opacity=0.6, always_visible=True, reset_camera=False)
            view.render()

    def _open_landmarks(self):
        path, _ = QtWidgets.QFileDialog.getOpenFileName(self, "Open landmarks", "", "Landmarks (*.json *.txt)")
        if path:
            self.load_landmarks(path)

    def load_landmarks(self, path, path_target=None) -> bool:
        try:
            self.session.load_landmarks(path, path_target)
            return True
        except InputError as exc:
            self.show_error(str(exc))
            return False

    def _import_pid(self):
        a, _ = QtWidgets.QFileDialog.getOpenFileName(self, "Source .pid", "", "Feature points (*.pid)")
        if a:
            b, _ = QtWidgets.QFileDialog.getOpenFileName(self, "Target .pid", str(Path(a).parent), "Feature points (*.pid)")
            if b:
                self.load_landmarks(a, b)

    def _save_landmarks(self):
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, "Save landmarks", "landmarks.json", "JSON (*.json)")
        if path:
            try:
                self.session.save_landmarks(path)
            except InputError as exc:
                self.show_error(str(exc))

    # ------------------------------------------------------------- views
    def link_cameras(self, on: bool):
        """Linked views turn and zoom together, each framing its own mesh (:func:`app.camera.relative_camera`)."""
        for view, obs in self._cam_observers:
            view.iren.remove_observer(obs)
        self._cam_observers = []
        self._linked = on
        if on:
            for a, b in ((self.view_source, self.view_target), (self.view_target, self.view_source)):
                obs = a.iren.add_observer("InteractionEvent", lambda *_, a=a, b=b: self._follow(a, b))
                self._cam_observers.append((a, obs))
            self._follow(self.view_source, self.view_target)

    def _side_of(self, view) -> str:
        return "source" if view is self.view_source else "target"

    def _follow(self, leader, follower):
        """``follower``'s camera framing its mesh as ``leader``'s frames its own."""
        a, b = getattr(self.session, self._side_of(leader)), getattr(self.session, self._side_of(follower))
        if a is None or b is None:
            return
        cam = leader.camera
        pos, focal, up = relative_camera(cam.position, cam.focal_point, cam.up, bounding_sphere(a.V), bounding_sphere(b.V))
        fc = follower.camera
        fc.position, fc.focal_point, fc.up = tuple(pos), tuple(focal), tuple(up)
        fc.view_angle = cam.view_angle
        follower.renderer.ResetCameraClippingRange()
        follower.render()

    def reset_view(self):
        """Each view looks at its mesh upright and from the front (:func:`app.camera.guess_view`), fitted;
        linked views then follow the source's direction."""
        if self._closed:
            return
        for view in (self.view_source, self.view_target):
            mesh = getattr(self.session, self._side_of(view))
            if mesh is None:
                continue
            front, up = guess_view(mesh.V, self.view_up)
            sph = bounding_sphere(mesh.V)
            w, h = view.window_size
            aspect = w / h if w > 1 and h > 1 else 1.0  # not laid out yet: showEvent fits again
            d = 1.05 * fit_distance(sph.radius, view.camera.view_angle, aspect)
            view.camera.focal_point = tuple(sph.center)
            view.camera.position = tuple(sph.center + d * front)
            view.camera.up = tuple(up)
            view.renderer.ResetCameraClippingRange()
            view.render()
        if self._linked and self.session.source is not None:
            self._follow(self.view_source, self.view_target)

    def set_view_up(self, axis: str | None):
        """Up for both views: one of +X/+Y/+Z, or None to guess it from each mesh."""
        if axis is not None and axis not in AXES:
            raise ValueError(axis)
        self.view_up = axis
        self.reset_view()

    def _set_lod(self, on: bool, reason: str = "camera"):
        """Large meshes drawn as their coarse stand-ins (``app.lod``) while any reason holds: a camera or a
        landmark moving (both views: the cameras may be linked), or a run whose full frames are too slow."""
        before = bool(self._lod_reasons)
        (self._lod_reasons.add if on else self._lod_reasons.discard)(reason)
        if bool(self._lod_reasons) == before or not self._proxy:
            return
        self._engage_proxies(bool(self._lod_reasons))
        if not self._lod_reasons:
            self.view_source.render()
            self.view_target.render()

    def _engage_proxies(self, on: bool):
        for side, px in self._proxy.items():
            if side not in self._actor:
                continue
            full = {"texture": self._actor[side], "error": self._err_actor[side]}
            px.engage(full) if on else px.release(full)

    def _run_lod(self, on: bool):
        """A run on a large target draws its per-iteration updates on the stand-in when a full frame of the
        target view takes longer than RUN_FRAME_BUDGET (a software renderer); the full mesh comes back when
        the run ends."""
        if not on:
            self._set_lod(False, "run")
            return
        self.run_stand_in = None
        if "target" not in self._proxy or self._lod_reasons:
            return
        t = time.perf_counter()
        self.view_target.render()
        full_frame = time.perf_counter() - t
        if full_frame > RUN_FRAME_BUDGET:
            self.run_stand_in = {"full_frame_ms": 1000 * full_frame, "triangles": self._proxy["target"].n_triangles}
            log.info("a full frame of the target took %.0f ms: the run's updates draw its %d-triangle stand-in",
                     1000 * full_frame, self._proxy["target"].n_triangles)
            self._set_lod(True, "run")
            self.view_target.render()

    def _on_session(self, event, payload):
        if event == "mesh":
            self._trees.pop(payload, None)
            self._show(payload)
            self._refresh_landmarks()
            self._reset_replay()
        elif event == "landmarks":
            self._refresh_landmarks()
        elif event == "map":
            self._update_colours()
            self.energy.set_data(self.session.history)
        elif event == "history":
            self._update_colours()

    def _show(self, side):
        mesh = getattr(self.session, side)
        view = self.view_source if side == "source" else self.view_target
        view.clear_actors()
        poly = _display_poly(mesh)
        if side == "source":
            self._source_rgb = source_texture(mesh)  # the texture every update pulls back
            poly.point_data["rgb"] = self._source_rgb
        else:
            poly.point_data["rgb"] = np.full((mesh.n_vertices, 3), 200, np.uint8)
        self._actor[side] = view.add_mesh(poly, scalars="rgb", rgb=True, interpolation="gouraud", name="mesh")
        err = _display_poly(mesh)
        err.point_data["error"] = np.zeros(mesh.n_vertices)
        self._err_actor[side] = view.add_mesh(err, scalars="error", clim=ERROR_RANGE, cmap="viridis", interpolation="gouraud",
                                              name="error", scalar_bar_args={"title": self._error_title(side), "n_labels": 3})
        self._err_actor[side].SetVisibility(False)
        self._mesh[side], self._err_mesh[side] = poly, err
        self._proxy.pop(side, None)
        if mesh.F.shape[0] >= LOD_MIN_TRIANGLES:
            px = Proxy(poly)
            px.copy_from(poly, err)
            px.actors["texture"] = view.add_mesh(px.texture, scalars="rgb", rgb=True, interpolation="gouraud",
                                                 name="mesh_lod", reset_camera=False)
            px.actors["error"] = view.add_mesh(px.error, scalars="error", clim=ERROR_RANGE, cmap="viridis",
                                               interpolation="gouraud", show_scalar_bar=False, name="error_lod",
                                               reset_camera=False)
            for a in px.actors.values():
                a.SetVisibility(False)
            self._proxy[side] = px
        view.add_text(f"{side}: {mesh.name} ({mesh.n_vertices} vertices)", font_size=9, name="title")
        self._apply_mode()
        self.reset_view()

    def _texture(self) -> np.ndarray:
        """The source's per-vertex texture (computed once per source mesh)."""
        if len(self._source_rgb) != self.session.source.n_vertices:
            self._source_rgb = source_texture(self.session.source)
        return self._source_rgb

    def _error_title(self, side):
        if side == "source":
            return "d(x, mirror x) / sqrt(area)"
        return "geodesic error / sqrt(area)" if self.session.ground_truth_known() else "kernel distortion (no ground truth)"

    def set_colour_mode(self, mode: str):
        if mode not in ("texture", "error", "symmetry"):
            raise ValueError(mode)
        if mode == "error" and not self.session.ground_truth_known():
            self.statusBar().showMessage("no ground truth for these meshes (different vertex counts): "
                                         "showing the per-vertex kernel distortion instead")
        if mode != "symmetry" and "target" not in self._actor and self.session.target is not None:
            self._show("target")  # leaving symmetry mode: the target comes back
        self._colour_mode = mode
        self._apply_mode()
        self._update_colours()

    def _apply_mode(self):
        engaged = bool(self._lod_reasons)
        if engaged:
            self._engage_proxies(False)  # the full actors' visibility is what the stand-ins copy
        for side, view in (("source", self.view_source), ("target", self.view_target)):
            if side not in self._actor:
                continue
            err_on = (self._colour_mode == "error" and side == "target") or (self._colour_mode == "symmetry" and side == "source")
            self._actor[side].SetVisibility(not err_on)
            self._err_actor[side].SetVisibility(err_on)
            for bar in list(view.scalar_bars.values()):
                bar.SetVisibility(err_on)
        if engaged:
            self._engage_proxies(True)
        for view in (self.view_source, self.view_target):
            view.render()

    def _update_colours(self):
        t0 = time.perf_counter()
        s = self.session
        if s.p2p_yx is None or "target" not in self._mesh or s.source is None:
            return
        if self._colour_mode == "error":
            e = s.error_per_target_vertex()
            if e is None:
                e = s.distortion_per_target_vertex()
                if e is not None and self._distortion_range is None:
                    self._distortion_range = (0.0, float(np.percentile(e, 99)) or 1.0)  # fixed from the first map on
                    self._err_actor["target"].mapper.scalar_range = self._distortion_range
                    if "target" in self._proxy:
                        self._proxy["target"].actors["error"].mapper.scalar_range = self._distortion_range
            self._err_mesh["target"].point_data["error"][:] = e if e is not None else 0.0
            self._err_mesh["target"].Modified()
        else:
            self._mesh["target"].point_data["rgb"][:] = self._texture()[s.p2p_yx]
            self._mesh["target"].Modified()
        if "target" in self._proxy:
            self._proxy["target"].copy_from(self._mesh["target"], self._err_mesh["target"])
        self.view_target.render()
        self.updates += 1
        self.update_started.append(t0)
        self.update_seconds.append(time.perf_counter() - t0)

    # ------------------------------------------------------------- replay
    def _reset_replay(self):
        self.slider.setEnabled(False)
        self.slider_label.setText("no run yet")

    def _arm_replay(self):
        n = len(self.session.frames)
        if n:
            self.slider.blockSignals(True)
            self.slider.setRange(0, n - 1)
            self.slider.setValue(n - 1)
            self.slider.blockSignals(False)
            self.slider.setEnabled(True)
            self.slider_label.setText(f"iteration {self.session.frames[-1].iteration} of {n}")

    def _on_slider(self, i):
        if 0 <= i < len(self.session.frames):
            self.session.show_frame(i)
            f = self.session.frames[i]
            self.slider_label.setText(f"iteration {f.iteration}: distortion {f.distortion:.3e}")

    # ------------------------------------------------------------- export
    def screenshot(self, path, which: str = "both"):
        """PNG of the source view, the target view, or both side by side (atomic)."""
        from PIL import Image

        from icskm_core.io import atomic_write_bytes

        imgs = []
        if which in ("both", "source"):
            imgs.append(self.view_source.screenshot(None, return_img=True))
        if which in ("both", "target"):
            imgs.append(self.view_target.screenshot(None, return_img=True))
        h = min(i.shape[0] for i in imgs)
        buf = io.BytesIO()
        Image.fromarray(np.concatenate([i[:h] for i in imgs], axis=1)).save(buf, format="PNG")
        atomic_write_bytes(path, buf.getvalue())

    def _screenshot_dialog(self):
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, "Screenshot", "studio.png", "PNG (*.png)")
        if path:
            try:
                self.screenshot(path)
            except InputError as exc:
                self.show_error(str(exc))

    def export_frames(self, folder) -> int:
        """Replay the stored iterations into ``folder/frame_NNN.png``; returns the count (0 and a
        message when the folder cannot be written: nothing half-written is left, each file is atomic)."""
        folder = Path(folder)
        try:
            folder.mkdir(parents=True, exist_ok=True)
            return self._export_frames_to(folder)
        except OSError as exc:
            self.show_error(f"{folder}: cannot write here ({exc.strerror})")
        except InputError as exc:
            self.show_error(str(exc))
        self._arm_replay()
        return 0

    def _export_frames_to(self, folder: Path) -> int:
        names = []
        for i in range(len(self.session.frames)):
            self.session.show_frame(i)
            names.append(folder / f"frame_{self.session.frames[i].iteration:03d}.png")
            self.screenshot(names[-1])
        if names:  # and an animated GIF of them
            from PIL import Image

            from icskm_core.io import atomic_write_bytes

            imgs = [Image.open(p).convert("RGB").quantize(colors=128) for p in names]
            buf = io.BytesIO()
            imgs[0].save(buf, format="GIF", save_all=True, append_images=imgs[1:], duration=150, loop=0)
            atomic_write_bytes(folder / "iterations.gif", buf.getvalue())
        self._arm_replay()
        return len(self.session.frames)

    def _export_frames_dialog(self):
        if not self.session.frames:
            self.show_error("no iterations to export: run ICSKM first")
            return
        d = QtWidgets.QFileDialog.getExistingDirectory(self, "Folder for the frames")
        if d:
            self.export_frames(d)

    def _save_map(self):
        if self.session.p2p_xy is None:
            self.show_error("no map yet: run ICSKM first")
            return
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, "Export map", "map.txt")
        if path:
            self.export_map(path)

    def export_map(self, path) -> bool:
        """Write the map shown (atomic); a message, and False, when it cannot be written."""
        from icskm_core.io import write_map

        try:
            write_map(path, self.session.p2p_xy)
            return True
        except InputError as exc:
            self.show_error(str(exc))
            return False

    # ------------------------------------------------------------- parameters
    def _sync_params_from(self, o: Options):
        self.p_k.setValue(o.k)
        self.p_iters.setValue(o.iters)
        self.p_samples.setValue(o.samples)
        self.p_beta.setValue(o.beta)
        self.p_kernel.setText(str(o.kernel))
        self.p_method.setCurrentText(o.method)
        self.p_orient.setChecked(o.orientation_filter)
        self.p_seed.setValue(o.seed)
        self.p_restarts.setValue(o.restarts)
        self.p_polish.setValue(o.polish)
        self._k_start = o.k_start
        self._preset_options = o  # what the panel does not show (sampling, search) comes from the preset

    def options_from_panel(self) -> Options:
        k = self.p_k.value()
        k_start = None if self._k_start is None else min(self._k_start, k)
        return replace(self._preset_options, k=k, iters=self.p_iters.value(), samples=self.p_samples.value(),
                       beta=self.p_beta.value(), kernel=parse_kernel(self.p_kernel.text()), method=self.p_method.currentText(),
                       orientation_filter=self.p_orient.isChecked(), seed=self.p_seed.value(), k_start=k_start,
                       restarts=self.p_restarts.value(), polish=self.p_polish.value())

    # ------------------------------------------------------------- running
    def _busy(self, busy: bool):
        self.run_button.setEnabled(not busy)
        self.symmetry_button.setEnabled(not busy)
        self.cancel_button.setEnabled(busy)

    def start_run(self):
        s = self.session
        if self._worker is not None:
            return
        if s.source is None or s.target is None:
            self.show_error("load a source and a target mesh first")
            return
        try:
            opts = self.options_from_panel()
        except ValueError as exc:
            self.show_error(f"bad parameter: {exc}")
            return
        if max(s.source.n_vertices, s.target.n_vertices) > LARGE_MESH and not self._confirm(
                "These meshes are large: the eigen-decomposition alone can take minutes. Start?"):
            return
        s.options = opts
        self.last_error = None
        pairs = s.landmark_array()
        init = "landmarks" if len(pairs) >= 3 else "auto"
        if s.p2p_xy is not None and len(s.p2p_xy) == s.source.n_vertices:
            init = np.array(s.p2p_xy)  # warm start from the map shown
        self.progress.setRange(0, frame_count(opts))
        self.progress.setValue(0)
        self._busy(True)
        self.status.setText("computing spectra...")
        source, target = s.source, s.target
        want_distortion = not s.ground_truth_known()
        want_geodesic = s.ground_truth_known() and self.evaluate_runs
        self.evaluation = None
        self.confidence = None
        self.failure = None
        self._running_match = True
        self._distortion_range = None

        self._engine = EngineProcess(match_events, source, target, opts, pairs, init, want_distortion, want_geodesic)

        @thread_worker
        def work(engine=self._engine):
            yield from engine.events()

        self._run_lod(True)
        self._launch(work(), self._on_progress, self._on_run_finished)

    def _launch(self, worker, on_yield, on_done):
        worker.yielded.connect(on_yield)
        worker.errored.connect(self._on_error)
        worker.finished.connect(on_done)
        self._worker = worker
        self._t0 = time.perf_counter()
        worker.start()

    def cancel_run(self):
        if self._worker is not None:
            self._worker.quit()
            if self._engine is not None:
                self._engine.stop()  # the engine process ends now; the last map shown stays
            self.status.setText("cancelling...")
            # the relay ends as soon as the killed process's pipe closes; should it not, the window
            # does not wait for it: ready again within CANCEL_WITHIN seconds whatever the engine does
            worker = self._worker
            QtCore.QTimer.singleShot(int(1000 * CANCEL_WITHIN), lambda: self._abandon(worker))

    def _abandon(self, worker):
        """The worker a Cancel asked to stop has not finished: let it go, and be ready again."""
        if self._worker is not worker:
            return
        log.warning("the engine's relay did not end within %.0f s of Cancel: abandoned", CANCEL_WITHIN)
        for sig in (worker.yielded, worker.errored, worker.finished):
            try:
                sig.disconnect()
            except (RuntimeError, TypeError):
                pass
        if self._engine is not None:
            self._engine.stop()
        self._on_run_finished() if self._running_match else self._on_symmetry_finished()

    def _on_failure(self, failure) -> None:
        """The engine died or raised (``("failed", EngineFailure)``): say what and what to try; the last map stays."""
        self.failure = failure
        self.show_error(failure.text())

    def _on_progress(self, item):
        if item[0] == "phase":
            self.status.setText(item[1] + "...")
            return
        if item[0] == "failed":
            self._on_failure(item[1])
            return
        if item[0] == "confidence":
            self.confidence = item[1]
            return
        if item[0] == "landmarks":
            self.landmark_check = (np.asarray(item[1]), item[2])
            self._refresh_landmarks()
            return
        if item[0] == "evaluation":
            self.evaluation = item[1]
            self.status.setText(self._run_status + "\n" + self._evaluation_line())
            return
        _, it, n, dist, p2p_xy, p2p_yx, elapsed, dmap, emap = item
        self.session.set_result(p2p_xy, p2p_yx, it, dist, elapsed, dmap, emap)
        self.progress.setValue(it)
        eta = elapsed / it * (n - it)
        self._run_status = f"{frame_label(self.session.options, it)}  distortion {dist:.3e}  elapsed {elapsed:.1f}s  ETA {eta:.1f}s"
        self.status.setText(self._run_status)
        if self.frames_dir is not None:
            self.frames_dir.mkdir(parents=True, exist_ok=True)
            self.screenshot(self.frames_dir / f"frame_{it:03d}.png")
            self.frame_rendered.emit(it)

    def _evaluation_line(self) -> str:
        e = self.evaluation
        return (f"geodesic error at 1024 samples (truth: vertex i -> vertex i): {e['within_0.025']:.1f} / "
                f"{e['within_0.05']:.1f} / {e['within_0.1']:.1f} % within 0.025 / 0.05 / 0.1, mean {e['mean']:.4f}")

    def _on_error(self, exc):
        self.show_error(str(exc) if isinstance(exc, InputError) else f"run failed: {exc!r}")

    def _on_run_finished(self):
        self._worker = None
        self._engine = None
        self._run_lod(False)
        self._busy(False)
        if self.failure is not None:
            kept = "; the last map is kept" if self.session.frames else ""
            self.status.setText(f"run failed: {self.failure.text()}{kept}")
        elif self.last_error is None:
            n = len(self.session.frames)
            done = n and n == frame_count(self.session.options)
            text = self._run_status.split("  ETA")[0] + ("  done" if done else "  cancelled: last map kept")
            if self.evaluation is not None:
                text += "\n" + self._evaluation_line()
            if self.confidence is not None and done:
                text += "\n" + self.confidence.line()
            self.status.setText(text if n else "stopped before the first iteration")
        self._arm_replay()
        self.run_finished.emit()

    # ------------------------------------------------------------- symmetry
    def start_symmetry(self):
        s = self.session
        if self._worker is not None:
            return
        if s.source is None:
            self.show_error("load a source mesh first")
            return
        self.last_error = None
        self.failure = None
        self._running_match = False
        self._busy(True)
        self.status.setText("symmetry: computing the spectrum...")
        mesh = s.source

        self._engine = EngineProcess(symmetry_events, mesh)

        @thread_worker
        def work(engine=self._engine):
            yield from engine.events()

        self.progress.setRange(0, 1)
        self._launch(work(), self._on_symmetry_progress, self._on_symmetry_finished)

    def _on_symmetry_progress(self, item):
        if item[0] == "failed":
            self._on_failure(item[1])
            return
        if item[0] == "phase":
            self.status.setText(item[1])
        elif item[0] == "iteration":
            self.progress.setRange(0, item[2])
            self.progress.setValue(item[1])
            self.status.setText(f"symmetry: refinement {item[1]}/{item[2]}")
        else:
            self.show_symmetry(item[1])

    def show_symmetry(self, result):
        """Distance colour map with the axis on the source view; the mirrored texture on the target view."""
        s = self.session
        s.set_symmetry(result)
        self._err_mesh["source"].point_data["error"][:] = result.distance
        self._err_mesh["source"].Modified()
        if "source" in self._proxy:
            self._proxy["source"].copy_from(error=self._err_mesh["source"])
            self._proxy["source"].actors["error"].mapper.scalar_range = self._err_actor["source"].mapper.scalar_range
        view = self.view_target
        view.clear_actors()
        self._proxy.pop("target", None)
        poly = _display_poly(s.source)
        poly.point_data["rgb"] = self._texture()[result.p2p]
        view.add_mesh(poly, scalars="rgb", rgb=True, interpolation="gouraud", name="mesh")
        view.add_text("source, texture pulled through its symmetry (mirrored)", font_size=9, name="title")
        self._actor.pop("target", None)
        self._mesh.pop("target", None)
        self._colour_mode = "symmetry"
        self._apply_mode()
        if len(result.axis):
            self.view_source.add_points(np.asarray(s.source.V)[result.axis], color="red", point_size=6,
                                        render_points_as_spheres=True, name="axis", reset_camera=False)
        self.status.setText(f"symmetry: orientation {result.orientation:+.2f} (-1 = reversing), {len(result.axis)} axis vertices "
                            f"(red), {result.info['timings']['total']:.1f}s")
        self.view_source.render()
        view.render()

    def _on_symmetry_finished(self):
        self._worker = None
        self._engine = None
        self._busy(False)
        self.symmetry_finished.emit()

    def showEvent(self, event):
        super().showEvent(event)
        if not self._gl_tuned:
            self._gl_tuned = True
            QtCore.QTimer.singleShot(0, self.reset_view)  # the views have their sizes now: fit them
            # Multisampling costs a software renderer several times per frame (david12's view under llvmpipe on
            # the 2-core VM, the machine busy: 240-470 ms per update with 4 samples, 76-80 ms without).
            for view in (self.view_source, self.view_target):
                if software_renderer(view):
                    view.ren_win.SetMultiSamples(0)
                    log.info("software OpenGL: multisampling off")

    def closeEvent(self, event):
        self._closed = True
        if self._worker is not None:
            self._worker.quit()
            if self._engine is not None:
                self._engine.stop()
        self.view_source.close()
        self.view_target.close()
        super().closeEvent(event)
