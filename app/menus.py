"""The menu bar: an entry, and a shortcut where one is usual, for every common action."""

from __future__ import annotations

from qtpy import QtCore, QtGui, QtWidgets

from .camera import AXES


def build_menus(w) -> dict:
    """File, Edit, View and Run menus of window ``w``; returns the actions by name (tests press them)."""
    acts = {}
    bar = w.menuBar()

    def add(menu, name, fn, key=None):
        a = menu.addAction(name)
        if key:
            a.setShortcut(QtGui.QKeySequence(key))
        a.triggered.connect(lambda _=False: fn())
        acts[name] = a
        return a

    _file_menu(w, bar.addMenu("&File"), add)
    e = bar.addMenu("&Edit")
    add(e, "Undo", w.session.undo, QtGui.QKeySequence.StandardKey.Undo)
    add(e, "Redo", w.session.redo, QtGui.QKeySequence.StandardKey.Redo)
    add(e, "Delete landmark", w.delete_selected, QtGui.QKeySequence.StandardKey.Delete)
    panels = _view_menu(w, bar.addMenu("&View"), add, acts)
    r = bar.addMenu("&Run")
    add(r, "Run", w.start_run, "Ctrl+Return")
    add(r, "Cancel run", w.cancel_run, "Escape")
    add(r, "Symmetry of the source", w.start_symmetry)
    # every shortcut works wherever the focus is (a 3D view takes the keyboard focus, and a floating panel
    # is a window of its own); a modal dialog still shadows them
    for menu in bar.findChildren(QtWidgets.QMenu):
        for act in menu.actions():
            if not act.shortcut().isEmpty():
                act.setShortcutContext(QtCore.Qt.ShortcutContext.ApplicationShortcut)
    panels.setShortcutContext(QtCore.Qt.ShortcutContext.ApplicationShortcut)
    w.reset_view_action = acts["Reset view"]
    return acts


def _file_menu(w, m, add) -> None:
    d = w.dialogs
    add(m, "Open source...", lambda: d.open_mesh("source"), "Ctrl+O")
    add(m, "Open target...", lambda: d.open_mesh("target"), "Ctrl+Shift+O")
    w.recent_menu = m.addMenu("Recent files")
    d.fill_recent()
    m.addSeparator()
    add(m, "Open session...", d.open_session, "Ctrl+Shift+L")
    add(m, "Save session...", d.save_session, "Ctrl+Shift+E")
    m.addSeparator()
    add(m, "Open landmarks...", d.open_landmarks)
    add(m, "Import .pid pair...", lambda: d.import_pair(".pid", "Feature points (*.pid)"))
    add(m, "Import MeshLab / Slicer points...", lambda: d.import_pair("points (.pp, .mrk.json)",
                                                                   "Landmark points (*.pp *.mrk.json)"))
    add(m, "Save landmarks...", d.save_landmarks, QtGui.QKeySequence.StandardKey.Save)
    add(m, "Export landmark points (.pp / .mrk.json)...", d.export_points)
    m.addSeparator()
    add(m, "Export map...", d.save_map)
    add(m, "Export textured target (OBJ)...", d.export_obj)
    add(m, "Export target with colours (PLY)...", lambda: d.export_ply("target"))
    add(m, "Export source with colours (PLY)...", lambda: d.export_ply("source"))
    add(m, "Screenshot...", d.screenshot, "Ctrl+Shift+S")
    add(m, "Export iteration frames...", d.export_frames)
    m.addSeparator()
    add(m, "Quit", w.close, QtGui.QKeySequence.StandardKey.Quit)


def _view_menu(w, v, add, acts):
    """Reset view, the panels, View up, the colour modes and textures; returns the panels' toggle."""
    add(v, "Reset view", w.reset_view, "R")
    panels = w.panels.toggleViewAction()
    panels.setText("Panels")
    panels.setShortcut(QtGui.QKeySequence("F9"))
    v.addAction(panels)
    w.addAction(panels)
    acts["Panels"] = panels
    up = v.addMenu("View up")
    group = QtGui.QActionGroup(w)
    for name in ("auto", *AXES):
        act = up.addAction(name)
        act.setCheckable(True)
        act.setChecked(name == "auto")
        group.addAction(act)
        act.triggered.connect(lambda _=False, n=name: w.set_view_up(None if n == "auto" else n))
    v.addSeparator()
    add(v, "Texture view", lambda: w.set_colour_mode("texture"), "T")
    add(v, "Quality view", lambda: w.set_colour_mode("quality"), "Q")
    add(v, "Error view", lambda: w.set_colour_mode("error"), "E")
    add(v, "Checkerboard texture", lambda: w.set_texture("checker"), "C")
    add(v, "UV grid texture", lambda: w.set_texture("uvgrid"), "U")
    add(v, "Vertex colours", lambda: w.set_texture("colours"), "V")
    return panels
