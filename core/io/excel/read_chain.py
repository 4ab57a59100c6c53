"""Reading the Chain robot sheet: robots in chain (URDF) form, one row per joint.

A :class:`~robotol.core.serial.chain.ChainJoint` is a fixed origin ``tx ty tz`` [mm],
``roll pitch yaw`` [the angle unit], then the motion about or along its unit
``axis``. Each row holds the robot, joint number, the joint's name (optional; a sheet
without the column, as older workbooks, reads as unnamed joints), type, the axis, the six origin
numbers, the joint range, each number's lower and upper deviation
(``tx lower`` … ``q upper``) and, when it is not URDF's, the factor ``order``
(seven names separated by spaces). Parameter ids on the result sheets are
``tx3``, ``roll3``, ``q3``. Angles in the table's unit; the reader converts by
each header's unit as on the Robot sheet. The sheet is written by
:func:`robotol.core.io.excel.tables.chain_robot_table`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from robotol.core import limits
from robotol.core.io.excel.laws import CHAIN_LAWS, ReadLaws, read_laws
from robotol.core.io.excel.reader import ReadCell, WorkbookReader, read_tolerance_columns
from robotol.core.io.excel.schema import (
    CHAIN_AXIS,
    CHAIN_ORIGIN,
    CHAIN_ROBOT,
    JOINT_TYPES,
    LAWS,
    PARAMETER_KIND,
    HeaderUnit,
    UnitKind,
)
from robotol.core.serial.chain import CHAIN_PARAMETERS, URDF_ORDER, ChainJoint, checked_joint_name

ORIGIN, AXIS = CHAIN_ORIGIN, CHAIN_AXIS


@dataclass
class ChainRows:
    """The joints of one chain robot read from the sheet (by joint number) and its first row."""

    first_row: int
    joints: dict[int, ChainJoint] = field(default_factory=dict)
    #: The joint variables' laws of the ``laws`` column (robotol.core.io.excel.laws), with their cells.
    laws: ReadLaws = field(default_factory=dict)


def read_chain_robot_sheet(reader: WorkbookReader) -> dict[str, ChainRows]:
    """The optional Chain robot sheet: each chain robot's joints (mm, rad), by robot name."""
    table = reader.table(CHAIN_ROBOT, ["robot", "joint", "tx", "roll"], required_sheet=False)
    if table is None:
        return {}
    kinds: dict[str, UnitKind] = {name: PARAMETER_KIND[name] for name in ORIGIN}
    kinds.update({"qmin": "joint", "qmax": "joint"})
    for parameter in CHAIN_PARAMETERS:
        for side in ("lower", "upper"):
            kinds[f"{parameter} {side}"] = PARAMETER_KIND[parameter]
    units: dict[str, HeaderUnit | None] = {
        label: reader.unit(table, label, kind) for label, kind in kinds.items()}
    reader.raise_if_errors()
    robots: dict[str, ChainRows] = {}
    for r, row in table.rows:
        name = reader.text(table.cell(row, "robot"), "robot name")
        joint_cell = table.cell(row, "joint")
        number = reader.integer(joint_cell, "joint number")
        joint_type = reader.choice(table.cell(row, "type"), "joint type", JOINT_TYPES, "revolute")
        if name is None or number is None:
            continue
        assert joint_cell is not None  # the joint number was read from it
        if not 1 <= number <= limits.MAX_JOINTS:
            reader.error(joint_cell.where,
                         f"joint number must be from 1 to {limits.MAX_JOINTS}, got {number:,}")
            continue

        def value(label: str, kind: str, *, default: float | None = 0.0, row: list[ReadCell] = row,
                  joint_type: str = joint_type) -> float | None:
            cell = table.cell(row, label)
            if cell is None or cell.empty:
                return default
            if kind == "joint":
                kind = "angle" if joint_type == "revolute" else "length"
            factor = reader.factor(units.get(label), kind, cell, table.columns[label].header)
            return reader.number(cell, label, factor=factor)

        origin = {n: value(n, PARAMETER_KIND[n]) for n in ORIGIN}
        axis = [value(label, "none", default=None) for label in AXIS]
        if all(a is None for a in axis):
            axis = [0.0, 0.0, 1.0]  # no axis given: z, as in URDF (a bad cell is reported where it is read)
        qmin, qmax = value("qmin", "joint", default=None), value("qmax", "joint", default=None)
        where = f"{table.sheet}!{r}:{r}"
        tolerances = read_tolerance_columns(reader, table, row, CHAIN_PARAMETERS, name, number, value)
        joint_name = _joint_name(reader, table.cell(row, "name"), name, number)
        laws = read_laws(reader, table.cell(row, LAWS), name, number, CHAIN_LAWS)
        order_cell = table.cell(row, "order")
        order_text = reader.text(order_cell, "order", required=False)
        order = URDF_ORDER if order_text is None else tuple(order_text.replace(",", " ").split())
        if any(v is None for v in (*origin.values(), *axis)) or (qmin is None) != (qmax is None) \
                or joint_name is None:
            if (qmin is None) != (qmax is None):
                reader.error(where, f"robot {name!r} joint {number}: give both qmin and qmax, or neither")
            continue
        try:
            qlim = None if qmin is None or qmax is None else (qmin, qmax)
            joint = ChainJoint(joint_type=joint_type, qlim=qlim,
                               tolerances=tolerances, number=number, axis=tuple(axis),  # type: ignore[arg-type]
                               order=order, name=joint_name, **origin)  # type: ignore[arg-type]
        except ValueError as exc:
            reader.error(where, f"robot {name!r}: {exc}")
            continue
        entry = robots.setdefault(name, ChainRows(r))
        if number in entry.joints:
            reader.error(joint_cell.where, f"robot {name!r} has joint {number} twice")
            continue
        entry.joints[number] = joint
        entry.laws.update(laws)
    reader.raise_if_errors()
    for name, entry in robots.items():
        missing = [k for k in range(1, max(entry.joints, default=0) + 1) if k not in entry.joints]
        if missing:
            reader.error(f"{table.sheet}!A{entry.first_row}",
                         f"robot {name!r} lacks joint(s) {', '.join(map(str, missing))}")
    reader.raise_if_errors()
    return robots


def _joint_name(reader: WorkbookReader, cell: ReadCell | None, robot: str, number: int) -> str | None:
    """The joint's name from the ``name`` cell ("" when empty or absent; None, reported, if refused)."""
    text = reader.text(cell, "joint name", required=False)
    if text is None:
        return None if cell is not None and not cell.empty else ""
    try:
        return checked_joint_name(text, f"robot {robot!r} joint {number}")
    except ValueError as exc:
        assert cell is not None  # the text was read from it
        reader.error(cell.where, str(exc))
        return None
