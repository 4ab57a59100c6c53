"""Reading the robot sheets of a workbook: Robot, Requirement, Frames and Poses.

Values are converted to RoboTol's mm and rad by the unit in each header; every
problem is collected by the :class:`robotol.core.io.excel.reader.WorkbookReader`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from robotol.core import limits
from robotol.core.io.excel.laws import ReadLaws, read_laws
from robotol.core.io.excel.reader import ReadCell, WorkbookReader, read_tolerance_columns, shown
from robotol.core.io.excel.schema import (
    CONVENTIONS,
    FRAMES,
    JOINT_TYPES,
    LAWS,
    ORIENTATION_LIMIT,
    PARAMETER_KIND,
    POSES,
    REQUIREMENT,
    ROBOT,
    HeaderUnit,
    UnitKind,
)
from robotol.core.model import PARAMETERS, DHJoint, SerialRobot


@dataclass
class RobotRows:
    """The joints of one robot read from the Robot sheet (by joint number) and its first row."""

    first_row: int
    joints: dict[int, DHJoint] = field(default_factory=dict)
    #: Per-parameter laws of the ``laws`` column (robotol.core.io.excel.laws), with their cells.
    laws: ReadLaws = field(default_factory=dict)


def read_robot_sheet(reader: WorkbookReader) -> dict[str, RobotRows]:
    """The Robot sheet: each robot's D-H joints, ranges and tolerances (mm, rad), by robot name."""
    table = reader.table(ROBOT, ["robot", "joint", "d", "a", "alpha"])
    assert table is not None
    units: dict[str, HeaderUnit | None] = {}
    kinds: dict[str, UnitKind] = {"theta": "angle", "d": "length", "a": "length", "alpha": "angle",
                                  "beta": "angle", "qmin": "joint", "qmax": "joint"}
    for pname in PARAMETERS:
        for side in ("lower", "upper"):
            kinds[f"{pname} {side}"] = PARAMETER_KIND[pname]
    for label, kind in kinds.items():
        units[label] = reader.unit(table, label, kind)
    reader.raise_if_errors()
    robots: dict[str, RobotRows] = {}
    for r, row in table.rows:
        name = reader.text(table.cell(row, "robot"), "robot name")
        joint_cell = table.cell(row, "joint")
        number = reader.integer(joint_cell, "joint number")
        joint_type = reader.choice(table.cell(row, "type"), "joint type", JOINT_TYPES, "revolute")
        where = f"{table.sheet}!{r}:{r}"
        if name is None or number is None:
            continue
        assert joint_cell is not None  # the joint number was read from it
        if not 1 <= number <= limits.MAX_JOINTS:
            reader.error(joint_cell.where,
                         f"joint number must be from 1 to {limits.MAX_JOINTS}, got {number:,}")
            continue

        def value(label: str, kind: str, *, required: bool = False, default: float | None = 0.0,
                  row: list[ReadCell] = row, joint_type: str = joint_type) -> float | None:
            cell = table.cell(row, label)
            if cell is None or cell.empty:
                if required:
                    reader.number(cell, label, required=True)
                return default
            if kind == "joint":
                kind = "angle" if joint_type == "revolute" else "length"
            factor = reader.factor(units[label], kind, cell, table.columns[label].header)
            return reader.number(cell, label, factor=factor)

        geometry = {
            "theta": value("theta", "angle"), "d": value("d", "length", required=True),
            "a": value("a", "length", required=True), "alpha": value("alpha", "angle", required=True),
            "beta": value("beta", "angle"),
        }
        qmin, qmax = value("qmin", "joint", default=None), value("qmax", "joint", default=None)
        qlim = None
        range_cells = [table.cell(row, label) for label in ("qmin", "qmax")]
        range_given = [c is not None and not c.empty for c in range_cells]
        if qmin is not None and qmax is not None:
            qlim = (qmin, qmax)
            if qmin > qmax:
                low, high = (c for c in range_cells if c is not None)
                reader.error(f"{low.where}:{high.coordinate}",
                             f"robot {name!r} joint {number}: qmin {shown(low.value)} exceeds "
                             f"qmax {shown(high.value)}")
                qlim = None
        elif any(range_given) and not all(range_given):  # a bad cell is reported where it is read
            reader.error(where, f"robot {name!r} joint {number}: give both qmin and qmax, or neither")
        tolerances = read_tolerance_columns(reader, table, row, PARAMETERS, name, number, value)
        laws = read_laws(reader, table.cell(row, LAWS), name, number, PARAMETERS)
        if any(v is None for v in geometry.values()):
            continue
        try:
            joint = DHJoint(joint_type=joint_type, qlim=qlim, tolerances=tolerances, number=number,
                            **geometry)  # type: ignore[arg-type]
        except ValueError as exc:
            reader.error(where, f"robot {name!r}: {exc}")
            continue
        entry = robots.setdefault(name, RobotRows(r))
        if number in entry.joints:
            reader.error(joint_cell.where, f"robot {name!r} has joint {number} twice")
            continue
        entry.joints[number] = joint
        entry.laws.update(laws)
    reader.raise_if_errors()  # a row with an error would also show up as a missing joint
    for name, entry in robots.items():
        missing = [k for k in range(1, max(entry.joints, default=0) + 1) if k not in entry.joints]
        if missing:
            reader.error(f"{table.sheet}!A{entry.first_row}",
                         f"robot {name!r} lacks joint(s) {', '.join(map(str, missing))}")
    reader.raise_if_errors()
    return robots


