"""The workbook's tables: a sheet's columns and rows in display units (° or rad, mm), before any file format.

The Excel writer (:class:`robotol.core.io.excel.writer.WorkbookWriter`) and
the CSV export write these same tables. Every builder takes the angle unit
``unit`` (``"deg"`` or ``"rad"``, the project's ``DisplaySettings.angle_unit``;
default degrees); the table records it so its headers say the same unit. Values
of angle cells are :class:`Converted` (shown in the unit, exact in rad); results
are read only through their ``to_dict()`` forms.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from robotol.core.distributions import parameter_kind
from robotol.core.io.documents import ChecksLike, ResultLike
from robotol.core.io.excel.laws import CHAIN_LAWS, laws_text
from robotol.core.io.excel.schema import (
    AUTOFIX,
    CHAIN_ORIGIN,
    CHAIN_ROBOT,
    CHAIN_TOLERANCES,
    CONVENTIONS,
    DELTA,
    DELTA_COLUMNS,
    FRAME_COLUMNS,
    JOINT_TYPES,
    PARAMETER_KIND,
    PARAMETER_SETTING_COLUMNS,
    POSES,
    REQUIREMENT,
    REQUIREMENT_COLUMNS,
    RESULTS,
    ROBOT,
    SETTING_ROWS,
    SETTINGS,
    SETTINGS_COLUMNS,
    STATISTICS_ROWS,
    WORKBOOK_VERSION,
    Column,
    angle_factor,
    chain_robot_columns,
    pose_columns,
    robot_columns,
)
from robotol.core.model import PARAMETERS, Project, RobotStudy, SerialRobot, is_angular, parse_parameter_id
from robotol.core.serial.chain import URDF_ORDER, ChainRobot
from robotol.core.units import angle_symbol, to_shown

# ---- Tables and display values


@dataclass(frozen=True)
class Converted:
    """A value shown in a display unit with its exact value in RoboTol's unit."""

    shown: float
    exact: float
    factor: float


@dataclass
class Table:
    """A sheet's content: columns and an iterator of rows (values in display units).

    ``note`` goes above the header; ``outside_column`` names the boolean
    column whose true rows are highlighted; ``importable`` tables record the
    exact values of converted cells; ``angle_unit`` is the unit of the angle
    values and headers (``"deg"`` or ``"rad"``).
    """

    name: str
    columns: list[Column]
    rows: Iterable[Sequence[object]]
    note: str = ""
    freeze_columns: int = 1
    outside_column: int | None = None
    validations: dict[int, Sequence[str]] = field(default_factory=dict)
    importable: bool = False
    styled: bool = True
    angle_unit: str = "deg"
    #: Rows the note takes (None: as many as its wrapped lines need); a fixed count is padded.
    note_rows: int | None = None
    #: True: a one-row note is merged across the columns of the first printed page and wraps
    #: there, its row tall enough for every line (the header stays on row 2).
    note_wrapped: bool = False

    @property
    def headers(self) -> list[str]:
        """The header texts, units in :attr:`angle_unit` and mm."""
        return [c.heading(self.angle_unit) for c in self.columns]


def angle(value: float, unit: str = "deg") -> Converted:
    """A radian value shown in ``unit`` (``"deg"`` or ``"rad"``)."""
    return Converted(to_shown(value, True, unit), value, angle_factor(unit))


def joint_value(value: float, joint_type: str, unit: str = "deg") -> Converted | float:
    """A joint-variable value: in ``unit`` for a revolute joint, mm for a prismatic one."""
    return angle(value, unit) if joint_type == "revolute" else value


def parameter_value(robot: SerialRobot | None, pid: str, value: float,
                    unit: str = "deg") -> Converted | float:
    """A value of parameter ``pid`` (nominal or deviation) in its display unit (angles in ``unit``)."""
    try:
        angular = is_angular(robot, pid) if robot is not None else parse_parameter_id(pid)[0] in (
            "theta", "alpha", "beta", "q")
    except (ValueError, IndexError):
        return value
    return angle(value, unit) if angular else value


def parameter_column(pid: str, label: str | None = None, width: float = 13) -> Column:
    """A column holding values of ``pid``: unit kind from its name."""
    try:
        kind = PARAMETER_KIND[parse_parameter_id(pid)[0]]
    except ValueError:
        kind = "none"
    return Column(label or pid, kind, width)


def plain(value: object) -> object:
    """A :class:`Converted` as its shown value; anything else unchanged."""
    return value.shown if isinstance(value, Converted) else value


# ---- Project tables


