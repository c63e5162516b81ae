"""The run panel: the preset, the parameters, Run / Cancel, progress and the energy curve."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from qtpy import QtCore, QtWidgets

from icskm_core.icskm import Options
from icskm_core.kernels import parse_kernel
from icskm_core.presets import PRESET_NOTES, PRESETS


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


class RunPanel(QtWidgets.QWidget):
    run_requested = QtCore.Signal()
    cancel_requested = QtCore.Signal()
    preset_chosen = QtCore.Signal(str)

    def __init__(self, parent=None):
        super().__init__(parent)
        form = QtWidgets.QFormLayout(self)
        self.preset = QtWidgets.QComboBox()
        for i, (name, note) in enumerate(PRESET_NOTES.items()):
            self.preset.addItem(name)
            self.preset.setItemData(i, note, QtCore.Qt.ItemDataRole.ToolTipRole)
        self.preset.setToolTip("; ".join(f"{n}: {t}" for n, t in PRESET_NOTES.items()))
        self.preset.currentTextChanged.connect(self.preset_chosen.emit)
        form.addRow("preset", self.preset)
        self.k = QtWidgets.QSpinBox(minimum=2, maximum=500)
        self.iters = QtWidgets.QSpinBox(minimum=1, maximum=1000)
        self.samples = QtWidgets.QSpinBox(minimum=3, maximum=100_000)
        self.beta = QtWidgets.QDoubleSpinBox(minimum=0.0, maximum=1e4, decimals=4, singleStep=0.1)
        self.kernel = QtWidgets.QLineEdit()
        self.method = QtWidgets.QComboBox()
        self.method.addItems(["icskm", "icp"])
        self.orient = QtWidgets.QCheckBox("drop flipped triangles")
        self.seed = QtWidgets.QSpinBox(minimum=0, maximum=2**31 - 1)
        self.restarts = QtWidgets.QSpinBox(minimum=1, maximum=20)
        self.restarts.setToolTip("runs of the iterations with seeds seed, seed + 1, ...; the smoothest map is kept")
        self.polish = QtWidgets.QSpinBox(minimum=0, maximum=50)
        self.polish.setToolTip("iterations of the bijective refinement after the last ICSKM iteration (0: none)")
        self.zoomout = QtWidgets.QCheckBox("ZoomOut candidate (slower)")
        self.zoomout.setToolTip("after an automatic start, or a run from the map shown with landmarks, ZoomOut from the "
                                "map kept is a candidate beside it (2 to 3 times the time; a start from landmarks alone "
                                "always has it): the loop of adding landmarks reaches 95 % within 0.05 on more TOSCA pairs "
                                "with fewer landmarks, with more falls on the way (BENCHMARKS.md)")
        for label, w in (("k", self.k), ("iterations", self.iters), ("samples", self.samples), ("beta", self.beta),
                         ("kernel", self.kernel), ("method", self.method), ("orientation", self.orient), ("seed", self.seed),
                         ("restarts", self.restarts), ("polish", self.polish), ("second reading", self.zoomout)):
            form.addRow(label, w)
        h = QtWidgets.QHBoxLayout()
        self.run_button = QtWidgets.QPushButton("Run ICSKM")
        self.cancel_button = QtWidgets.QPushButton("Cancel")
        self.cancel_button.setEnabled(False)
        self.run_button.clicked.connect(self.run_requested.emit)
        self.cancel_button.clicked.connect(self.cancel_requested.emit)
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
        self._base = PRESETS["paper"]

    def show_options(self, o: Options, preset: str | None = None) -> None:
        """Fill the fields from ``o``; what the panel does not show (sampling, search) stays from ``o``."""
        if preset is not None and self.preset.currentText() != preset:
            self.preset.blockSignals(True)
            self.preset.setCurrentText(preset)
            self.preset.blockSignals(False)
        self.k.setValue(o.k)
        self.iters.setValue(o.iters)
        self.samples.setValue(o.samples)
        self.beta.setValue(o.beta)
        self.kernel.setText(str(o.kernel))
        self.method.setCurrentText(o.method)
        self.orient.setChecked(o.orientation_filter)
        self.seed.setValue(o.seed)
        self.restarts.setValue(o.restarts)
        self.polish.setValue(o.polish)
        self.zoomout.setChecked(o.auto_zoomout or o.warm_zoomout)
        self._base = o

    def options(self) -> Options:
        """The options the fields say (ValueError for a bad field)."""
        return replace(self._base.with_k(self.k.value()), iters=self.iters.value(), samples=self.samples.value(),
                       beta=self.beta.value(), kernel=parse_kernel(self.kernel.text()), method=self.method.currentText(),
                       orientation_filter=self.orient.isChecked(), seed=self.seed.value(),
                       restarts=self.restarts.value(), polish=self.polish.value(),
                       auto_zoomout=self.zoomout.isChecked(), warm_zoomout=self.zoomout.isChecked())

    def set_busy(self, busy: bool) -> None:
        self.run_button.setEnabled(not busy)
        self.cancel_button.setEnabled(busy)
