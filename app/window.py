"""Main window: two linked views (source | target), a run panel, the worker.

VTK is touched only here, on the GUI thread: per iteration the worker sends
numpy arrays, and the colours of the meshes already shown are overwritten
in place, then rendered once (no actor is re-added).
"""

from __future__ import annotations

import logging
import time

import numpy as np
import pyvista as pv
from pyvistaqt import QtInteractor
from qtpy import QtCore, QtWidgets
from superqt.utils import thread_worker

from icskm_core import InputError, match_iter
from icskm_core.icskm import IterationState

from .model import Session

log = logging.getLogger(__name__)


def position_colours(V: np.ndarray) -> np.ndarray:
    """Per-vertex RGB (uint8) from normalised positions: a smooth, readable texture."""
    lo, hi = V.min(0), V.max(0)
    c = (V - lo) / np.where(hi > lo, hi - lo, 1)
    stripes = 0.5 + 0.5 * np.sign(np.sin(12 * c[:, 2]))  # bands along the height show sliding
    rgb = np.stack([c[:, 0], 0.35 + 0.5 * stripes * c[:, 1], 1 - c[:, 0]], 1)
    return (255 * np.clip(rgb, 0, 1)).astype(np.uint8)


class StudioWindow(QtWidgets.QMainWindow):
    run_finished = QtCore.Signal()

    def __init__(self, session: Session):
        super().__init__()
        self.session = session
        self.setWindowTitle("ICSKM Studio")
        self.resize(1400, 800)
        central = QtWidgets.QWidget()
        layout = QtWidgets.QVBoxLayout(central)
        views = QtWidgets.QHBoxLayout()
        self.view_source = QtInteractor(central)
        self.view_target = QtInteractor(central)
        views.addWidget(self.view_source.interactor)
        views.addWidget(self.view_target.interactor)
        layout.addLayout(views, 1)
        panel = QtWidgets.QHBoxLayout()
        self.run_button = QtWidgets.QPushButton("Run ICSKM")
        self.cancel_button = QtWidgets.QPushButton("Cancel")
        self.cancel_button.setEnabled(False)
        self.progress = QtWidgets.QProgressBar()
        self.status = QtWidgets.QLabel("ready")
        for w in (self.run_button, self.cancel_button, self.progress, self.status):
            panel.addWidget(w)
        layout.addLayout(panel)
        self.setCentralWidget(central)
        self.run_button.clicked.connect(self.start_run)
        self.cancel_button.clicked.connect(self.cancel_run)
        self._mesh = {}
        self._worker = None
        self.updates = 0
        self.last_error = None
        self._build_menu()
        session.subscribe(self._on_session)
        self.view_target.renderer.camera = self.view_source.renderer.camera  # linked cameras
        self.view_source.iren.add_observer("InteractionEvent", lambda *a: self.view_target.render())
        self.view_target.iren.add_observer("InteractionEvent", lambda *a: self.view_source.render())
        for side in ("source", "target"):
            if getattr(session, side) is not None:
                self._show(side)

    # ------------------------------------------------------------- menus and loading
    def _build_menu(self):
        m = self.menuBar().addMenu("&File")
        for side in ("source", "target"):
            act = m.addAction(f"Open {side}...")
            act.triggered.connect(lambda _=False, s=side: self._open_dialog(s))
        m.addAction("Open landmarks...").triggered.connect(self._open_landmarks)
        m.addAction("Save map...").triggered.connect(self._save_map)
        m.addAction("Screenshot...").triggered.connect(lambda: self._screenshot_dialog())
        m.addSeparator()
        m.addAction("Quit").triggered.connect(self.close)

    def _open_dialog(self, side):
        path, _ = QtWidgets.QFileDialog.getOpenFileName(self, f"Open {side} mesh", "", "Meshes (*.off *.obj *.ply *.stl)")
        if path:
            self.load(side, path)

    def load(self, side, path) -> bool:
        try:
            self.session.load(side, path)
            return True
        except InputError as exc:
            self.show_error(str(exc))
            return False

    def _open_landmarks(self):
        path, _ = QtWidgets.QFileDialog.getOpenFileName(self, "Open landmarks", "", "Landmarks (*.txt *.json)")
        if path:
            try:
                self.session.load_landmarks(path)
            except InputError as exc:
                self.show_error(str(exc))

    def _save_map(self):
        if self.session.p2p_xy is None:
            self.show_error("no map yet: run ICSKM first")
            return
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, "Save map", "map.txt")
        if path:
            from icskm_core.io import write_map

            write_map(path, self.session.p2p_xy)

    def _screenshot_dialog(self):
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, "Screenshot", "studio.png", "PNG (*.png)")
        if path:
            self.screenshot(path)

    def show_error(self, message: str):
        self.last_error = message
        self.status.setText("error: " + message)
        if QtWidgets.QApplication.platformName() != "offscreen" and not getattr(self, "quiet_dialogs", False):
            QtWidgets.QMessageBox.warning(self, "ICSKM Studio", message)

    # ------------------------------------------------------------- views
    def _on_session(self, event, payload):
        if event == "mesh":
            self._show(payload)
        elif event == "map":
            self._update_colours()

    def _show(self, side):
        mesh = getattr(self.session, side)
        view = self.view_source if side == "source" else self.view_target
        view.clear()
        faces = np.hstack([np.full((mesh.n_faces, 1), 3), mesh.F]).ravel()
        poly = pv.PolyData(np.asarray(mesh.V), faces)
        src = self.session.source
        poly.point_data["rgb"] = position_colours(mesh.V) if side == "source" or src is None else np.full((mesh.n_vertices, 3), 200, np.uint8)
        view.add_mesh(poly, scalars="rgb", rgb=True, smooth_shading=True)
        view.add_text(f"{side}: {mesh.name} ({mesh.n_vertices} vertices)", font_size=9)
        self._mesh[side] = poly
        view.reset_camera()
        view.render()

    def _update_colours(self):
        if self.session.p2p_yx is None or "target" not in self._mesh:
            return
        src_rgb = position_colours(self.session.source.V)
        self._mesh["target"].point_data["rgb"][:] = src_rgb[self.session.p2p_yx]
        self._mesh["target"].Modified()
        self.view_target.render()
        self.updates += 1

    def screenshot(self, path):
        img_a = self.view_source.screenshot(None, return_img=True)
        img_b = self.view_target.screenshot(None, return_img=True)
        h = min(img_a.shape[0], img_b.shape[0])
        from PIL import Image

        from icskm_core.io import atomic_write_bytes
        import io

        buf = io.BytesIO()
        Image.fromarray(np.concatenate([img_a[:h], img_b[:h]], axis=1)).save(buf, format="PNG")
        atomic_write_bytes(path, buf.getvalue())

    # ------------------------------------------------------------- running
    def start_run(self):
        s = self.session
        if s.source is None or s.target is None:
            self.show_error("load a source and a target mesh first")
            return
        pairs = s.landmark_array()
        init = "landmarks" if len(pairs) >= 3 else "auto"
        if s.p2p_xy is not None:
            init = np.array(s.p2p_xy)  # warm start from the current map
        opts = s.options
        self.progress.setRange(0, opts.iters)
        self.progress.setValue(0)
        self.run_button.setEnabled(False)
        self.cancel_button.setEnabled(True)
        self.status.setText("computing spectra...")

        @thread_worker
        def work():
            for ev in match_iter(s.source, s.target, opts, landmarks=pairs if len(pairs) else None, init=init):
                if isinstance(ev, IterationState):
                    p2p_xy, p2p_yx = ev.maps()
                    yield (ev.iteration, ev.n_iterations, ev.distortion, p2p_xy, p2p_yx, ev.elapsed)
                else:
                    yield ev.name

        w = work()
        w.yielded.connect(self._on_progress)
        w.errored.connect(self._on_error)
        w.finished.connect(self._on_finished)
        self._worker = w
        self._t0 = time.perf_counter()
        w.start()

    def cancel_run(self):
        if self._worker is not None:
            self._worker.quit()
            self.status.setText("cancelling...")

    def _on_progress(self, item):
        if isinstance(item, str):
            self.status.setText(f"{item}...")
            return
        it, n, dist, p2p_xy, p2p_yx, elapsed = item
        self.session.set_result(p2p_xy, p2p_yx, it, dist)
        self.progress.setValue(it)
        eta = elapsed / it * (n - it)
        self.status.setText(f"iteration {it}/{n}  distortion {dist:.3e}  ETA {eta:.1f}s")

    def _on_error(self, exc):
        self.show_error(str(exc) if isinstance(exc, InputError) else f"run failed: {exc!r}")

    def _on_finished(self):
        self._worker = None
        self.run_button.setEnabled(True)
        self.cancel_button.setEnabled(False)
        if self.last_error is None:
            self.status.setText(self.status.text().replace("ETA", "done, ETA") if self.session.history else "stopped")
        self.run_finished.emit()

    def closeEvent(self, event):
        if self._worker is not None:
            self._worker.quit()  # the generator stops at its next yield
        self.view_source.close()
        self.view_target.close()
        super().closeEvent(event)