def settings_table(project: Project, unit: str | None = None) -> Table:
    """The Settings sheet: version, name, notes, check and allocation settings, angle unit.

    A delta-only project shows only the settings a delta robot uses (the serial check's and
    allocation's are left out; import gives them their defaults, as before).

    The angle unit row says ``unit`` (default the project's ``display.angle_unit``).
    """
    values = {
        "version": WORKBOOK_VERSION,
        "name": project.name,
        "notes": project.notes,
        "check.levels": project.check.levels,
        "check.max_combinations": project.check.max_combinations,
        "allocation.link_share": project.allocation.link_share,
        "allocation.cost_exponent": project.allocation.cost_exponent,
        "allocation.encoder_counts": ", ".join(str(n) for n in project.allocation.encoder_counts),
        "allocation.link_grid": project.allocation.link_grid,
        "allocation.iso_grades": project.allocation.iso_grades,
        "allocation.divisions": project.allocation.divisions,
        "display.angle_unit": project.display.angle_unit if unit is None else unit,
    }
    serial_only = not project.studies and project.delta is not None  # a delta-only project
    rows = [[label, values[key], unit] for label, key, unit in SETTING_ROWS
            if not (serial_only and key.startswith(("check.", "allocation.")))]
    stats = project.statistics
    if not stats.is_default:  # issue 28; per-parameter overrides stay in the project file
        shown = {"statistics.link": stats.link.to_text(), "statistics.joint": stats.joint.to_text(),
                 "statistics.target": stats.target}
        rows += [[label, shown[key], unit] for label, key, unit in STATISTICS_ROWS]
    return Table(SETTINGS, SETTINGS_COLUMNS, rows, importable=True, freeze_columns=1,
                 validations={})


def robot_table(project: Project, unit: str = "deg") -> Table:
    """The Robot sheet: one row per joint of every robot (D-H values, range, tolerances; angles in unit).

    With per-parameter laws in the project, a ``laws`` column lists them (:mod:`.laws`).
    """
    with_laws = bool(project.statistics.parameters)
    rows = []
    for study in project.studies:
        robot = study.robot
        if isinstance(robot, ChainRobot):  # on the Chain robot sheet
            continue
        for number, joint in enumerate(robot.joints, start=1):
            row: list[object] = [robot.name, number, joint.joint_type,
                              angle(joint.theta, unit), joint.d, joint.a, angle(joint.alpha, unit),
                              angle(joint.beta, unit)]
            if joint.qlim is None:
                row += [None, None]
            else:
                row += [joint_value(joint.qlim[0], joint.joint_type, unit),
                        joint_value(joint.qlim[1], joint.joint_type, unit)]
            for name in PARAMETERS:
                tol = joint.tolerances.get(name)
                if tol is None:
                    row += [None, None]
                elif PARAMETER_KIND[name] == "length" or (
                        name == "q" and joint.joint_type == "prismatic"):
                    row += [tol.lower, tol.upper]
                else:
                    row += [angle(tol.lower, unit), angle(tol.upper, unit)]
            if with_laws:
                row.append(laws_text(project.statistics, number, PARAMETERS))
            rows.append(row)
    return Table(ROBOT, robot_columns(with_laws), rows, importable=True, freeze_columns=3,
                 validations={2: JOINT_TYPES}, angle_unit=unit)


def chain_robot_table(project: Project, unit: str = "deg") -> Table | None:
    """The Chain robot sheet of the project's chain robots (angles in ``unit``); None without any."""
    with_laws = any(parameter_kind(p) == "joint" for p in project.statistics.parameters)
    rows = []
    for study in project.studies:
        robot = study.robot
        if not isinstance(robot, ChainRobot):
            continue
        for number, joint in enumerate(robot.chain_joints, start=1):
            row: list[object] = [robot.name, number, joint.name or None, joint.joint_type, *joint.axis]
            row += [getattr(joint, n) if PARAMETER_KIND[n] == "length" else angle(getattr(joint, n), unit)
                    for n in CHAIN_ORIGIN]
            row += [None, None] if joint.qlim is None else [
                joint_value(joint.qlim[0], joint.joint_type, unit),
                joint_value(joint.qlim[1], joint.joint_type, unit)]
            for name in CHAIN_TOLERANCES:
                tol = joint.tolerances.get(name)
                angular = PARAMETER_KIND[name] == "angle" or (name == "q" and joint.joint_type == "revolute")
                if tol is None:
                    row += [None, None]
                elif angular:
                    row += [angle(tol.lower, unit), angle(tol.upper, unit)]
                else:
                    row += [tol.lower, tol.upper]
            row.append(None if joint.order == URDF_ORDER else " ".join(joint.order))
            if with_laws:
                row.append(laws_text(project.statistics, number, CHAIN_LAWS))
            rows.append(row)
    if not rows:
        return None
    return Table(CHAIN_ROBOT, chain_robot_columns(with_laws), rows, importable=True, freeze_columns=4,
                 validations={3: JOINT_TYPES}, angle_unit=unit,
                 note="Robots in chain (URDF) form: per joint its name (optional), the origin "
                      "Tx·Ty·Tz·Rz(yaw)·Ry(pitch)·Rx(roll) (or the order given), then the motion "
                      "about or along the unit axis.")


