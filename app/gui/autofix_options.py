"""Run → Auto-fix options…: narrow only, or narrow then loosen up to a margin of r.

The auto-fix (serial paper Eq. 7, Fig. 2) narrows a failing set until the exact check passes;
by default it then loosens the passing set by a common factor to just inside r. A designer who
wants a reserve (for wear, thermal drift, what the tolerance model leaves out) keeps a share of
r unused, or switches the loosening off. The choice is kept in the application's settings.
"""

from __future__ import annotations

from PySide6.QtWidgets import (
    QCheckBox,
    QDialog,
    QDoubleSpinBox,
    QFormLayout,
    QWidget,
)

from robotol.app.gui.tolerance_defaults import lay_out_form_dialog

#: Largest share of r the loosening may keep in reserve, % (core.auto_fix accepts up to 50 %).
MAX_MARGIN_PERCENT = 50.0


class AutofixOptionsDialog(QDialog):
    """Asks whether the auto-fix loosens after narrowing, and how much of r it keeps in reserve."""

    def __init__(self, loosen: bool, margin_percent: float, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Auto-fix options")
        self.loosen = QCheckBox("Loosen the passing set by a common factor (lower cost)", self)
        self.loosen.setChecked(loosen)
        self.margin = QDoubleSpinBox(self)
        self.margin.setRange(0.0, MAX_MARGIN_PERCENT)
        self.margin.setDecimals(1)
        self.margin.setSingleStep(1.0)
        self.margin.setSuffix(" % of r")
        self.margin.setValue(margin_percent)
        self.margin.setEnabled(loosen)
        self.loosen.toggled.connect(self.margin.setEnabled)
        form = QFormLayout()
        form.addRow(self.loosen)
        form.addRow("Keep in reserve", self.margin)
        lay_out_form_dialog(self, form, "Narrow only: untick the loosening. The narrowing (Eq. 7) "
                                        "always runs until every combination lies inside r.")

    def options(self) -> tuple[bool, float]:
        """``(loosen, margin)`` with the margin as a fraction of r."""
        return self.loosen.isChecked(), self.margin.value() / 100.0
