"""File → Import URDF…: choose the chain's base and tip links and the default tolerances.

:class:`URDFImportDialog` offers the links :func:`robotol.core.io.urdf.urdf_links`
finds (base: the root; tip: the only leaf, or the leaf named like a tool frame) and
one ± default per kind of number — length (mm: origin tx/ty/tz and prismatic joints),
origin angle and joint angle (both in the project's angle unit) — as the CLI's
``--length-tol``, ``--angle-tol`` and ``--joint-tol``. The window
(:class:`~robotol.app.gui.project_files.ProjectFilesMixin`) reads the file with
:func:`~robotol.core.io.urdf.import_urdf` and opens the result as a new project.
"""

from __future__ import annotations

from dataclasses import dataclass

from PySide6.QtWidgets import (
    QComboBox,
    QDialog,
    QFormLayout,
    QWidget,
)

from robotol.app.gui.tolerance_defaults import ToleranceDefaultsFields, lay_out_form_dialog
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
        self.base_combo = self._combo("urdf_base", links.links, links.base)
        self.tip_combo = self._combo("urdf_tip", links.tips or links.links, links.tip)
        self.tolerances = ToleranceDefaultsFields(self, "urdf", DEFAULT_TOLERANCES, {
            "length": "± length (origin x y z, prismatic joints):",
            "angle": "± origin angle (roll pitch yaw):",
            "joint": "± revolute joint:"}, angle_unit)
        form = QFormLayout()
        form.addRow("Base link:", self.base_combo)
        form.addRow("Tip link:", self.tip_combo)
        self.tolerances.add_rows(form)
        lay_out_form_dialog(self, form, "Fixed joints fold into the next origin. Zero origin numbers "
                                        "stay exact; a default of 0 sets no tolerance of that kind.")

    # ---- Public API

    def choice(self) -> URDFImportChoice:
        """The links and defaults shown (angles turned into rad)."""
        return URDFImportChoice(self.base_combo.currentText(), self.tip_combo.currentText(),
                                **self.tolerances.values())

    # ---- Private API

    def _combo(self, name: str, items: tuple[str, ...], current: str | None) -> QComboBox:
        combo = QComboBox(self)
        combo.setObjectName(name)
        combo.addItems(list(items))
        if current is not None and current in items:
            combo.setCurrentText(current)
        return combo
