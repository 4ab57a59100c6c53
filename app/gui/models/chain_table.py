"""The chain table sheet: a robot in chain (URDF) form, one row per joint.

Each row is a :class:`~robotol.core.serial.chain.ChainJoint`: the joint's name (a URDF
joint's name, editable, empty for none), the joint type and axis, the
fixed origin (``tx``, ``ty``, ``tz`` in mm; ``roll``, ``pitch``, ``yaw`` in the
project's angle unit), the joint range, then a tolerance column per number — the six
origin numbers and the joint's ``q`` — with the same cells as the D-H table
(:class:`~robotol.app.gui.models.robot_table.DHTableModel`, which this sheet extends):
``0.15``, ``±0.15`` or ``-0.1/0.2``, or lower and upper columns when split. The
read-only "Factors" column says in which order the joint's seven factors multiply
(``URDF`` for ``Tx·Ty·Tz·Rz(yaw)·Ry(pitch)·Rx(roll)`` then the motion).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from robotol.app.gui.models.base import ANGLE, CHOICE, LENGTH, TEXT, Column, format_number, parse_number
from robotol.app.gui.models.robot_table import JOINT_TYPES, DHTableModel, tolerance_columns
from robotol.core.model import CHAIN_GEOMETRY_PARAMETERS, DHJoint, SerialRobot
from robotol.core.serial.chain import CHAIN_PARAMETERS, URDF_ORDER, ChainJoint, ChainRobot

_LENGTHS = frozenset({"tx", "ty", "tz"})
_TIPS = {
    "tx": "Origin translation along x of the parent joint frame",
    "ty": "Origin translation along y of the parent joint frame",
    "tz": "Origin translation along z of the parent joint frame",
    "roll": "Origin rotation about x (URDF rpy: Rz(yaw)·Ry(pitch)·Rx(roll))",
    "pitch": "Origin rotation about y (URDF rpy)",
    "yaw": "Origin rotation about z (URDF rpy)",
}


def _nominal_columns() -> list[Column]:
    columns = [
        Column("name", "Name", TEXT, tip="The joint's name (e.g. the URDF joint's): printable text, "
                                         "at most 100 characters; empty for none"),
        Column("type", "Type", CHOICE, choices=JOINT_TYPES, tip="Joint type: revolute or prismatic"),
        Column("axis", "Axis", TEXT, tip="Joint axis in the joint frame: three numbers x y z "
                                         "(stored as a unit vector)"),
    ]
    for name in CHAIN_GEOMETRY_PARAMETERS:
        kind = LENGTH if name in _LENGTHS else ANGLE
        columns.append(Column(name, name, kind, unit="mm" if kind == LENGTH else "", tip=_TIPS[name]))
    columns += [
        Column("qmin", "q min", "q", tip="Joint range lower limit (degrees/rad, or mm if prismatic)"),
        Column("qmax", "q max", "q", tip="Joint range upper limit (degrees/rad, or mm if prismatic)"),
    ]
    return columns


def axis_text(axis: tuple[float, float, float]) -> str:
    """The axis as a cell shows it: ``"0 0 1"`` (six significant digits each)."""
    return " ".join(format_number(v) for v in axis)


def parse_axis(text: object) -> tuple[float, float, float]:
    """Three numbers separated by spaces, commas or semicolons (``"0 0 1"``, ``"0; 0.6; 0.8"``).

    Raises
    ------
    ValueError
        Not three finite numbers (the text is quoted).
    """
    raw = str(text).strip().strip("()[]")
    parts = raw.replace(";", " ").split() if ";" in raw or " " in raw else raw.split(",")
    parts = [p.strip().rstrip(",") for p in parts if p.strip().rstrip(",")]
    if len(parts) != 3:
        raise ValueError(f"{text!r}: an axis is three numbers x y z")
    x, y, z = (parse_number(p) for p in parts)
    return (x, y, z)


class ChainTableModel(DHTableModel):
    """The chain table (with tolerances) of study ``study_index``, a :class:`ChainRobot`.

    A D-H robot shows no rows here (the Robot tab shows it in the D-H table).
    """

    _GEOMETRY = CHAIN_GEOMETRY_PARAMETERS

    @property
    def sheet_name(self) -> str:
        return "Chain table"

    @classmethod
    def shows(cls, robot: SerialRobot) -> bool:
        """Whether this sheet shows ``robot``: one in chain (URDF) form."""
        return isinstance(robot, ChainRobot)

    # ---- Subclass API

    def _value(self, row: int, column: int) -> object:
        key = self._column_specs[column].key
        if key == "name":
            return getattr(self._obj.robot.joints[row], "name", "")
        if key == "axis":
            return axis_text(self._obj.robot.joints[row].axis)
        if key == "order":
            order = self._obj.robot.joints[row].order
            return "URDF" if order == URDF_ORDER else " · ".join(order)
        return super()._value(row, column)

    def _cell_editable(self, row: int, column: int) -> bool:
        return self._column_specs[column].key != "order"

    def _new_joint(self) -> DHJoint:
        return ChainJoint()

    def _with_other(self, joint: DHJoint, key: str, value: Any) -> DHJoint:
        assert isinstance(joint, ChainJoint)
        if key == "axis":
            return replace(joint, axis=parse_axis(value))
        if key == "name":
            return replace(joint, name=value)
        return super()._with_other(joint, key, value)

    # ---- Private API

    def _build_columns(self) -> list[Column]:
        columns = _nominal_columns()
        for name in CHAIN_PARAMETERS:
            kind = "q" if name == "q" else (LENGTH if name in _LENGTHS else ANGLE)
            columns += tolerance_columns(name, name, kind, self._split)
        columns.append(Column("order", "Factors", TEXT, editable=False,
                              tip="The order the joint's factors multiply in: URDF = "
                                  "Tx·Ty·Tz·Rz(yaw)·Ry(pitch)·Rx(roll), then the joint motion; "
                                  "a joint converted from D-H keeps its row's order"))
        return columns
