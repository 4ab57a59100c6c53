"""The workbook's schema, shared by the writer and the reader: sheet names, columns, units.

Units in headers: ``[°]``/``[rad]`` for angles, ``[mm]``/``[m]`` for lengths,
``[°|mm]`` (or ``[rad|mm]``) for a joint variable (revolute|prismatic), spelled as
:mod:`robotol.core.units` spells them. The writer writes the project's angle unit
(``DisplaySettings.angle_unit``) and mm; the reader takes ``[°]``, ``[deg]`` or
``[rad]`` and ``[mm]`` or ``[m]`` and converts to RoboTol's rad and mm. No openpyxl here.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from robotol.core.errors import RoboTolError
from robotol.core.model import CHAIN_GEOMETRY_PARAMETERS, PARAMETERS, JointType
from robotol.core.units import MILLIMETRE, angle_symbol

#: Rows of one Excel worksheet (Excel 2007 and later).
EXCEL_MAX_ROWS = 1_048_576
#: Workbooks larger than this are refused before they are read, bytes.
DEFAULT_MAX_BYTES = 200 * 1024 * 1024
#: Version of the workbook layout written into the Settings sheet.
WORKBOOK_VERSION = 1

SETTINGS = "Settings"
ROBOT = "Robot"
CHAIN_ROBOT = "Chain robot"
REQUIREMENT = "Requirement"
FRAMES = "Frames"
POSES = "Poses"
PARAMETER_SETTINGS = "Parameters"
DELTA = "Delta"
RESULTS = "Results"
COMBINATIONS = "Combinations"
ALLOCATION = "Allocation"
AUTOFIX = "Autofix"
TRANSFER = "Transfer"
DELTA_DESIGN = "Delta design"
WORKSPACE = "Workspace"
ACCURACY_MAP = "Accuracy map"
SOLVER = "Solver"
EXACT = "_exact"

#: Factor from a unit to RoboTol's unit (rad or mm); ``°`` and ``deg`` both name degrees.
ANGLE_UNITS = {"°": math.pi / 180.0, "deg": math.pi / 180.0, "rad": 1.0}
LENGTH_UNITS = {"mm": 1.0, "m": 1000.0}

UnitKind = Literal["none", "angle", "length", "joint", "percent"]

#: Kind of unit of each D-H parameter name (``q`` depends on the joint type).
PARAMETER_KIND: dict[str, UnitKind] = {
    "theta": "angle", "d": "length", "a": "length", "alpha": "angle", "beta": "angle",
    "q": "joint",
    "tx": "length", "ty": "length", "tz": "length", "roll": "angle", "pitch": "angle", "yaw": "angle",
}


def write_unit(kind: UnitKind, angle_unit: str = "deg") -> str:
    """The unit the writer puts in a header of ``kind``: ``°`` or ``rad``, ``mm``, ``°|mm``, ``%``."""
    if kind == "angle":
        return angle_symbol(angle_unit)
    if kind == "joint":
        return f"{angle_symbol(angle_unit)}|{MILLIMETRE}"
    return {"none": "", "length": MILLIMETRE, "percent": "%"}[kind]


def angle_factor(angle_unit: str) -> float:
    """Radians per shown unit: π/180 for ``"deg"``, 1 for ``"rad"``."""
    return ANGLE_UNITS["rad" if angle_symbol(angle_unit) == "rad" else "deg"]


JOINT_TYPES: tuple[JointType, ...] = ("revolute", "prismatic")
CONVENTIONS = ("standard", "modified")
FRAME_NAMES = ("base", "flange")

#: Characters that make a spreadsheet read text as a formula.
FORMULA_PREFIXES = ("=", "+", "-", "@", "\t", "\r")

#: Solver sheet: labels of its rows in column A (the reader finds rows by them).
SOLVER_PARAMETER_LABEL = "parameter"
SOLVER_UNIT_LABEL = "unit"
SOLVER_VARIABLE_LABEL = "half-width h (variable)"


class WorkbookError(RoboTolError):
    """A workbook that cannot be imported; the message names the file, sheet, cell and problem."""


@dataclass(frozen=True)
class Column:
    """One column of a sheet: the label, the kind of unit, width and display format."""

    label: str
    kind: UnitKind = "none"
    width: float = 12.0
    number_format: str | None = None

    def heading(self, angle_unit: str = "deg") -> str:
        """Header text: the label and its unit in brackets (``"d [mm]"``, ``"alpha [rad]"``)."""
        unit = write_unit(self.kind, angle_unit)
        return f"{self.label} [{unit}]" if unit else self.label

    @property
    def header(self) -> str:
        """:meth:`heading` with angles in degrees (``"alpha [°]"``)."""
        return self.heading("deg")


@dataclass(frozen=True)
class HeaderUnit:
    """The unit a header names, as factors to RoboTol's rad and mm (None where not named)."""

    angle: float | None = None
    length: float | None = None
    percent: bool = False
    text: str = ""