def requirement_table(project: Project, unit: str = "deg") -> Table:
    """The Requirement sheet: convention (none for a chain robot), r, tool point (mm), orientation limit.

    The orientation limit is in ``unit``, empty for a robot without one.
    """
    rows = [[s.robot.name, None if isinstance(s.robot, ChainRobot) else s.robot.convention, s.radius,
             *s.robot.tool, None if s.max_angle is None else angle(s.max_angle, unit)]
            for s in project.studies]
    return Table(REQUIREMENT, REQUIREMENT_COLUMNS, rows, importable=True,
                 validations={1: CONVENTIONS}, angle_unit=unit)


def frames_table(project: Project) -> Table | None:
    """The Frames sheet: each robot's base and flange transforms (mm); None if no robot has one."""
    rows = []
    for study in project.studies:
        for frame in ("base", "flange"):
            matrix = getattr(study.robot, frame)
            if matrix is not None:
                rows.append([study.robot.name, frame, *(v for r in matrix for v in r)])
    if not rows:
        return None
    return Table("Frames", FRAME_COLUMNS, rows, importable=True, freeze_columns=2,
                 validations={1: ("base", "flange")})


def poses_table(project: Project, unit: str = "deg") -> Table:
    """The Poses sheet: each robot's survey poses (``unit`` or mm by joint type)."""
    max_dof = max((s.robot.dof for s in project.studies), default=1)
    rows = []
    for study in project.studies:
        types = [j.joint_type for j in study.robot.joints]
        for k, q in enumerate(study.poses, start=1):
            rows.append([study.robot.name, k,
                         *(joint_value(v, t, unit) for v, t in zip(q, types, strict=True))])
    return Table(POSES, pose_columns(max_dof), rows, importable=True, freeze_columns=2, angle_unit=unit)


def parameter_settings_table(project: Project, unit: str = "deg") -> Table | None:
    """The Parameters sheet: allocation weights and bounds by parameter; None if there are none."""
    settings = project.allocation
    pids = sorted(set(settings.weights) | set(settings.bounds), key=pid_order)
    if not pids:
        return None
    robot = project.studies[0].robot if project.studies else None
    rows = []
    for pid in pids:
        bounds = settings.bounds.get(pid)
        rows.append([
            pid, settings.weights.get(pid),
            None if bounds is None else parameter_value(robot, pid, bounds[0], unit),
            None if bounds is None else parameter_value(robot, pid, bounds[1], unit),
        ])
    return Table("Parameters", PARAMETER_SETTING_COLUMNS, rows, importable=True, angle_unit=unit)


def delta_table(project: Project, unit: str = "deg") -> Table | None:
    """The Delta sheet: the delta robot's document flattened to path/value rows; None without one.

    The motor angle limits are in ``unit``, named in the unit column; the document's own
    ``units.*`` entries (mm, rad: the unit inside RoboTol) are left out, so that no row says
    "rad" beside angles shown in degrees (each row's unit column says what it is).
    """
    if project.delta is None:
        return None
    rows = []
    for key, kind, value in flatten_document(project.delta.to_dict()):
        if key.startswith("units."):
            continue
        # The angle unit, as Read me says (a "number" row's value is always an int or a float).
        if kind == "number" and key.startswith("theta_limits[") and isinstance(value, (int, float)):
            rows.append([key, kind, angle(value, unit), angle_symbol(unit)])
        else:
            top = key.split(".")[0].split("[")[0]
            length = kind == "number" and top in _DELTA_LENGTHS and not key.endswith(".pd")
            rows.append([key, kind, value, "mm" if length else ""])
    return Table(DELTA, DELTA_COLUMNS, rows, importable=True, note="", angle_unit=unit)


#: Top-level keys of the delta document whose numbers are lengths (mm).
_DELTA_LENGTHS = frozenset({"geometry", "features", "poses", "f_max", "t_bounds", "work_region"})


