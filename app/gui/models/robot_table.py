"""The D-H table sheet: one row per joint, nominal values then tolerance columns.

Tolerances show as a symmetric ``±`` column per parameter by default (a cell
takes ``0.15``, ``±0.15`` or an asymmetric ``-0.1/0.2``); with
:meth:`DHTableModel.set_split_tolerances` each parameter gets lower and upper
deviation columns instead.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from PySide6.QtCore import QObject

from robotol.app.gui.models.base import (
    ANGLE,
    CHOICE,
    LENGTH,
    Column,
    CoreTableModel,
    format_number,
    parse_number,
)
from robotol.app.gui.project_document import ProjectDocument
from robotol.core.model import PARAMETERS, DHJoint, Project, SerialRobot, Tolerance
from robotol.core.serial.chain import ChainRobot

JOINT_TYPES = ("revolute", "prismatic")
_SYMBOLS = {"theta": "θ", "d": "d", "a": "a", "alpha": "α", "beta": "β", "q": "q"}
_ANGULAR = frozenset({"theta", "alpha", "beta"})


def _nominal_columns() -> list[Column]:
    return [
        Column("type", "Type", CHOICE, choices=JOINT_TYPES, tip="Joint type: revolute or prismatic"),
        Column("theta", "θ", ANGLE, tip="Joint angle offset θ (added to q of a revolute joint)"),
        Column("d", "d", LENGTH, unit="mm", tip="Link offset d along z"),
        Column("a", "a", LENGTH, unit="mm", tip="Link length a along x"),
        Column("alpha", "α", ANGLE, tip="Link twist α about x"),
        Column("beta", "β", ANGLE, tip="Hayati's rotation β about y (nearly parallel axes)"),
        Column("qmin", "q min", "q", tip="Joint range lower limit (degrees/rad, or mm if prismatic)"),
        Column("qmax", "q max", "q", tip="Joint range upper limit (degrees/rad, or mm if prismatic)"),
    ]


class DHTableModel(CoreTableModel):
    """The robot's D-H table with tolerances, for study ``study_index`` of the project.

    A robot in chain (URDF) form shows no rows here: the Robot tab shows it in
    :class:`~robotol.app.gui.models.chain_table.ChainTableModel` instead.
    """

    resizable = True
    #: The nominal numbers of a row, by column key (a subclass shows others).
    _GEOMETRY: tuple[str, ...] = ("theta", "d", "a", "alpha", "beta")

    def __init__(self, document: ProjectDocument, study_index: int = 0,
                 parent: QObject | None = None) -> None:
        self._study_index = study_index
        self._split = False
        self._column_specs = self._build_columns()
        super().__init__(document, parent)

    # ---- Public API

    @property
    def sheet_name(self) -> str:
        return "D-H table"

    @property
    def study_index(self) -> int:
        return self._study_index

    def set_study_index(self, index: int) -> None:
        """Show another robot of the project (a family member)."""
        self._study_index = index
        self._pending.clear()
        self._refresh(force_reset=True)

    @property
    def split_tolerances(self) -> bool:
        return self._split

    def set_split_tolerances(self, split: bool) -> None:
        """Lower/upper columns per parameter (True) or one symmetric ± column (False)."""
        if split != self._split:
            self._split = split
            self._column_specs = self._build_columns()
            self._pending.clear()
            self._refresh(force_reset=True)

    @property
    def robot(self) -> SerialRobot:
        return self._obj.robot

    @classmethod
    def shows(cls, robot: SerialRobot) -> bool:
        """Whether this sheet shows ``robot`` (a D-H robot; not one in chain form)."""
        return not isinstance(robot, ChainRobot)

    # ---- Subclass API

    def _load(self, project: Project) -> None:
        self._study_index = min(self._study_index, max(0, len(project.studies) - 1))
        self._obj = project.studies[self._study_index] if project.studies else None

    def _columns(self) -> list[Column]:
        return self._column_specs

    def _row_count(self) -> int:
        return 0 if self._obj is None or not self.shows(self._obj.robot) else self._obj.robot.dof

    def _row_count_of(self, project: Project) -> int:
        if not project.studies:
            return 0
        robot = project.studies[self._study_index].robot
        return robot.dof if self.shows(robot) else 0

    def _row_title(self, row: int) -> str:
        return f"joint {row + 1}"

    def _cell_kind(self, row: int, column: int) -> str:
        kind = self._column_specs[column].kind
        if kind == "q":
            joints = self._obj.robot.joints if self._obj is not None else ()
            return self._q_kind(joints[row] if row < len(joints) else None)
        return kind

    def _header_text(self, column: int) -> str:
        spec = self._column_specs[column]
        if spec.kind == "q":
            return f"{spec.title} [{self._angle_unit_text()}|mm]"
        return super()._header_text(column)

    def _value(self, row: int, column: int) -> object:
        joint = self._obj.robot.joints[row]
        key = self._column_specs[column].key
        if key == "type":
            return joint.joint_type
        if key in self._GEOMETRY:
            return float(getattr(joint, key))
        if key in ("qmin", "qmax"):
            return joint.qrange[0 if key == "qmin" else 1]
        name, side = key.split(":")
        tol = joint.tolerance(name)
        if side == "lower":
            return tol.lower
        if side == "upper":
            return tol.upper
        return tol  # the ± column holds the Tolerance itself

    def _shown_value(self, row: int, column: int) -> object:
        value = self._value(row, column)
        if isinstance(value, Tolerance):
            if value.lower == -value.upper:
                return self._to_shown(row, column, value.upper)
            return (f"{full(self._to_shown(row, column, value.lower))}/"
                    f"{full(self._to_shown(row, column, value.upper))}")
        if isinstance(value, float):
            return self._to_shown(row, column, value)
        return value

    def _display(self, row: int, column: int) -> str:
        value = self._value(row, column)
        if isinstance(value, Tolerance):
            lower, upper = (self._to_shown(row, column, v) for v in (value.lower, value.upper))
            if value.is_zero:
                return ""
            if value.lower == -value.upper:
                return f"±{format_number(upper)}"
            return f"{format_number(lower, 5)} / {format_number(upper, 5)}"
        return super()._display(row, column)

    def _parse(self, row: int, column: int, value: object) -> object:
        key = self._column_specs[column].key
        if key.endswith(":pm"):
            return self._parse_tolerance(row, column, value)
        if key.endswith((":lower", ":upper")) and isinstance(value, str) and not value.strip():
            return 0.0  # an emptied deviation is no deviation on that side (Delete, like Excel)
        return super()._parse(row, column, value)

    def _with_value(self, project: Project, row: int, column: int, value: Any) -> Project:
        study = project.studies[self._study_index]
        robot = study.robot
        joint = robot.joints[row]
        key = self._column_specs[column].key
        if key == "type":
            joint = replace(joint, joint_type=value)
        elif key in self._GEOMETRY:
            joint = replace(joint, **{key: value})
        elif key in ("qmin", "qmax"):
            lo, hi = joint.qlim if joint.qlim is not None else joint.qrange
            lo, hi = (value, hi) if key == "qmin" else (lo, value)
            if lo > hi:
                unit = self._angle_unit_text() if self._cell_kind(row, column) == ANGLE else "mm"
                shown = (format_number(self._to_shown(row, column, v)) for v in (lo, hi))
                raise ValueError("q min {} {u} exceeds q max {} {u}".format(*shown, u=unit))
            joint = replace(joint, qlim=(lo, hi))
        elif ":" not in key:
            joint = self._with_other(joint, key, value)
        else:
            name, side = key.split(":")
            old = joint.tolerance(name)
            if side == "pm":
                tol = value
            elif side == "lower":
                tol = Tolerance(value, old.upper)
            else:
                tol = Tolerance(old.lower, value)
            tolerances = {k: v for k, v in joint.tolerances.items() if k != name}
            if not tol.is_zero:
                tolerances[name] = tol
            joint = replace(joint, tolerances=tolerances)
        joints = list(robot.joints)
        joints[row] = joint
        return project.replace_study(self._study_index,
                                     study.with_robot(replace(robot, joints=tuple(joints))))

    def _insert_rows(self, project: Project, row: int, count: int) -> Project:
        study = project.studies[self._study_index]
        robot = study.robot
        if not self.shows(robot):
            raise ValueError(f"robot {robot.name!r} is not shown in the {self.sheet_name}")
        joints = list(robot.joints)
        joints[row:row] = [self._new_joint() for _ in range(count)]
        poses = tuple(q[:row] + (0.0,) * count + q[row:] for q in study.poses)
        return project.replace_study(self._study_index,
                                     replace(study, robot=replace(robot, joints=tuple(joints)), poses=poses))

    def _remove_rows(self, project: Project, row: int, count: int) -> Project:
        study = project.studies[self._study_index]
        robot = study.robot
        if count >= robot.dof:
            raise ValueError("a robot needs at least one joint")
        joints = robot.joints[:row] + robot.joints[row + count:]
        poses = tuple(q[:row] + q[row + count:] for q in study.poses)
        return project.replace_study(self._study_index,
                                     replace(study, robot=replace(robot, joints=tuple(joints)), poses=poses))

    # ---- Hooks of a sheet of another row form (robotol.app.gui.models.chain_table)

    def _new_joint(self) -> DHJoint:
        """The joint an inserted row holds."""
        return DHJoint()

    def _with_other(self, joint: DHJoint, key: str, value: object) -> DHJoint:
        """``joint`` with the nominal cell ``key`` (not a tolerance, range or ``_GEOMETRY``) set."""
        raise ValueError(f"{key} cannot be edited")

    # ---- Private API

    def _build_columns(self) -> list[Column]:
        columns = _nominal_columns()
        for name in PARAMETERS:
            kind = ANGLE if name in _ANGULAR else (LENGTH if name in ("d", "a") else "q")
            columns += tolerance_columns(name, _SYMBOLS[name], kind, self._split)
        return columns

    @staticmethod
    def _q_kind(joint: DHJoint | None) -> str:
        return LENGTH if joint is not None and joint.joint_type == "prismatic" else ANGLE

    def _to_shown(self, row: int, column: int, value: float) -> float:
        return self._angle_to_shown(value) if self._cell_kind(row, column) == ANGLE else value

    def _from_shown(self, row: int, column: int, value: float) -> float:
        return self._angle_from_shown(value) if self._cell_kind(row, column) == ANGLE else value

    def _parse_tolerance(self, row: int, column: int, value: object) -> Tolerance:
        if isinstance(value, int | float):
            return self._half_width(row, column, float(value))
        text = str(value).strip().replace("\u00b1", "").replace("+/-", "")
        if not text:
            return Tolerance()
        if "/" in text:
            lower_text, upper_text = text.split("/", 1)
            lower = self._from_shown(row, column, parse_number(lower_text))
            upper = self._from_shown(row, column, parse_number(upper_text))
            return Tolerance(lower, upper)
        return self._half_width(row, column, parse_number(text))

    def _half_width(self, row: int, column: int, shown: float) -> Tolerance:
        """``±|shown|``; a negative half-width is taken as its magnitude, and the status bar says so."""
        if shown < 0:
            self.sig_edit_rejected.emit(
                f"{self.cell_name(row, column)}: {format_number(shown)} taken as "
                f"±{format_number(-shown)} (a ± tolerance is a half-width; type lower/upper, "
                "e.g. -0.1/0.2, for an asymmetric one)")
        return Tolerance.symmetric(self._from_shown(row, column, abs(shown)))


def tolerance_columns(name: str, symbol: str, kind: str, split: bool) -> list[Column]:
    """The tolerance column(s) of parameter ``name``: one ``±`` column, or lower and upper (``split``).

    ``kind`` is LENGTH (mm), ANGLE or ``"q"`` (angle or mm by the joint's type).
    """
    unit = "mm" if kind == LENGTH else ""
    if split:
        return [Column(f"{name}:lower", f"{symbol} lower", kind, unit=unit,
                       tip=f"Lower deviation of {symbol} (≤ upper)"),
                Column(f"{name}:upper", f"{symbol} upper", kind, unit=unit,
                       tip=f"Upper deviation of {symbol}")]
    return [Column(f"{name}:pm", f"±{symbol}", kind, unit=unit,
                   tip=f"Tolerance of {symbol}: a half-width (0.15 = ±0.15) "
                       "or lower/upper deviations (-0.1/0.2)")]


def full(value: float) -> str:
    """Exact text of a float for an editor (``repr``, without a needless ``.0``)."""
    return str(int(value)) if float(value).is_integer() and abs(value) < 1e15 else repr(float(value))