# ---- Column schemas of the sheets read back


#: The robot sheets' column of per-parameter laws of statistical tolerancing (issue 28).
LAWS = "laws"


def robot_columns(laws: bool = False) -> list[Column]:
    """Columns of the Robot sheet, in the order they are written (``laws``: with the laws column)."""
    columns = [
        Column("robot", width=16), Column("joint", width=7), Column("type", width=11),
        Column("theta", "angle", 12, "0.000000"), Column("d", "length", 12, "0.0000"),
        Column("a", "length", 12, "0.0000"), Column("alpha", "angle", 12, "0.000000"),
        Column("beta", "angle", 12, "0.000000"),
        Column("qmin", "joint", 13, "0.000000"), Column("qmax", "joint", 13, "0.000000"),
    ]
    for name in PARAMETERS:
        kind = PARAMETER_KIND[name]
        fmt = "0.000000" if kind != "length" else "0.0000"
        columns += [Column(f"{name} lower", kind, 14, fmt), Column(f"{name} upper", kind, 14, fmt)]
    if laws:  # per-parameter laws (robotol.core.io.excel.laws), written only when some are set
        columns.append(Column(LAWS, width=30))
    return columns


#: A chain joint's origin numbers in the Chain robot sheet's order, and its axis columns.
CHAIN_ORIGIN = CHAIN_GEOMETRY_PARAMETERS
CHAIN_AXIS = ("axis x", "axis y", "axis z")
#: A chain joint's tolerance names (robotol.core.serial.chain.CHAIN_PARAMETERS).
CHAIN_TOLERANCES = (*CHAIN_GEOMETRY_PARAMETERS, "q")


def chain_robot_columns(laws: bool = False) -> list[Column]:
    """Columns of the Chain robot sheet, in the order they are written (``laws``: with the laws column)."""
    columns = [Column("robot", width=16), Column("joint", width=7), Column("name", width=20),
               Column("type", width=11)]
    columns += [Column(label, width=9, number_format="0.0#####") for label in CHAIN_AXIS]
    for name in CHAIN_ORIGIN:
        kind = PARAMETER_KIND[name]
        columns.append(Column(name, kind, 12, "0.0000" if kind == "length" else "0.000000"))
    columns += [Column("qmin", "joint", 13, "0.000000"), Column("qmax", "joint", 13, "0.000000")]
    for name in CHAIN_TOLERANCES:
        kind = PARAMETER_KIND[name]
        fmt = "0.0000" if kind == "length" else "0.000000"
        columns += [Column(f"{name} lower", kind, 14, fmt), Column(f"{name} upper", kind, 14, fmt)]
    columns.append(Column("order", width=34))
    if laws:  # the joint variables' laws (robotol.core.io.excel.laws), written only when some are set
        columns.append(Column(LAWS, width=24))
    return columns


#: The Requirement column of a robot's orientation limit (``RobotStudy.max_angle``).
ORIENTATION_LIMIT = "orientation limit"
REQUIREMENT_COLUMNS = [
    Column("robot", width=16), Column("convention", width=12),
    Column("radius r", "length", 12, "0.0000"),
    Column("tool x", "length", 11, "0.0000"), Column("tool y", "length", 11, "0.0000"),
    Column("tool z", "length", 11, "0.0000"),
    # The orientation limit (RobotStudy.max_angle), empty for none; absent in older workbooks.
    Column(ORIENTATION_LIMIT, "angle", 17, "0.000000"),
]
FRAME_COLUMNS = [Column("robot", width=16), Column("frame", width=8)] + [
    Column(f"m{i}{j}", "length" if j == 4 and i < 4 else "none", 11)
    for i in range(1, 5) for j in range(1, 5)
]
PARAMETER_SETTING_COLUMNS = [
    Column("parameter", width=11), Column("weight c", width=10),
    Column("tightest", "joint", 12), Column("loosest", "joint", 12),
]
SETTINGS_COLUMNS = [Column("setting", width=24), Column("value", width=40), Column("unit", width=8)]
DELTA_COLUMNS = [Column("key", width=40), Column("type", width=8), Column("value", width=24),
                 Column("unit", width=6)]


