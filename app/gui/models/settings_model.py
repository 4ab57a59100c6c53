"""The requirement and settings sheet: one row per setting (Setting | Value | Unit).

The requirement is the permitted sphere radius r of the selected robot; the
rest are the project's check settings (levels, budget) and allocation
settings (serial paper §III.II: link share of r, cost exponent, the auto-fix
divisions m of Eq. 7, encoder counts, link grid, ISO grades).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

from PySide6.QtCore import QObject

from robotol.app.gui.models.base import (
    ANGLE,
    CHOICE,
    INTEGER,
    LENGTH,
    NUMBER,
    TEXT,
    Column,
    CoreTableModel,
    parse_number,
)
from robotol.app.gui.project_document import ProjectDocument
from robotol.core.model import AllocationSettings, CheckSettings, Project, RobotStudy, SerialRobot
from robotol.core.serial.chain import ChainRobot

YES_NO = ("yes", "no")
#: The setting of the robot's orientation limit (``RobotStudy.max_angle``; empty for none).
ORIENTATION_LIMIT = "Orientation limit"


@dataclass(frozen=True)
class SettingRow:
    """One setting: how to read it from and write it into a project."""

    title: str
    kind: str
    unit: str
    get: Callable[[Project, int], object]
    set: Callable[[Project, int, Any], Project]
    choices: tuple[str, ...] = ()
    tip: str = ""


def _study(project: Project, i: int) -> RobotStudy:
    return project.studies[i]


def _with_study(project: Project, i: int, **changes: Any) -> Project:
    study = project.studies[i]
    robot = changes.pop("robot", study.robot)
    return project.replace_study(i, replace(study, robot=robot, radius=changes.get("radius", study.radius)))


def project_with_max_angle(project: Project, i: int, max_angle: float | None) -> Project:
    """``project`` with study ``i``'s orientation limit set to ``max_angle`` (rad, None for none)."""
    return project.replace_study(i, replace(project.studies[i], max_angle=max_angle))


def _with_robot(project: Project, i: int, **changes: Any) -> Project:
    return _with_study(project, i, robot=replace(project.studies[i].robot, **changes))


def _with_tool(project: Project, i: int, axis: int, value: float) -> Project:
    tool = list(project.studies[i].robot.tool)
    tool[axis] = value
    return _with_robot(project, i, tool=tuple(tool))


def _with_check(project: Project, **changes: Any) -> Project:
    return replace(project, check=CheckSettings(**{**_check_fields(project.check), **changes}))


def _check_fields(check: CheckSettings) -> dict[str, object]:
    return {"levels": check.levels, "max_combinations": check.max_combinations, "scope": check.scope}


def _with_allocation(project: Project, **changes: Any) -> Project:
    settings = project.allocation
    fields = {
        "link_share": settings.link_share, "cost_exponent": settings.cost_exponent,
        "weights": dict(settings.weights), "bounds": dict(settings.bounds),
        "encoder_counts": settings.encoder_counts, "link_grid": settings.link_grid,
        "iso_grades": settings.iso_grades, "divisions": settings.divisions,
    }
    return replace(project, allocation=AllocationSettings(**{**fields, **changes}))


def _parse_counts(text: object) -> tuple[int, ...]:
    parts = str(text).replace(";", " ").replace(",", " ").split()
    counts = []
    for part in parts:
        value = parse_number(part)
        if not value.is_integer() or value <= 0:
            raise ValueError(f"encoder counts must be positive whole numbers, got {part!r}")
        counts.append(int(value))
    return tuple(counts)


def _parse_grid(text: object) -> float | None:
    text = str(text).strip()
    if not text or text.lower() in ("none", "off", "-"):
        return None
    value = parse_number(text)
    if value <= 0:
        raise ValueError(f"the link grid must be > 0 mm (or empty for none), got {value}")
    return value


def _convention(robot: SerialRobot) -> str:
    return "chain (URDF)" if isinstance(robot, ChainRobot) else robot.convention


def _with_robot_name(project: Project, i: int, name: str) -> Project:
    if not name:
        raise ValueError("a robot needs a name")
    # Project() re-validates that the names stay unique.
    studies = tuple(s.with_robot(replace(s.robot, name=name)) if k == i else s
                    for k, s in enumerate(project.studies))
    return replace(project, studies=studies)


