"""The family sheet: every robot of the project, the sample first, the transfer targets after it."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from PySide6.QtCore import QObject

from robotol.app.gui.models.base import ANGLE, INTEGER, LENGTH, TEXT, Column, CoreTableModel
from robotol.app.gui.project_document import ProjectDocument
from robotol.core.model import Project, RobotStudy
from robotol.core.serial.chain import ChainRobot

_COLUMNS = [
    Column("role", "Role", TEXT, editable=False,
           tip="The first robot is the solved sample; the others are transfer targets"),
    Column("name", "Robot", TEXT, tip="Robot name (unique in the project)"),
    Column("joints", "Joints", INTEGER, editable=False),
    Column("radius", "r", LENGTH, unit="mm", tip="Permitted error sphere radius of this robot"),
    Column("max_angle", "Orientation limit", ANGLE,
           tip="Largest permitted rotation-error angle of the tool frame; empty: the position only"),
    Column("poses", "Poses", INTEGER, editable=False),
    Column("toleranced", "Toleranced", INTEGER, editable=False, tip="Parameters with a tolerance"),
    Column("convention", "Convention", TEXT, editable=False),
]


class FamilyModel(CoreTableModel):
    """The project's robots; inserting a row copies the robot above it under a new name."""

    resizable = True

    def __init__(self, document: ProjectDocument, parent: QObject | None = None) -> None:
        super().__init__(document, parent)

    @property
    def sheet_name(self) -> str:
        return "Family"

    # ---- Subclass API

    def _load(self, project: Project) -> None:
        self._obj = project.studies

    def _columns(self) -> list[Column]:
        return _COLUMNS

    def _row_count(self) -> int:
        return len(self._obj)

    def _row_count_of(self, project: Project) -> int:
        return len(project.studies)

    def _row_title(self, row: int) -> str:
        return str(row + 1)

    def _value(self, row: int, column: int) -> object:
        study: RobotStudy = self._obj[row]
        key = _COLUMNS[column].key
        if key == "role":
            return "sample" if row == 0 else "target"
        if key == "name":
            return study.robot.name
        if key == "joints":
            return study.robot.dof
        if key == "radius":
            return float(study.radius)
        if key == "max_angle":
            return study.max_angle
        if key == "poses":
            return len(study.poses)
        if key == "toleranced":
            return len(study.robot.tolerances())
        return "chain (URDF)" if isinstance(study.robot, ChainRobot) else study.robot.convention

    def _parse(self, row: int, column: int, value: object) -> object:
        if _COLUMNS[column].key == "max_angle":
            return self._parse_angle_limit(row, column, value)  # empty: the position only
        return super()._parse(row, column, value)

    def _with_value(self, project: Project, row: int, column: int, value: Any) -> Project:
        study = project.studies[row]
        key = _COLUMNS[column].key
        if key == "name":
            if not value:
                raise ValueError("a robot needs a name")
            study = study.with_robot(replace(study.robot, name=value))
        elif key == "max_angle":
            study = replace(study, max_angle=value)
        else:
            study = replace(study, radius=value)
        studies = list(project.studies)
        studies[row] = study
        return replace(project, studies=tuple(studies))  # Project re-checks unique names

    def _insert_rows(self, project: Project, row: int, count: int) -> Project:
        if not project.studies:
            raise ValueError("the project has no serial robot to copy")
        template = project.studies[max(0, row - 1)]
        names = {s.robot.name for s in project.studies}
        new = []
        for _ in range(count):
            k = 2
            while f"{template.robot.name}-{k}" in names:
                k += 1
            name = f"{template.robot.name}-{k}"
            names.add(name)
            new.append(template.with_robot(replace(template.robot, name=name)))
        studies = project.studies[:row] + tuple(new) + project.studies[row:]
        return replace(project, studies=studies)

    def _remove_rows(self, project: Project, row: int, count: int) -> Project:
        studies = project.studies[:row] + project.studies[row + count:]
        if not studies and project.delta is None:
            raise ValueError("a project needs at least one robot")
        return replace(project, studies=studies)
