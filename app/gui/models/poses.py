"""The survey poses sheet: one row per pose, one column per joint variable."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from PySide6.QtCore import QObject

from robotol.app.gui.models.base import ANGLE, LENGTH, Column, CoreTableModel
from robotol.app.gui.project_document import ProjectDocument
from robotol.core.model import Project


class PosesModel(CoreTableModel):
    """Survey poses of study ``study_index``; revolute joints in the angle unit, prismatic in mm."""

    resizable = True

    def __init__(self, document: ProjectDocument, study_index: int = 0,
                 parent: QObject | None = None) -> None:
        self._study_index = study_index
        self._column_specs: list[Column] = []
        super().__init__(document, parent)

    # ---- Public API

    @property
    def sheet_name(self) -> str:
        return "Survey poses"

    @property
    def study_index(self) -> int:
        return self._study_index

    def set_study_index(self, index: int) -> None:
        self._study_index = index
        self._pending.clear()
        self._refresh(force_reset=True)

    # ---- Subclass API

    def _load(self, project: Project) -> None:
        self._study_index = min(self._study_index, max(0, len(project.studies) - 1))
        self._obj = project.studies[self._study_index] if project.studies else None
        # Built once per project, not per cell (data() asks a cell's column for every role).
        self._column_specs = [] if self._obj is None else [
            Column(f"q{k}", f"q{k}", LENGTH if joint.joint_type == "prismatic" else ANGLE,
                   unit="mm" if joint.joint_type == "prismatic" else "",
                   tip=f"Joint {k} variable at the survey pose")
            for k, joint in enumerate(self._obj.robot.joints, start=1)
        ]

    def _columns(self) -> list[Column]:
        return self._column_specs

    def _row_count(self) -> int:
        return 0 if self._obj is None else len(self._obj.poses)

    def _row_count_of(self, project: Project) -> int:
        return len(project.studies[self._study_index].poses) if project.studies else 0

    def _row_title(self, row: int) -> str:
        return f"pose {row + 1}"

    def _value(self, row: int, column: int) -> object:
        return float(self._obj.poses[row][column])

    def _with_value(self, project: Project, row: int, column: int, value: Any) -> Project:
        study = project.studies[self._study_index]
        poses = [list(q) for q in study.poses]
        poses[row][column] = value
        return project.replace_study(self._study_index, replace(study, poses=tuple(tuple(q) for q in poses)))

    def _insert_rows(self, project: Project, row: int, count: int) -> Project:
        study = project.studies[self._study_index]
        zero = (0.0,) * study.robot.dof
        poses = study.poses[:row] + (zero,) * count + study.poses[row:]
        return project.replace_study(self._study_index, replace(study, poses=poses))

    def _remove_rows(self, project: Project, row: int, count: int) -> Project:
        study = project.studies[self._study_index]
        poses = study.poses[:row] + study.poses[row + count:]
        return project.replace_study(self._study_index, replace(study, poses=poses))