@dataclass
class RequirementRow:
    """One Requirement row: its row number, convention, radius r [mm] and tool point [mm]."""

    row: int
    convention: str
    radius: float
    tool: tuple[float, float, float]
    #: The radius cell (``Requirement!C2``), for the messages about r.
    radius_where: str = ""
    #: The orientation limit, rad (None: none, an empty cell or no such column).
    max_angle: float | None = None
    #: The orientation limit cell, for the messages about it.
    max_angle_where: str = ""


def read_requirement_sheet(reader: WorkbookReader) -> dict[str, RequirementRow]:
    """The Requirement sheet, by robot name."""
    table = reader.table(REQUIREMENT, ["robot", "radius r"])
    assert table is not None
    labels = ("radius r", "tool x", "tool y", "tool z")
    units = {label: reader.unit(table, label, "length") for label in labels}
    limit_unit = reader.unit(table, ORIENTATION_LIMIT, "angle")
    reader.raise_if_errors()
    out: dict[str, RequirementRow] = {}
    for r, row in table.rows:
        robot_cell = table.cell(row, "robot")
        name = reader.text(robot_cell, "robot name")
        convention = reader.choice(table.cell(row, "convention"), "convention", CONVENTIONS, "standard")
        values: list[float | None] = []
        for label in ("radius r", "tool x", "tool y", "tool z"):
            cell = table.cell(row, label)
            unit = units[label]
            factor = unit.length if unit is not None and unit.length is not None else 1.0
            if label != "radius r" and (cell is None or cell.empty):
                values.append(0.0)
            else:
                values.append(reader.number(cell, label, factor=factor))
        radius, x, y, z = values
        limit_cell = table.cell(row, ORIENTATION_LIMIT)
        max_angle = None
        if limit_cell is not None and not limit_cell.empty:
            max_angle = reader.number(limit_cell, ORIENTATION_LIMIT,
                                      factor=1.0 if limit_unit is None or limit_unit.angle is None
                                      else limit_unit.angle)
            if max_angle is None:
                continue
        if name is None or radius is None or x is None or y is None or z is None:
            continue
        assert robot_cell is not None  # the name was read from it
        if name in out:
            reader.error(robot_cell.where, f"robot {name!r} is listed twice")
            continue
        radius_cell = table.cell(row, "radius r")
        out[name] = RequirementRow(r, convention, radius, (x, y, z),
                                   radius_cell.where if radius_cell is not None else "", max_angle,
                                   limit_cell.where if limit_cell is not None else "")
    reader.raise_if_errors()
    return out