def pose_columns(max_dof: int) -> list[Column]:
    """Columns of the Poses sheet: robot, pose number and ``q1`` … ``q{max_dof}``."""
    return [Column("robot", width=16), Column("pose", width=6)] + [
        Column(f"q{i}", "joint", 12, "0.000000") for i in range(1, max_dof + 1)
    ]


#: Settings rows: label, attribute path, unit.
SETTING_ROWS: tuple[tuple[str, str, str], ...] = (
    ("workbook version", "version", ""),
    ("project name", "name", ""),
    ("notes", "notes", ""),
    ("check levels", "check.levels", ""),
    ("max combinations", "check.max_combinations", ""),
    ("link share", "allocation.link_share", ""),
    ("cost exponent k", "allocation.cost_exponent", ""),
    ("encoder counts", "allocation.encoder_counts", ""),
    ("link grid", "allocation.link_grid", "mm"),
    ("ISO grades", "allocation.iso_grades", ""),
    ("divisions m", "allocation.divisions", ""),
    ("angle unit", "display.angle_unit", ""),
)
#: Settings rows of statistical tolerancing (issue 28), written only when not the defaults.
STATISTICS_ROWS: tuple[tuple[str, str, str], ...] = (
    ("link law", "statistics.link", ""),
    ("joint law", "statistics.joint", ""),
    ("yield target", "statistics.target", ""),
)


# ---- Headers and units

_HEADER = re.compile(r"^\s*(?P<label>.*?)\s*(?:\[(?P<unit>[^\]]*)\])?\s*$")


def normalise_label(text: str) -> str:
    """Lower-case, single-spaced label for matching headers."""
    return " ".join(text.lower().split())


def split_header(text: str) -> tuple[str, str | None]:
    """``"alpha lower [°]"`` → ``("alpha lower", "°")``; no brackets gives ``None``."""
    match = _HEADER.match(text)
    if match is None:  # pragma: no cover - the pattern matches any string
        return normalise_label(text), None
    unit = match.group("unit")
    return normalise_label(match.group("label")), (unit.strip() if unit is not None else None)


def parse_unit(unit: str | None, kind: UnitKind) -> HeaderUnit:
    """The conversion factors a header unit names, for a column of ``kind``.

    Raises
    ------
    ValueError
        The unit is missing where one is needed, or unknown, or of the wrong kind.
    """
    if kind == "none":
        return HeaderUnit()
    expected = {"angle": "[°] (or [deg]) or [rad]", "length": "[mm] or [m]", "percent": "[%]",
                "joint": "[°|mm] (revolute|prismatic; also deg, rad, m)"}[kind]
    if unit is None or not unit.strip():
        raise ValueError(f"has no unit: expected {expected}")
    if kind == "percent":
        if unit.strip() != "%":
            raise ValueError(f"unit [{unit}] is not a percentage: expected {expected}")
        return HeaderUnit(percent=True, text=unit)
    angle: float | None = None
    length: float | None = None
    for part in unit.split("|"):
        token = part.strip().lower()
        if token in ANGLE_UNITS and angle is None:
            angle = ANGLE_UNITS[token]
        elif token in LENGTH_UNITS and length is None:
            length = LENGTH_UNITS[token]
        else:
            raise ValueError(f"unknown or repeated unit {part.strip()!r} in [{unit}]: expected {expected}")
    if kind == "angle" and (angle is None or length is not None):
        raise ValueError(f"unit [{unit}] is not an angle: expected {expected}")
    if kind == "length" and (length is None or angle is not None):
        raise ValueError(f"unit [{unit}] is not a length: expected {expected}")
    return HeaderUnit(angle=angle, length=length, text=unit)


def safe_sheet_title(text: str, taken: Sequence[str] = ()) -> str:
    r"""A valid, unused Excel sheet title (31 characters, none of ``[]:*?/\``)."""
    cleaned = re.sub(r"[\[\]:*?/\\]", "_", text).strip("'") or "Sheet"
    title = cleaned[:31]
    lowered = {t.lower() for t in taken}
    k = 2
    while title.lower() in lowered:
        suffix = f" ({k})"
        title = cleaned[: 31 - len(suffix)] + suffix
        k += 1
    return title

