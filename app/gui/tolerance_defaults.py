"""The ± default tolerances by kind that the URDF import and the chain → D-H conversion ask for.

:class:`ToleranceDefaultsFields` is three spin boxes — length (mm), angle and revolute
joint (both in the project's angle unit) — that give their values back in core units
(mm, rad). While a box still shows its prefilled value, the exact prefilled number comes
back rather than its rounded display. :func:`lay_out_form_dialog` is the dialog shape
they share with the auto-fix options: a form, a note under it, OK and Cancel.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from PySide6.QtWidgets import (
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFormLayout,
    QLabel,
    QVBoxLayout,
)

from robotol.core.units import angle_symbol

#: The kinds, in the order the boxes are shown.
KINDS = ("length", "angle", "joint")


class ToleranceDefaultsFields:
    """Spin boxes for the ± defaults of ``KINDS``, named ``{prefix}_{kind}_tol`` (tests find them so).

    ``defaults`` holds mm for ``length`` and rad for ``angle`` and ``joint``; ``labels`` the
    form's label of each kind.
    """

    def __init__(self, dialog: QDialog, prefix: str, defaults: Mapping[str, float],
                 labels: dict[str, str], angle_unit: str = "deg") -> None:
        self._deg = angle_unit == "deg"
        self._defaults = dict(defaults)
        self._labels = dict(labels)
        unit = angle_symbol(angle_unit)
        self.boxes = {
            "length": _spin(dialog, f"{prefix}_length_tol", defaults["length"], "mm", 4),
            "angle": _spin(dialog, f"{prefix}_angle_tol", self._shown(defaults["angle"]), unit, 6),
            "joint": _spin(dialog, f"{prefix}_joint_tol", self._shown(defaults["joint"]), unit, 6),
        }
        self._initial = {kind: box.value() for kind, box in self.boxes.items()}

    def add_rows(self, form: QFormLayout) -> None:
        """Add one labelled row per kind to ``form``."""
        for kind in KINDS:
            form.addRow(self._labels[kind], self.boxes[kind])

    def values(self) -> dict[str, float]:
        """The boxes' values in core units (mm, rad); the exact default while a box still shows it."""
        out = {}
        for kind, box in self.boxes.items():
            if box.value() == self._initial[kind]:
                out[kind] = self._defaults[kind]
            elif kind == "length":
                out[kind] = box.value()
            else:
                out[kind] = math.radians(box.value()) if self._deg else box.value()
        return out

    def _shown(self, rad: float) -> float:
        return math.degrees(rad) if self._deg else rad


def lay_out_form_dialog(dialog: QDialog, form: QFormLayout, note: str) -> None:
    """Give ``dialog`` its layout: ``form``, a wrapped ``note``, then OK and Cancel."""
    label = QLabel(note, dialog)
    label.setWordWrap(True)
    buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok
                               | QDialogButtonBox.StandardButton.Cancel, dialog)
    buttons.accepted.connect(dialog.accept)
    buttons.rejected.connect(dialog.reject)
    layout = QVBoxLayout(dialog)
    layout.addLayout(form)
    layout.addWidget(label)
    layout.addWidget(buttons)


def _spin(dialog: QDialog, name: str, value: float, unit: str, decimals: int) -> QDoubleSpinBox:
    box = QDoubleSpinBox(dialog)
    box.setObjectName(name)
    box.setDecimals(decimals)
    box.setRange(0.0, 1e6)
    box.setSingleStep(10.0 ** -(decimals - 1))
    box.setSuffix(f" {unit}")
    box.setValue(value)
    return box
