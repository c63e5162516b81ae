"""The studio's file dialogs: each asks for a path and hands it to the window's method that does the work.

Kept apart so that the window's methods (``load``, ``export_map``,
``save_session``, ...) take paths and can be driven by tests and the
scripted mode without a dialog.
"""

from __future__ import annotations

from pathlib import Path

from qtpy import QtCore, QtWidgets

from icskm_core.errors import InputError

MESHES = "Meshes (*.off *.obj *.ply *.stl)"
SESSIONS = "ICSKM sessions (*.icskm)"
POINTS = "Landmark points (*.pp *.mrk.json)"


class Dialogs:
    def __init__(self, window):
        self.w = window

    def _open(self, title, filt, folder=""):
        return QtWidgets.QFileDialog.getOpenFileName(self.w, title, folder, filt)[0]

    def _save(self, title, name, filt):
        return QtWidgets.QFileDialog.getSaveFileName(self.w, title, name, filt)[0]

    # ------------------------------------------------------------- meshes and recent files
    def open_mesh(self, side):
        path = self._open(f"Open {side} mesh", MESHES)
        if path:
            self.w.load(side, path)

    def remember(self, path):
        s = QtCore.QSettings("icskm", "studio")
        p = str(Path(path).resolve())
        s.setValue("recent", ([p] + [q for q in (s.value("recent") or []) if q != p])[:10])
        self.fill_recent()

    def fill_recent(self):
        menu = self.w.recent_menu
        menu.clear()
        for p in QtCore.QSettings("icskm", "studio").value("recent") or []:
            sub = menu.addMenu(Path(p).name)
            sub.addAction("as source").triggered.connect(lambda _=False, q=p: self.w.load("source", q))
            sub.addAction("as target").triggered.connect(lambda _=False, q=p: self.w.load("target", q))

    # ------------------------------------------------------------- sessions
    def open_session(self):
        path = self._open("Open session", SESSIONS)
        if path:
            self.w.open_session(path)

    def save_session(self):
        path = self._save("Save session", "studio.icskm", SESSIONS)
        if path:
            self.w.save_session(path if path.endswith(".icskm") else path + ".icskm")

    # ------------------------------------------------------------- landmarks and truth
    def open_landmarks(self):
        path = self._open("Open landmarks", "Landmarks (*.json *.txt)")
        if path:
            self.w.load_landmarks(path)

    def import_pair(self, what: str, filt: str):
        a = self._open(f"Source {what}", filt)
        if a:
            b = self._open(f"Target {what}", filt, str(Path(a).parent))
            if b:
                self.w.load_landmarks(a, b)

    def save_landmarks(self):
        path = self._save("Save landmarks", "landmarks.json", "JSON (*.json)")
        if path:
            self.w.attempt(self.w.session.save_landmarks, path)

    def export_points(self):
        """The landmarks as one .pp or .mrk.json file per shape (named after the chosen file)."""
        path = self._save("Export landmark points (source; the target's file gets _target)", "landmarks_source.pp", POINTS)
        if path:
            self.w.attempt(self.w.session.save_points, path)

    def open_truth(self):
        path = self._open("Ground-truth map (a target vertex per source vertex)", "Maps (*.txt *.map);;All files (*)")
        if path:
            self.w.attempt(self.w.session.load_truth, path)

    # ------------------------------------------------------------- exports
    def save_map(self):
        if self.w.session.p2p_xy is None:
            self.w.show_error("no map yet: run ICSKM first")
            return
        path = self._save("Export map", "map.txt", "Maps (*.txt)")
        if path:
            self.w.export_map(path)

    def export_obj(self):
        path = self._save("Export textured target", "target_textured.obj", "OBJ + MTL + PNG (*.obj)")
        if path:
            self.w.export_textured_obj(path)

    def export_ply(self, side):
        path = self._save(f"Export the {side} with its colours", f"{side}_colours.ply", "PLY (*.ply)")
        if path:
            self.w.export_colour_ply(path, side)

    def screenshot(self):
        path = self._save("Screenshot", "studio.png", "PNG (*.png)")
        if path:
            try:
                self.w.screenshot(path)
            except InputError as exc:
                self.w.show_error(str(exc))

    def export_frames(self):
        if not self.w.session.frames:
            self.w.show_error("no iterations to export: run ICSKM first")
            return
        d = QtWidgets.QFileDialog.getExistingDirectory(self.w, "Folder for the frames")
        if d:
            self.w.export_frames(d)