def read_frames_sheet(reader: WorkbookReader) -> dict[tuple[str, str], tuple[tuple[float, ...], ...]]:
    """The optional Frames sheet: 4x4 transforms (mm) by (robot name, ``base`` or ``flange``)."""
    labels = [f"m{i}{j}" for i in range(1, 5) for j in range(1, 5)]
    table = reader.table(FRAMES, ["robot", "frame", *labels], required_sheet=False)
    if table is None:
        return {}
    units = {lab: reader.unit(table, lab, "length" if lab[2] == "4" and lab[1] != "4" else "none")
             for lab in labels}
    reader.raise_if_errors()
    out: dict[tuple[str, str], tuple[tuple[float, ...], ...]] = {}
    for _, row in table.rows:
        name = reader.text(table.cell(row, "robot"), "robot name")
        frame = reader.choice(table.cell(row, "frame"), "frame", ("base", "flange"), "")
        values = []
        for lab in labels:
            unit = units[lab]
            factor = unit.length if unit is not None and unit.length is not None else 1.0
            values.append(reader.number(table.cell(row, lab), lab, factor=factor))
        numbers = [v for v in values if v is not None]
        if name is None or not frame or len(numbers) < len(values):
            continue
        out[(name, frame)] = tuple(tuple(numbers[4 * i: 4 * i + 4]) for i in range(4))
    reader.raise_if_errors()
    return out


def read_poses_sheet(
    reader: WorkbookReader, robots: dict[str, SerialRobot]
) -> dict[str, list[tuple[float, ...]]]:
    """The optional Poses sheet: each robot's survey poses (rad or mm), in pose-number order."""
    table = reader.table(POSES, ["robot"], required_sheet=False)
    if table is None:
        return {}
    q_labels = {}
    for label in table.columns:
        match = re.fullmatch(r"q(\d+)", label)
        if match:
            q_labels[int(match.group(1))] = label
    units = {i: reader.unit(table, label, "joint") for i, label in q_labels.items()}
    reader.raise_if_errors()
    poses: dict[str, list[tuple[int, int, tuple[float, ...]]]] = {}
    for r, row in table.rows:
        robot_cell = table.cell(row, "robot")
        name = reader.text(robot_cell, "robot name")
        if name is None:
            continue
        assert robot_cell is not None  # the name was read from it
        robot = robots.get(name)
        if robot is None:
            reader.error(robot_cell.where,
                         f"pose of robot {name!r}, which the {ROBOT} sheet does not define")
            continue
        order = reader.integer(table.cell(row, "pose"), "pose number", required=False)
        q: list[float | None] = []
        for i in range(1, robot.dof + 1):
            q_label = q_labels.get(i)
            cell = table.cell(row, q_label) if q_label else None
            if q_label is None or cell is None:
                reader.error(f"{table.sheet}!{r}:{r}", f"robot {name!r} has {robot.dof} joints but the "
                                                       f"sheet has no column q{i}")
                break
            kind = "angle" if robot.joints[i - 1].joint_type == "revolute" else "length"
            factor = reader.factor(units[i], kind, cell, table.columns[q_label].header)
            q.append(reader.number(cell, f"q{i}", factor=factor))
        for i, label in q_labels.items():
            cell = table.cell(row, label)
            if i > robot.dof and cell is not None and not cell.empty:
                reader.error(cell.where, f"robot {name!r} has only {robot.dof} joints; q{i} must be empty")
        numbers = [v for v in q if v is not None]
        if len(q) == robot.dof and len(numbers) == len(q):
            poses.setdefault(name, []).append((order if order is not None else r, r, tuple(numbers)))
    reader.raise_if_errors()
    return {name: [q for _, _, q in sorted(items)] for name, items in poses.items()}
