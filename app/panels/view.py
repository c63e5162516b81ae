"""The view panel: what the target's colours show, the texture, the truth, cameras, replay, symmetry."""

from __future__ import annotations

from qtpy import QtCore, QtWidgets

from icskm_core.texture import PROJECTIONS

#: the texture choices offered, as the combo box lists them, and the session's names for them
IMAGE_CHOICES = {"vertex colours": "colours", "checkerboard": "checker", "UV grid": "uvgrid", "image file...": None}


class ViewPanel(QtWidgets.QWidget):
    mode_chosen = QtCore.Signal(str)  # texture, quality, error
    texture_chosen = QtCore.Signal(str, str)  # image ("colours", "checker", "uvgrid", or None: ask for a file), uv
    truth_by_order = QtCore.Signal(bool)
    truth_file_requested = QtCore.Signal()
    link_toggled = QtCore.Signal(bool)
    frame_chosen = QtCore.Signal(int)
    symmetry_requested = QtCore.Signal()

    def __init__(self, parent=None):
        super().__init__(parent)
        vf = QtWidgets.QFormLayout(self)
        self.modes = {}
        group = QtWidgets.QButtonGroup(self)
        for mode, text in (("texture", "texture transfer"), ("quality", "quality (local stretch, no truth needed)"),
                           ("error", "error against the truth")):
            b = QtWidgets.QRadioButton(text)
            group.addButton(b)
            b.toggled.connect(lambda on, m=mode: on and self.mode_chosen.emit(m))
            vf.addRow("target colours" if mode == "texture" else "", b)
            self.modes[mode] = b
        self.modes["texture"].setChecked(True)
        self.image = QtWidgets.QComboBox()
        self.image.addItems(list(IMAGE_CHOICES))
        self.uv = QtWidgets.QComboBox()
        self.uv.addItems(list(PROJECTIONS))
        self.uv.setCurrentText("cylinder")
        self.uv.setToolTip("texture coordinates: the source file's own (OBJ vt), a projection from the source "
                           "view's camera, cylindrical around the main axis, or spherical")
        self.image.activated.connect(self._texture)
        self.uv.activated.connect(self._texture)
        vf.addRow("texture", self.image)
        vf.addRow("coordinates", self.uv)
        self.truth_box = QtWidgets.QCheckBox("vertex order is the correspondence")
        self.truth_box.setToolTip("on by default only when both files have the same triangles (a benchmark class)")
        self.truth_box.toggled.connect(self.truth_by_order.emit)
        self.truth_file = QtWidgets.QPushButton("Ground-truth map...")
        self.truth_file.clicked.connect(self.truth_file_requested.emit)
        vf.addRow("truth", self.truth_box)
        vf.addRow("", self.truth_file)
        self.confidence = QtWidgets.QLabel("confidence: no run yet")
        self.confidence.setWordWrap(True)
        vf.addRow(self.confidence)
        self.link_box = QtWidgets.QCheckBox("link cameras")
        self.link_box.setChecked(True)
        self.link_box.toggled.connect(self.link_toggled.emit)
        vf.addRow(self.link_box)
        self.slider = QtWidgets.QSlider(QtCore.Qt.Orientation.Horizontal)
        self.slider.setEnabled(False)
        self.slider.valueChanged.connect(self.frame_chosen.emit)
        self.slider_label = QtWidgets.QLabel("no run yet")
        vf.addRow("replay", self.slider)
        vf.addRow("", self.slider_label)
        self.symmetry_button = QtWidgets.QPushButton("Symmetry of the source")
        self.symmetry_button.clicked.connect(self.symmetry_requested.emit)
        vf.addRow(self.symmetry_button)

    def _texture(self, *_):
        self.texture_chosen.emit(IMAGE_CHOICES[self.image.currentText()] or "", self.uv.currentText())

    def show_session(self, session) -> None:
        """Mirror the session's mode, texture and truth without emitting intents."""
        for w in (*self.modes.values(), self.truth_box, self.image, self.uv):
            w.blockSignals(True)
        mode = session.colour_mode if session.colour_mode in self.modes else "texture"
        self.modes[mode].setChecked(True)
        self.modes["error"].setEnabled(session.ground_truth_known())
        self.truth_box.setChecked(session.truth_by_order)
        name = next((k for k, v in IMAGE_CHOICES.items() if v == session.texture.image), "image file...")
        self.image.setCurrentText(name)
        self.uv.setCurrentText(session.texture.uv)
        for w in (*self.modes.values(), self.truth_box, self.image, self.uv):
            w.blockSignals(False)
        c = session.confidence
        if c is None:
            self.confidence.setText("confidence: no run yet")
        else:
            self.confidence.setText(c.line() + ("" if not c.low else "\nadd landmarks where the quality view is bright"))

    def arm_replay(self, frames) -> None:
        n = len(frames)
        if not n:
            self.slider.setEnabled(False)
            self.slider_label.setText("no run yet")
            return
        self.slider.blockSignals(True)
        self.slider.setRange(0, n - 1)
        self.slider.setValue(n - 1)
        self.slider.blockSignals(False)
        self.slider.setEnabled(True)
        self.slider_label.setText(f"iteration {frames[-1].iteration} of {n}")
