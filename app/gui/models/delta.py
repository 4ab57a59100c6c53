"""The delta robot's sheets: geometry and design settings, toleranced features, survey poses.

Each edit builds a new :class:`robotol.core.delta.DeltaRobot` with
``dataclasses.replace`` — the robot validates itself (link lengths, feature
sizes, every survey pose inside the workspace, Eqs. 9–15 of the parallel
paper) — and puts it in a new project.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, Any

from PySide6.QtCore import QObject

from robotol.app.gui.models.base import ANGLE, CHOICE, LENGTH, NUMBER, TEXT, Column, CoreTableModel
from robotol.app.gui.project_document import ProjectDocument
from robotol.core.model import Project

if TYPE_CHECKING:
    from robotol.core.delta import DeltaRobot

_EMPTY = ("", "none", "-")


def _delta(project: Project) -> DeltaRobot:
    if project.delta is None:
        raise ValueError("the project has no delta robot")
    return project.delta


def _with_delta(project: Project, **changes: Any) -> Project:
    return replace(project, delta=replace(_delta(project), **changes))


def _with_cpd(project: Project, pd: float) -> Project:
    robot = _delta(project)
    return _with_delta(project, cpd=replace(robot.cpd, pd=pd))


def _with_pair(project: Project, attr: str, index: int, value: float) -> Project:
    pair = list(getattr(_delta(project), attr))
    pair[index] = value
    return _with_delta(project, **{attr: tuple(pair)})


#: (title, kind, unit, getter, setter, choices)
_GEOMETRY_ROWS: tuple[tuple[str, str, str, Any, Any, tuple[str, ...]], ...] = (
    ("Name", TEXT, "", lambda r: r.name, lambda p, v: _with_delta(p, name=v), ()),
    ("L1 base radius", LENGTH, "mm", lambda r: r.L1, lambda p, v: _with_delta(p, L1=v), ()),
    ("L2 active link", LENGTH, "mm", lambda r: r.L2, lambda p, v: _with_delta(p, L2=v), ()),
    ("L3 passive link", LENGTH, "mm", lambda r: r.L3, lambda p, v: _with_delta(p, L3=v), ()),
    ("L4 platform radius", LENGTH, "mm", lambda r: r.L4, lambda p, v: _with_delta(p, L4=v), ()),
    ("θ min", ANGLE, "", lambda r: r.theta_limits[0],
     lambda p, v: _with_pair(p, "theta_limits", 0, v), ()),
    ("θ max", ANGLE, "", lambda r: r.theta_limits[1],
     lambda p, v: _with_pair(p, "theta_limits", 1, v), ()),
    ("Allowance f max (Eq. 21)", LENGTH, "mm", lambda r: r.f_max, lambda p, v: _with_delta(p, f_max=v), ()),
    ("Defective rate P_d", NUMBER, "", lambda r: r.cpd.pd, _with_cpd, ()),
    ("Smallest width t", LENGTH, "mm", lambda r: r.t_bounds[0],
     lambda p, v: _with_pair(p, "t_bounds", 0, v), ()),
    ("Largest width t", LENGTH, "mm", lambda r: r.t_bounds[1],
     lambda p, v: _with_pair(p, "t_bounds", 1, v), ()),
    ("σ model", CHOICE, "", lambda r: r.model, lambda p, v: _with_delta(p, model=v),
     ("closed_loop", "centroid")),
    ("Description", TEXT, "", lambda r: r.description, lambda p, v: _with_delta(p, description=v), ()),
)


class DeltaGeometryModel(CoreTableModel):
    """Geometry (Fig. 5: L1–L4), active angle range and design settings (Setting | Value | Unit)."""

    def __init__(self, document: ProjectDocument, parent: QObject | None = None) -> None:
        self._column_specs = [
            Column("setting", "Setting", TEXT, editable=False),
            Column("value", "Value", TEXT),
            Column("unit", "Unit", TEXT, editable=False),
        ]
        super().__init__(document, parent)

    @property
    def sheet_name(self) -> str:
        return "Delta geometry"

    def cell_name(self, row: int, column: int) -> str:
        return f"Delta geometry, {_GEOMETRY_ROWS[row][0]}"

    def row_of(self, title: str) -> int:
        return next(k for k, row in enumerate(_GEOMETRY_ROWS) if row[0] == title)

    # ---- Subclass API

    def _load(self, project: Project) -> None:
        self._obj = project.delta

    def _columns(self) -> list[Column]:
        return self._column_specs

    def _row_count(self) -> int:
        return 0 if self._obj is None else len(_GEOMETRY_ROWS)

    def _cell_kind(self, row: int, column: int) -> str:
        return _GEOMETRY_ROWS[row][1] if column == 1 else TEXT

    def _cell_choices(self, row: int, column: int) -> tuple[str, ...]:
        return _GEOMETRY_ROWS[row][5] if column == 1 else ()

    def _value(self, row: int, column: int) -> object:
        title, kind, unit, get, _, _ = _GEOMETRY_ROWS[row]
        if column == 0:
            return title
        if column == 2:
            return self._angle_unit_text() if kind == ANGLE else unit
        value = get(self._obj)
        return float(value) if isinstance(value, int | float) else value

    def _with_value(self, project: Project, row: int, column: int, value: object) -> Project:
        return _GEOMETRY_ROWS[row][4](project, value)


_FEATURE_COLUMNS = [
    Column("item", "Item", TEXT, editable=False, tip="Toleranced item of the parallel paper's Table 2"),
    Column("kind", "Feature", TEXT, editable=False),
    Column("size", "Size r", LENGTH, unit="mm", tip="Nominal dimension of Eq. 20"),
    Column("lower", "Lower", LENGTH, unit="mm", tip="Lower deviation"),
    Column("upper", "Upper", LENGTH, unit="mm", tip="Upper deviation"),
    Column("width_t", "Width t", LENGTH, unit="mm", editable=False, tip="Zone width t = upper − lower"),
    Column("length", "Length L", LENGTH, unit="mm", tip="Cylinder length (Eq. 6) or face length L1 (Eq. 2)"),
    Column("width", "Face width", LENGTH, unit="mm", tip="Plane face width L2 (Eq. 2)"),
    Column("axial_offset", "Axial offset", LENGTH, unit="mm",
           tip="Cylinder centre along the motor axis from the arm plane"),
]
#: The delta poses sheet's columns (the end-effector's position).
_POSE_COLUMNS = [Column(axis, axis, LENGTH, unit="mm") for axis in ("x", "y", "z")]


class DeltaFeaturesModel(CoreTableModel):
    """The seven toleranced GD&T features, one row each (sizes, deviations, zone dimensions)."""

    @property
    def sheet_name(self) -> str:
        return "Delta features"

    def _load(self, project: Project) -> None:
        self._obj = project.delta

    def _columns(self) -> list[Column]:
        return _FEATURE_COLUMNS

    def _row_count(self) -> int:
        return 0 if self._obj is None else len(self._obj.features)

    def _row_title(self, row: int) -> str:
        return str(row + 1)

    def _cell_editable(self, row: int, column: int) -> bool:
        key = _FEATURE_COLUMNS[column].key
        feature = self._obj.features[row]
        if key in ("length", "width", "axial_offset"):
            return getattr(feature, key) is not None  # only the zone dimensions the kind uses
        return True

    def _value(self, row: int, column: int) -> object:
        feature = self._obj.features[row]
        key = _FEATURE_COLUMNS[column].key
        if key == "item":
            return feature.item
        if key == "kind":
            return feature.kind
        if key == "lower":
            return float(feature.tolerance[0])
        if key == "upper":
            return float(feature.tolerance[1])
        if key == "width_t":
            return float(feature.width_t)
        value = getattr(feature, key)
        return None if value is None else float(value)

    def _with_value(self, project: Project, row: int, column: int, value: Any) -> Project:
        robot = _delta(project)
        feature = robot.features[row]
        key = _FEATURE_COLUMNS[column].key
        if key == "lower":
            feature = replace(feature, tolerance=(value, feature.tolerance[1]))
        elif key == "upper":
            feature = replace(feature, tolerance=(feature.tolerance[0], value))
        else:
            feature = replace(feature, **{key: value})
        features = list(robot.features)
        features[row] = feature
        return replace(project, delta=replace(robot, features=tuple(features)))


class DeltaPosesModel(CoreTableModel):
    """Survey poses of the delta robot's tool centre point (x, y, z in mm)."""

    resizable = True

    @property
    def sheet_name(self) -> str:
        return "Delta poses"

    def _load(self, project: Project) -> None:
        self._obj = project.delta

    def _columns(self) -> list[Column]:
        return _POSE_COLUMNS

    def _row_count(self) -> int:
        return 0 if self._obj is None else len(self._obj.poses)

    def _row_count_of(self, project: Project) -> int:
        return 0 if project.delta is None else len(project.delta.poses)

    def _row_title(self, row: int) -> str:
        return f"pose {row + 1}"

    def _value(self, row: int, column: int) -> object:
        return float(self._obj.poses[row][column])

    def _with_value(self, project: Project, row: int, column: int, value: Any) -> Project:
        robot = _delta(project)
        poses = [list(p) for p in robot.poses]
        poses[row][column] = value
        return _with_delta(project, poses=tuple(tuple(p) for p in poses))

    def _insert_rows(self, project: Project, row: int, count: int) -> Project:
        robot = _delta(project)
        # A new pose starts as a copy of its neighbour (a workspace point).
        template = robot.poses[min(max(row - 1, 0), len(robot.poses) - 1)]
        poses = robot.poses[:row] + (template,) * count + robot.poses[row:]
        return _with_delta(project, poses=poses)

    def _remove_rows(self, project: Project, row: int, count: int) -> Project:
        robot = _delta(project)
        return _with_delta(project, poses=robot.poses[:row] + robot.poses[row + count:])