SETTINGS: tuple[SettingRow, ...] = (
    SettingRow("Project name", TEXT, "", lambda p, i: p.name,
               lambda p, i, v: replace(p, name=v or "untitled")),
    SettingRow("Robot name", TEXT, "", lambda p, i: _study(p, i).robot.name, _with_robot_name,
               tip="Robot names must be unique within the project"),
    SettingRow("D-H convention", CHOICE, "", lambda p, i: _convention(_study(p, i).robot),
               lambda p, i, v: _with_robot(p, i, convention=v), choices=("standard", "modified"),
               tip="standard (Denavit–Hartenberg) or modified (Craig)"),
    SettingRow("Sphere radius r", LENGTH, "mm", lambda p, i: _study(p, i).radius,
               lambda p, i, v: _with_study(p, i, radius=v),
               tip="Permitted error sphere around the nominal tool point (the requirement)"),
    SettingRow(ORIENTATION_LIMIT, ANGLE, "", lambda p, i: _study(p, i).max_angle,
               project_with_max_angle,
               tip="Largest permitted angle of the tool frame's rotation error (ISO 9283 "
                   "orientation accuracy), in the angle unit; empty: the position only"),
    SettingRow("Tool x", LENGTH, "mm", lambda p, i: _study(p, i).robot.tool[0],
               lambda p, i, v: _with_tool(p, i, 0, v)),
    SettingRow("Tool y", LENGTH, "mm", lambda p, i: _study(p, i).robot.tool[1],
               lambda p, i, v: _with_tool(p, i, 1, v)),
    SettingRow("Tool z", LENGTH, "mm", lambda p, i: _study(p, i).robot.tool[2],
               lambda p, i, v: _with_tool(p, i, 2, v)),
    SettingRow("Check levels", INTEGER, "per parameter", lambda p, i: p.check.levels,
               lambda p, i, v: _with_check(p, levels=v),
               tip="2 = corners, 3 = lower/nominal/upper (the paper's)"),
    SettingRow("Combination budget", INTEGER, "per pose", lambda p, i: p.check.max_combinations,
               lambda p, i, v: _with_check(p, max_combinations=v)),
    SettingRow("Link share of r", NUMBER, "", lambda p, i: p.allocation.link_share,
               lambda p, i, v: _with_allocation(p, link_share=v),
               tip="Fraction of r given to the link group (serial paper Eq. 3)"),
    SettingRow("Cost exponent k", NUMBER, "", lambda p, i: p.allocation.cost_exponent,
               lambda p, i, v: _with_allocation(p, cost_exponent=v)),
    SettingRow("Auto-fix divisions m", INTEGER, "", lambda p, i: p.allocation.divisions,
               lambda p, i, v: _with_allocation(p, divisions=v),
               tip="Equal divisions of each interval in the auto-fix narrowing (Eq. 7)"),
    SettingRow("Encoder counts", TEXT, "per revolution",
               lambda p, i: " ".join(str(n) for n in p.allocation.encoder_counts),
               lambda p, i, v: _with_allocation(p, encoder_counts=_parse_counts(v)),
               tip="Joint tolerances restricted to 2π/N (space separated), empty for free"),
    SettingRow("Link grid", TEXT, "mm",
               lambda p, i: "" if p.allocation.link_grid is None else f"{p.allocation.link_grid:g}",
               lambda p, i, v: _with_allocation(p, link_grid=_parse_grid(v)),
               tip="Round link half-widths down to this grid; empty for none"),
    SettingRow("ISO 286 grades", CHOICE, "", lambda p, i: "yes" if p.allocation.iso_grades else "no",
               lambda p, i, v: _with_allocation(p, iso_grades=v == "yes"), choices=YES_NO),
    SettingRow("Notes", TEXT, "", lambda p, i: p.notes, lambda p, i, v: replace(p, notes=v)),
)

#: What a project without a serial robot (a delta robot alone) still has.
_PROJECT_ROWS = frozenset({"Project name", "Notes"})


class SettingsModel(CoreTableModel):
    """Requirement and settings of the project and of study ``study_index``."""

    def __init__(self, document: ProjectDocument, study_index: int = 0,
                 parent: QObject | None = None) -> None:
        self._study_index = study_index
        self._rows: tuple[SettingRow, ...] = SETTINGS
        self._column_specs = [
            Column("setting", "Setting", TEXT, editable=False),
            Column("value", "Value", TEXT),
            Column("unit", "Unit", TEXT, editable=False),
        ]
        super().__init__(document, parent)

    # ---- Public API

    @property
    def sheet_name(self) -> str:
        return "Settings"

    def set_study_index(self, index: int) -> None:
        self._study_index = index
        self._pending.clear()
        self._refresh(force_reset=True)

    def row_of(self, title: str) -> int:
        """Row of the setting called ``title``."""
        return next(k for k, row in enumerate(self._rows) if row.title == title)

    def cell_name(self, row: int, column: int) -> str:
        return f"Settings, {self._rows[row].title}"

    # ---- Subclass API

    def _load(self, project: Project) -> None:
        self._study_index = min(self._study_index, max(0, len(project.studies) - 1))
        self._obj = project
        self._rows = tuple(r for r in SETTINGS if project.studies or r.title in _PROJECT_ROWS)

    def _columns(self) -> list[Column]:
        return self._column_specs

    def _row_count(self) -> int:
        return len(self._rows)

    def _row_title(self, row: int) -> str:
        return str(row + 1)

    def _cell_kind(self, row: int, column: int) -> str:
        return self._rows[row].kind if column == 1 else TEXT

    def _value(self, row: int, column: int) -> object:
        setting = self._rows[row]
        if column == 0:
            return setting.title
        if column == 2:
            return self._angle_unit_text() if setting.kind == ANGLE else setting.unit
        value = setting.get(self._obj, self._study_index)
        return float(value) if isinstance(value, float) else value

    def _cell_choices(self, row: int, column: int) -> tuple[str, ...]:
        return self._rows[row].choices if column == 1 else ()

    def _cell_editable(self, row: int, column: int) -> bool:
        # A robot in chain form has no D-H convention: its factor order is per joint.
        return not (self._rows[row].title == "D-H convention" and self._obj.studies
                    and isinstance(_study(self._obj, self._study_index).robot, ChainRobot))

    def _parse(self, row: int, column: int, value: object) -> object:
        if self._rows[row].title == ORIENTATION_LIMIT:
            return self._parse_angle_limit(row, column, value)  # empty: the position only
        return super()._parse(row, column, value)

    def _with_value(self, project: Project, row: int, column: int, value: object) -> Project:
        return self._rows[row].set(project, self._study_index, value)

