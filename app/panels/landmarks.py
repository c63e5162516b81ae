"""The landmark table and its buttons."""

from __future__ import annotations

from qtpy import QtCore, QtGui, QtWidgets

BUTTONS = ("Delete", "Clear", "Undo", "Redo", "Load...", "Save...", "Mirror", "Re-pick")


class LandmarkPanel(QtWidgets.QWidget):
    """One row per landmark pair (suspect pairs in red, with the reason as a tooltip)."""

    renamed = QtCore.Signal(int, str)
    pressed = QtCore.Signal(str)  # a button's text
    repick_toggled = QtCore.Signal(bool)

    def __init__(self, parent=None):
        super().__init__(parent)
        v = QtWidgets.QVBoxLayout(self)
        self.table = QtWidgets.QTableWidget(0, 4)
        self.table.setHorizontalHeaderLabels(["#", "source", "target", "name"])
        self.table.horizontalHeader().setStretchLastSection(True)
        self.table.setSelectionBehavior(QtWidgets.QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.itemChanged.connect(self._edited)
        v.addWidget(self.table)
        grid = QtWidgets.QGridLayout()
        self.buttons = {}
        for i, text in enumerate(BUTTONS):
            b = QtWidgets.QPushButton(text)
            if text == "Re-pick":
                b.setCheckable(True)
                b.toggled.connect(self.repick_toggled.emit)
            else:
                b.clicked.connect(lambda _=False, t=text: self.pressed.emit(t))
            grid.addWidget(b, i // 4, i % 4)
            self.buttons[text] = b
        self.buttons["Mirror"].setToolTip("place the symmetric partner of the selected source landmark (needs Symmetry)")
        self.buttons["Re-pick"].setToolTip("the next right-click moves the selected landmark on that side")
        v.addLayout(grid)
        self._filling = False

    def selected_row(self) -> int | None:
        rows = sorted({i.row() for i in self.table.selectedIndexes()})
        return rows[0] if rows else None

    def _edited(self, item):
        if item.column() == 3 and not self._filling:
            self.renamed.emit(item.row(), item.text())

    def show_session(self, session) -> None:
        lm = session.landmarks
        n = max(len(lm.source), len(lm.target))
        suspect = session.suspect_landmarks()
        self._filling = True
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
        self._filling = False
        b = self.buttons["Re-pick"]
        if b.isChecked() != session.repick:
            b.blockSignals(True)
            b.setChecked(session.repick)
            b.blockSignals(False)
