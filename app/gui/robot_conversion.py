"""Robot → Convert to D-H table… and Convert to chain form: the current robot in the other form.

:class:`RobotConversionMixin` (a base of :class:`~robotol.app.gui.main_window.MainWindow`) replaces
the current study's robot, as one undo step:

* a chain (URDF) robot by its D-H table, :func:`robotol.core.serial.chain_to_dh.convert_chain_to_dh`
  (Hayati's β where consecutive axes are parallel; the status bar names those rows). The
  tolerances do not map one-to-one, so :class:`ConvertToDHDialog` asks for the convention and
  the ± defaults by kind — length (mm), angle and joint (the project's angle unit) —
  prefilled from the robot's typical tolerances (:func:`typical_tolerances`);
* a D-H robot by its chain form, :func:`robotol.core.serial.chain.dh_to_chain` (exact; every
  tolerance kept).

The tool point, joint ranges and survey poses are unchanged either way. Both
conversions are a few small matrix products, so they run in the GUI thread.
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass

from PySide6.QtWidgets import (
    QComboBox,
    QDialog,
    QFormLayout,
    QWidget,
)

from robotol.app.gui.host import WindowHost
from robotol.app.gui.tolerance_defaults import ToleranceDefaultsFields, lay_out_form_dialog
from robotol.core.io.urdf import DEFAULT_TOLERANCES
from robotol.core.model import RobotStudy, SerialRobot
from robotol.core.serial.chain import ChainRobot, dh_to_chain

CONVENTIONS = ("standard", "modified")
#: Status-bar time of a conversion's message (ms).
MESSAGE_MS = 15_000


@dataclass(frozen=True)
class DHConversionChoice:
    """What the dialog chose: the convention and the ± defaults (``length`` mm, ``angle``/``joint`` rad)."""

    convention: str = "standard"
    length: float = DEFAULT_TOLERANCES["length"]
    angle: float = DEFAULT_TOLERANCES["angle"]
    joint: float = DEFAULT_TOLERANCES["joint"]


def typical_tolerances(robot: SerialRobot) -> dict[str, float]:
    """The median ± half-width (upper − lower)/2 of each kind of the robot's tolerances.

    ``length`` (mm): origin tx/ty/tz (D-H d, a) and prismatic q; ``angle`` (rad): origin
    roll/pitch/yaw (D-H θ, α, β); ``joint`` (rad): revolute q. A kind with no tolerance
    takes the URDF import's default (:data:`robotol.core.io.urdf.DEFAULT_TOLERANCES`).
    """
    widths: dict[str, list[float]] = {"length": [], "angle": [], "joint": []}
    for joint in robot.joints:
        for name, tol in joint.tolerances.items():
            if name == "q":
                kind = "joint" if joint.joint_type == "revolute" else "length"
            else:
                kind = "length" if name in joint.length_names else "angle"
            half = (tol.upper - tol.lower) / 2.0
            if half > 0:
                widths[kind].append(half)
    return {kind: statistics.median(values) if values else DEFAULT_TOLERANCES[kind]
            for kind, values in widths.items()}


class ConvertToDHDialog(QDialog):
    """Convention and default tolerances of a chain → D-H conversion (angles in ``angle_unit``)."""

    def __init__(self, robot_name: str, defaults: dict[str, float], angle_unit: str = "deg",
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle(f"Convert {robot_name} to a D-H table")
        self.setObjectName("convert_dh_dialog")
        self.convention_combo = QComboBox(self)
        self.convention_combo.setObjectName("dh_convention")
        self.convention_combo.addItems(list(CONVENTIONS))
        self.tolerances = ToleranceDefaultsFields(self, "dh", defaults, {
            "length": "± length (d, a, prismatic joints):",
            "angle": "± angle (θ, α, β):",
            "joint": "± revolute joint:"}, angle_unit)
        form = QFormLayout()
        form.addRow("Convention:", self.convention_combo)
        self.tolerances.add_rows(form)
        lay_out_form_dialog(self, form, "The chain's tolerances do not map one-to-one onto D-H "
                                        "numbers, so the D-H table gets these defaults on every "
                                        "non-zero number (and on α, β of each row with Hayati's β). "
                                        "The tool point at every pose stays the same. One undo step.")

    # ---- Public API

    def choice(self) -> DHConversionChoice:
        """The convention and defaults shown (angles turned into rad)."""
        return DHConversionChoice(self.convention_combo.currentText(), **self.tolerances.values())


class RobotConversionMixin(WindowHost):
    """See the module docstring; mixed into the main window, whose attributes it uses."""

    def ask_dh_conversion(self, robot: SerialRobot) -> DHConversionChoice | None:
        """The dialog's choice for converting ``robot``, None if cancelled (tests replace this)."""
        dialog = ConvertToDHDialog(robot.name, typical_tolerances(robot), self.angle_unit, self)
        if dialog.exec() != QDialog.DialogCode.Accepted:
            return None
        return dialog.choice()

    def convert_to_dh(self, choice: DHConversionChoice | None = None) -> bool:
        """Robot → Convert to D-H table…: the current chain robot as a D-H robot (one undo step)."""
        from robotol.core.serial.chain_to_dh import ChainToDHError, convert_chain_to_dh

        index, study = self._conversion_study(ChainRobot, "convert the robot to a D-H table")
        if study is None:
            return False
        if choice is None:
            choice = self.ask_dh_conversion(study.robot)
            if choice is None:
                return False
        try:
            conversion = convert_chain_to_dh(study.robot, choice.convention,  # type: ignore[arg-type]
                                             length=choice.length, angle=choice.angle, joint=choice.joint)
        except ChainToDHError as exc:
            self.show_error("Cannot convert to a D-H table", str(exc))
            return False
        name = study.robot.name
        self._replace_robot(index, study, conversion.robot, f"Convert {name} to a D-H table")
        self.statusBar().showMessage(f"Converted {name} to a {choice.convention} D-H table; "
                                     f"{conversion.hayati_text()}", MESSAGE_MS)
        return True

    def convert_to_chain(self) -> bool:
        """Robot → Convert to chain form: the current D-H robot as a chain robot (exact, one undo step)."""
        index, study = self._conversion_study(None, "convert the robot to chain form")
        if study is None:
            return False
        name = study.robot.name
        self._replace_robot(index, study, dh_to_chain(study.robot), f"Convert {name} to chain form")
        self.statusBar().showMessage(f"Converted {name} to chain form (exact; every tolerance kept)",
                                     MESSAGE_MS)
        return True

    def update_conversion_actions(self) -> None:
        """Enable each conversion only for a robot of the form it converts from (and on the sheets)."""
        studies = self.document.project.studies
        robot = studies[min(self.robot_index, len(studies) - 1)].robot if studies else None
        on_sheets = not self.welcome_visible and robot is not None
        chain = isinstance(robot, ChainRobot)
        self.action_convert_dh.setEnabled(on_sheets and chain)
        self.action_convert_chain.setEnabled(on_sheets and not chain)

    # ---- Private API

    def _conversion_study(self, form: type | None, what: str) -> tuple[int, RobotStudy | None]:
        """The current study if its robot is a ``form`` (None: a D-H robot) and no cell is invalid."""
        studies = self.document.project.studies
        if not studies or self.refuse_invalid(what):
            return -1, None
        index = min(self.robot_index, len(studies) - 1)
        study = studies[index]
        is_chain = isinstance(study.robot, ChainRobot)
        if (form is ChainRobot) != is_chain:
            self.show_error("Cannot convert", f"Robot {study.robot.name!r} is already in "
                                              f"{'chain' if is_chain else 'D-H'} form.")
            return -1, None
        return index, study

    def _replace_robot(self, index: int, study: RobotStudy, robot: SerialRobot, text: str) -> None:
        project = self.document.project
        self.document.apply(project.replace_study(index, study.with_robot(robot)), text)
        self.update_conversion_actions()