def flatten_document(doc: object, prefix: str = "") -> Iterator[tuple[str, str, object]]:
    """Rows ``(key path, type, value)`` of a JSON document (inverse in the reader).

    Paths join mapping keys with ``.`` and list indices as ``[i]``; empty
    containers and ``null`` get their own type so the document is rebuilt exactly.
    """
    if isinstance(doc, Mapping):
        if not doc:
            yield (prefix, "object", None)
        for key, value in doc.items():
            text = str(key)
            yield from flatten_document(value, f"{prefix}.{text}" if prefix else text)
    elif isinstance(doc, (list, tuple)):
        if not doc:
            yield (prefix, "list", None)
        for k, value in enumerate(doc):
            yield from flatten_document(value, f"{prefix}[{k}]")
    elif doc is None:
        yield (prefix, "null", None)
    elif isinstance(doc, bool):
        yield (prefix, "bool", doc)
    elif isinstance(doc, (int, float, np.integer, np.floating)):
        yield (prefix, "number", doc.item() if isinstance(doc, np.generic) else doc)
    else:
        yield (prefix, "text", str(doc))


# ---- Results tables


def check_documents(check: ChecksLike | None) -> list[Mapping[str, Any]]:
    """``to_dict()`` of one CheckResult, a sequence of them, or documents already."""
    if check is None:
        return []
    items = check if isinstance(check, (list, tuple)) else [check]
    return [item if isinstance(item, Mapping) else item.to_dict() for item in items]


def study_of(project: Project, name: object) -> RobotStudy | None:
    """The study of the robot named ``name``; the first study when ``name`` is None."""
    for study in project.studies:
        if study.robot.name == name:
            return study
    return project.studies[0] if project.studies and name is None else None


def results_table(project: Project, checks: list[Mapping[str, Any]], unit: str = "deg") -> Table | None:
    """Per-pose results of the exact check(s) (angles in ``unit``)."""
    if not checks:
        return None
    max_dof = max(len(p["q"]) for doc in checks for p in doc["poses"]) if checks else 0
    params: list[str] = []
    for doc in checks:
        for pid in doc.get("parameters") or [pid for p in doc["poses"] for pid in p.get("worst", {})]:
            if pid not in params:
                params.append(pid)
    columns = [Column("robot", width=16), Column("pose", width=6)]
    columns += [Column(f"q{i}", "joint", 11, "0.000000") for i in range(1, max_dof + 1)]
    columns += [
        Column("radius r", "length", 10), Column("levels", width=7),
        Column("combinations", width=13, number_format="#,##0"),
        Column("max distance", "length", 14, "0.000000"), Column("outside", width=10),
        Column("outside", "percent", 10, "0.000"), Column("passed", width=8),
        Column("nominal Px", "length", 12, "0.0000"), Column("nominal Py", "length", 12, "0.0000"),
        Column("nominal Pz", "length", 12, "0.0000"),
        Column("worst Px", "length", 12, "0.0000"), Column("worst Py", "length", 12, "0.0000"),
        Column("worst Pz", "length", 12, "0.0000"),
    ]
    columns += [parameter_column(pid, f"worst {pid}") for pid in params]
    # The orientation figures, only when a check ran with an orientation limit.
    oriented = any(doc.get("angle_limit") is not None for doc in checks)
    if oriented:
        columns += [Column("orientation limit", "angle", 17, "0.000000"),
                    Column("max angle", "angle", 14, "0.000000"), Column("outside angle", width=14)]

    def orientation(doc: Mapping[str, Any], pose: Mapping[str, Any]) -> list[object]:
        if not oriented:
            return []
        limit, largest = doc.get("angle_limit"), pose.get("max_angle")
        return [None if limit is None else angle(limit, unit),
                None if largest is None else angle(largest, unit), pose.get("outside_angle")]

    def rows() -> Iterator[list[object]]:
        for doc in checks:
            study = study_of(project, doc.get("robot"))
            robot = study.robot if study else None
            for k, pose in enumerate(doc["poses"], start=1):
                q: list[Converted | float | None] = [
                    parameter_value(robot, f"q{i}", v, unit) for i, v in enumerate(pose["q"], start=1)]
                q += [None] * (max_dof - len(q))
                nominal = list(pose.get("nominal") or [None] * 3)
                worst_point = list(pose.get("worst_point") or [None] * 3)
                worst = pose.get("worst", {})
                yield [doc.get("robot"), k, *q, doc.get("radius"), doc.get("levels"),
                       pose.get("combinations"), pose.get("max_distance"), pose.get("outside"),
                       pose.get("outside_percent"), pose.get("passed"), *nominal, *worst_point,
                       *(parameter_value(robot, pid, worst[pid], unit) if pid in worst else None
                         for pid in params), *orientation(doc, pose)]

    return Table(RESULTS, columns, rows(), freeze_columns=2,
                 outside_column=None, angle_unit=unit)


