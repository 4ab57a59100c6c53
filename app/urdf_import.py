"""File → Import URDF…: choose the chain's base and tip links and the default tolerances.

:class:`URDFImportDialog` offers the links :func:`robotol.core.io.urdf.urdf_links`
finds (base: the root; tip: the only leaf, or the leaf named like a tool frame) and
one ± default per kind of number — length (mm: origin tx/ty/tz and prismatic joints),
origin angle and joint angle (both in the project's angle unit) — as the CLI's
``--length-tol``, ``--angle-tol`` and ``--joint-tol``. The window
(:class:`~robotol.app.project_files.ProjectFilesMixin`) reads the file with
:func:`~robotol.core.io.urdf.import_urdf` and opens the result as a new project.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from PySide6.QtWidgets import (
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFormLayout,
    QLabel,
    QVBoxLayout,
    QWidget,
)

from robotol.core.io.urdf import DEFAULT_TOLERANCES, URDFLinks

URDF_FILTER = "URDF robot descriptions (*.urdf);;All files (*)"


@dataclass(frozen=True)
class URDFImportChoice:
    """What the dialog chose: the links and the ± defaults (``length`` mm, ``angle``/``joint`` rad)."""

    base: str
    tip: str
    length: float = DEFAULT_TOLERANCES["length"]
    angle: float = DEFAULT_TOLERANCES["angle"]
    joint: float = DEFAULT_TOLERANCES["joint"]

    @property
    def defaults(self) -> dict[str, float]:
        """The defaults as :func:`~robotol.core.io.urdf.import_urdf` takes them."""
        return {"length": self.length, "angle": self.angle, "joint": self.joint}


class URDFImportDialog(QDialog):
    """Base and tip link and the default tolerances of a URDF import (angles in ``angle_unit``)."""

    def __init__(self, file_name: str, links: URDFLinks, angle_unit: str = "deg",
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle(f"Import {file_name}")
        self.setObjectName("urdf_import_dialog")
        self._deg = angle_unit == "deg"
        unit = "°" if self._deg else "rad"
        self.base_combo = self._combo("urdf_base", links.links, links.base)
        self.tip_combo = self._combo("urdf_tip", links.tips or links.links, links.tip)
        self.length_box = self._spin("urdf_length_tol", DEFAULT_TOLERANCES["length"], "mm", 4)
        self.angle_box = self._spin("urdf_angle_tol", self._shown(DEFAULT_TOLERANCES["angle"]), unit, 6)
        self.joint_box = self._spin("urdf_joint_tol", self._shown(DEFAULT_TOLERANCES["joint"]), unit, 6)
        self._initial = {"length": self.length_box.value(), "angle": self.angle_box.value(),
                         "joint": self.joint_box.value()}
        form = QFormLayout()
        form.addRow("Base link:", self.base_combo)
        form.addRow("Tip link:", self.tip_combo)
        form.addRow("± length (origin x y z, prismatic joints):", self.length_box)
        form.addRow("± origin angle (roll pitch yaw):", self.angle_box)
        form.addRow("± revolute joint:", self.joint_box)
        note = QLabel("Fixed joints fold into the next origin. Zero origin numbers stay exact; "
                      "a default of 0 sets no tolerance of that kind.", self)
        note.setWordWrap(True)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok
                                   | QDialogButtonBox.StandardButton.Cancel, self)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        layout.addLayout(form)
        layout.addWidget(note)
        layout.addWidget(buttons)

    # ---- Public API

    def choice(self) -> URDFImportChoice:
        """The links and defaults shown (angles turned into rad)."""
        return URDFImportChoice(
            self.base_combo.currentText(), self.tip_combo.currentText(),
            self._value(self.length_box, "length", float), self._value(self.angle_box, "angle", self._rad),
            self._value(self.joint_box, "joint", self._rad))

    # ---- Private API

    def _combo(self, name: str, items: tuple[str, ...], current: str | None) -> QComboBox:
        combo = QComboBox(self)
        combo.setObjectName(name)
        combo.addItems(list(items))
        if current is not None and current in items:
            combo.setCurrentText(current)
        return combo

    def _spin(self, name: str, value: float, unit: str, decimals: int) -> QDoubleSpinBox:
        box = QDoubleSpinBox(self)
        box.setObjectName(name)
        box.setDecimals(decimals)
        box.setRange(0.0, 1e6)
        box.setSingleStep(10.0 ** -(decimals - 1))
        box.setSuffix(f" {unit}")
        box.setValue(value)
        return box

    def _value(self, box: QDoubleSpinBox, kind: str, to_core: Callable[[float], float]) -> float:
        """The box's value in core units; the exact default while the box still shows it (rounded)."""
        if box.value() == self._initial[kind]:
            return DEFAULT_TOLERANCES[kind]
        return to_core(box.value())

    def _shown(self, rad: float) -> float:
        return math.degrees(rad) if self._deg else rad

    def _rad(self, shown: float) -> float:
        return math.radians(shown) if self._deg else shown