def tolerance_rows_table(
    name: str, robot: SerialRobot | None, tolerances: Mapping[str, Sequence[float]], note: str,
    extra: Mapping[str, object] | None = None, unit: str = "deg",
) -> Table:
    """A table of tolerances ``{pid: [lower, upper]}`` (angles in ``unit``), then the rows of ``extra``."""
    columns = [Column("parameter", width=12), Column("lower", "joint", 14, "0.000000"),
               Column("upper", "joint", 14, "0.000000"), Column("width", "joint", 14, "0.000000")]

    def rows() -> Iterator[list[object]]:
        for pid, (lower, upper) in tolerances.items():
            yield [pid, parameter_value(robot, pid, lower, unit), parameter_value(robot, pid, upper, unit),
                   parameter_value(robot, pid, upper - lower, unit)]
        if extra:
            yield []
            yield ["key", "value"]
            for key, _, value in flatten_document(extra):
                yield [key, value]

    return Table(name, columns, rows(), note=note, angle_unit=unit)


def autofix_table(project: Project, doc: Mapping[str, Any], unit: str = "deg") -> Table:
    """The auto-fix steps of ``doc`` (``robotol autofix --json``) as a table (angles in ``unit``)."""
    robot = project.studies[0].robot if project.studies else None
    steps = list(doc.get("steps") or [])
    params: list[str] = []
    for step in steps:
        for pid in (step.get("tolerances") or {}):
            if pid not in params:
                params.append(pid)
    columns = [Column("step", width=6), Column("action", width=9), Column("changed", width=18),
               Column("max distance", "length", 14, "0.000000"), Column("outside", width=9),
               Column("passed", width=8)]
    for pid in params:
        columns += [parameter_column(pid, f"{pid} lower"), parameter_column(pid, f"{pid} upper")]

    def rows() -> Iterator[list[object]]:
        for k, step in enumerate(steps):
            tols = step.get("tolerances") or {}
            changed = step.get("changed") or []
            row = [step.get("index", k), step.get("action"),
                   ", ".join(changed) if isinstance(changed, (list, tuple)) else changed,
                   step.get("max_distance"), step.get("outside"), step.get("passed")]
            for pid in params:
                lower, upper = tols.get(pid, (None, None))
                row += [None if lower is None else parameter_value(robot, pid, lower, unit),
                        None if upper is None else parameter_value(robot, pid, upper, unit)]
            yield row
        rest = {k: v for k, v in doc.items() if k not in ("steps", "check")}
        if rest:
            yield []
            yield ["key", "value"]
            for key, _, value in flatten_document(rest):
                yield [key, value]

    return Table(AUTOFIX, columns, rows(), freeze_columns=1,
                 note="Auto-fix steps (serial paper Fig. 2, Eq. 7): each step's tolerances and "
                      "the exact check of that set.", angle_unit=unit)


def document_table(name: str, doc: Mapping[str, object], note: str) -> Table:
    """Any result document as ``key | value`` rows (nested keys joined with '.')."""
    rows = ([key, value] for key, _, value in flatten_document(doc))
    return Table(name, [Column("key", width=48), Column("value", width=28)], rows, note=note)


def pid_order(pid: str) -> tuple[int, int, str]:
    """Sort key of a parameter id: by joint, then by D-H parameter; unknown ids last."""
    try:
        name, index = parse_parameter_id(pid)
        names = PARAMETERS if name in PARAMETERS else CHAIN_TOLERANCES
        return (0, index, f"{names.index(name):02d}")
    except ValueError:
        return (1, 0, pid)


def project_tables(project: Project, unit: str = "deg") -> list[Table]:
    """The importable tables of a project, in sheet order (angles in ``unit``)."""
    tables = [settings_table(project, unit)]
    if project.studies or project.delta is None:  # a delta-only project has no serial sheets
        chains = chain_robot_table(project, unit)
        if chains is None or not all(isinstance(s.robot, ChainRobot) for s in project.studies):
            tables.append(robot_table(project, unit))
        tables += [t for t in (chains, requirement_table(project, unit)) if t is not None]
        tables += [t for t in (frames_table(project),) if t is not None]
        tables.append(poses_table(project, unit))
    tables += [t for t in (parameter_settings_table(project, unit), delta_table(project, unit))
               if t is not None]
    return tables


def result_document(result: ResultLike) -> dict[str, Any]:
    """A result's ``to_dict()`` (or a copy of a document already)."""
    return dict(result) if isinstance(result, Mapping) else result.to_dict()

