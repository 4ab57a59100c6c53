"""The combinations table of one survey pose (serial paper Fig. 10), for half a million rows.

Each row is one combination of the exact check, numbered from 1 as in the
workbook's Combinations sheet: every toleranced parameter's deviation from its
nominal (a joint variable's from its pose value), marked ``(lower)``,
``(nominal)`` or ``(upper)`` when it sits at that level, the perturbed tool
point Px Py Pz, its distance from the nominal point, with an orientation limit
the angle of the tool frame's rotation error, and whether it lies outside the
permitted sphere (or turns beyond the limit). Angles show in the project's unit
(:meth:`CombinationsModel.set_angle_unit`; the header says which), lengths in mm.

Nothing is materialised per cell and no ``QSortFilterProxyModel`` sits on top:
the model keeps

* ``order`` — a permutation of the combination indices (a stable argsort of
  the sort column's key, e.g. the distances),
* an optional boolean mask (outside only), applied to ``order`` once,

and fills blocks of :data:`BLOCK_ROWS` rows on demand from
``robotol.core.serial.check.combination_grid(...).deviations`` and
``robotol.core.serial.check.combination_points``, keeping the most recently used blocks.
Given every tool point and the default order (computed in a worker, see
:mod:`robotol.app.gui.panels.pose_view`), it computes no tool point at all.
The arithmetic lives in the Qt-free functions :func:`row_values` and
:func:`visible_order`; :class:`CombinationsModel` only adapts them to Qt.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from PySide6.QtCore import QAbstractTableModel, QModelIndex, QObject, QPersistentModelIndex, Qt
from PySide6.QtGui import QBrush, QColor

from robotol.core import units
from robotol.core.model import SerialRobot, is_angular, parse_parameter_id
from robotol.core.serial.check import CombinationGrid, combination_grid, combination_points

Array = NDArray[np.float64]
Index = QModelIndex | QPersistentModelIndex

#: Rows computed together and cached as one block.
BLOCK_ROWS = 1000
#: Blocks kept (the least recently used is dropped first).
CACHED_BLOCKS = 32

_OUTSIDE_BRUSH = QBrush(QColor(255, 225, 225))
_OUTSIDE_TEXT = QBrush(QColor(170, 0, 0))
#: An outside row's text: dark on its pink, whatever the palette's text colour (dark palette).
_OUTSIDE_ROW_TEXT = QBrush(QColor(30, 30, 30))


# ---- Pure helpers (no Qt)


def parameter_base_values(robot: SerialRobot, q: Sequence[float], parameters: Sequence[str]) -> Array:
    """Value each parameter deviates from: its nominal, or the pose value for ``q``, shape (P,), mm / rad."""
    values = []
    for pid in parameters:
        name, index = parse_parameter_id(pid)
        values.append(float(q[index]) if name == "q" else robot.nominal(pid))
    return np.array(values, dtype=float)


def display_scales(robot: SerialRobot, parameters: Sequence[str], angle_unit: str = "deg") -> Array:
    """Factor from core units to display units per parameter: degrees (or 1) per rad for angles, 1 for mm."""
    return np.array([units.to_shown(1.0, is_angular(robot, p), angle_unit) for p in parameters])


def level_mark(level: int, levels: int, deviation: float) -> str:
    """``"lower"``, ``"upper"`` or ``"nominal"`` for a parameter at that level, else ``""``."""
    if level == 0:
        return "lower"
    if level == levels - 1:
        return "upper"
    return "nominal" if deviation == 0 else ""


def row_values(
    grid: CombinationGrid,
    base: Array,
    scales: Array,
    points: Array,
    distances: Array,
    indices: NDArray[np.int64],
) -> Array:
    """Numeric cells of the given combinations, shape (k, P + 4), in display units.

    Columns: each parameter's value ``(base + deviation) · scale``, then Px, Py,
    Pz (mm) and the distance (mm).

    Parameters
    ----------
    grid : CombinationGrid
    base : ndarray, shape (P,)
        Nominal / pose value of each parameter, mm / rad.
    scales : ndarray, shape (P,)
        Display factor per parameter.
    points : ndarray, shape (k, 3)
        Tool points of the ``indices`` combinations, mm.
    distances : ndarray, shape (N,)
        Distance of every combination, mm.
    indices : ndarray of int, shape (k,)
        Combination indices.
    """
    values = (base[None, :] + grid.deviations(indices)) * scales[None, :]
    return np.hstack([values, points, distances[indices][:, None]])


def visible_order(key: ArrayLike | None, count: int, *, descending: bool = False,
                  mask: NDArray[np.bool_] | None = None) -> NDArray[np.int64]:
    """Combination indices in display order: sorted by ``key`` (stable), then filtered by ``mask``.

    Parameters
    ----------
    key : array-like, shape (N,), or None
        Sort key per combination; None keeps the combinations' own order.
    count : int
        N, the number of combinations.
    descending : bool
        Largest key first; ties keep ascending combination order.
    mask : ndarray of bool, shape (N,), optional
        Keep only the combinations where it is True.
    """
    if key is None:
        order = np.arange(count, dtype=np.int64)
        if descending:
            order = order[::-1].copy()
    else:
        k = np.asarray(key)
        if k.shape != (count,):
            raise ValueError(f"sort key has shape {k.shape}, expected ({count},)")
        if k.dtype == bool:
            k = k.astype(np.int8)
        order = np.argsort(-k if descending else k, kind="stable").astype(np.int64)
    if mask is not None:
        order = order[mask[order]]
    return order


def level_index(grid: CombinationGrid, parameter: int) -> NDArray[np.int64]:
    """Level of ``parameter`` in every combination, shape (N,) (levels rise with the deviation)."""
    shape = grid.shape
    stride = math.prod(shape[parameter + 1:])
    return (np.arange(grid.count, dtype=np.int64) // stride) % shape[parameter]


# ---- Qt model


class CombinationsModel(QAbstractTableModel):
    """Every combination of one pose's exact check, computed for the rows a view shows.

    Set the data with :meth:`set_pose`. Sort with :meth:`sort` (any column;
    by default distance, largest first) and restrict to the outside
    combinations with :meth:`set_outside_only`. ``DisplayRole`` is formatted
    text, ``EditRole`` the full-precision float in the header's unit (a bool
    for the outside flag); a parameter's cell is its deviation. The vertical
    header numbers each row's combination from 1, as the workbook does (C order
    over the parameters, as in ``robotol.core.serial.check.CombinationGrid``, whose
    0-based index :meth:`combination_index` returns).
    """

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._robot: SerialRobot | None = None
        self._q: tuple[float, ...] = ()
        self._levels = 3
        self._radius = 1.0
        self._grid: CombinationGrid | None = None
        self._distances: Array = np.zeros(0)
        self._base: Array = np.zeros(0)
        self._scales: Array = np.ones(0)
        self._angle_unit = "deg"
        self._headers: list[str] = []
        self._order: NDArray[np.int64] = np.zeros(0, dtype=np.int64)
        self._outside_only = False
        #: None: the default (distance, largest first); -1: combination order.
        self._sort_column: int | None = None
        self._sort_descending = True
        self._all_points: Array | None = None
        #: The combinations by distance, largest first, when given by set_pose.
        self._distance_order: NDArray[np.int64] | None = None
        self._blocks: OrderedDict[int, Array] = OrderedDict()
        #: Every combination's rotation-error angle (rad) and the orientation limit, when checked.
        self._angles: Array | None = None
        self._max_angle: float | None = None

    # ---- Public API

    def set_angle_unit(self, unit: str) -> None:
        """Show angles in ``"deg"`` or ``"rad"`` (the project's unit)."""
        units.check_angle_unit(unit)
        if unit == self._angle_unit:
            return
        self._angle_unit = unit
        if self._grid is None or self._robot is None:
            return
        self.beginResetModel()
        self._scales = display_scales(self._robot, self._grid.parameters, unit)
        self._headers = self._build_headers()
        self._blocks.clear()
        self.endResetModel()

    def set_pose(self, robot: SerialRobot, q: Sequence[float], distances: ArrayLike, radius: float,
                 *, levels: int = 3, points: Array | None = None,
                 order: NDArray[np.int64] | None = None, angles: ArrayLike | None = None,
                 max_angle: float | None = None) -> None:
        """Show the combinations of ``robot`` at pose ``q``.

        Parameters
        ----------
        robot : SerialRobot
            The robot that was checked, with its tolerances.
        q : sequence of float
            The pose, rad / mm.
        distances : array-like, shape (N,)
            Every combination's distance (``PoseCheck.distances``), mm.
        radius : float
            Permitted sphere radius, mm.
        levels : int
            Levels per parameter used by the check.
        points : ndarray, shape (N, 3), optional
            Every combination's tool point, mm, computed beforehand (else per block here).
        order : ndarray of int, shape (N,), optional
            The combinations by distance, largest first (else sorted here).
        angles : array-like, shape (N,), optional
            Every combination's rotation-error angle (``PoseCheck.angles``), rad: adds the
            angle column.
        max_angle : float, optional
            The orientation limit, rad: a combination beyond it is outside too.
        """
        grid = combination_grid(robot, levels)
        dist = np.asarray(distances, dtype=float).reshape(-1)
        if dist.size != grid.count:
            raise ValueError(
                f"{dist.size} distances for {grid.count} combinations of robot {robot.name!r} "
                f"at {levels} levels (was the check run with keep_distances=True?)")
        turned = None if angles is None else np.asarray(angles, dtype=float).reshape(-1)
        if turned is not None and turned.size != grid.count:
            raise ValueError(f"{turned.size} angles for {grid.count} combinations of robot {robot.name!r}")
        columns_change = (self._grid is None or grid.parameters != self._grid.parameters
                          or (turned is None) != (self._angles is None))
        if columns_change:
            self._sort_column, self._sort_descending = None, True
        self.beginResetModel()
        self._robot, self._q, self._levels, self._radius = robot, tuple(q), int(levels), float(radius)
        self._grid, self._distances = grid, dist
        self._angles, self._max_angle = turned, (None if max_angle is None else float(max_angle))
        self._base = np.zeros(len(grid.parameters))  # cells show the deviations
        self._scales = display_scales(robot, grid.parameters, self._angle_unit)
        self._headers = self._build_headers()
        self._all_points = None if points is None else np.asarray(points, dtype=float)
        if self._all_points is not None and self._all_points.shape != (grid.count, 3):
            raise ValueError(f"{self._all_points.shape} tool points for {grid.count} combinations")
        self._distance_order = None if order is None else np.asarray(order, dtype=np.int64)
        self._apply_order()
        self.endResetModel()

    def clear(self) -> None:
        """Show nothing."""
        self.beginResetModel()
        self._robot, self._grid = None, None
        self._distances = np.zeros(0)
        self._angles, self._max_angle = None, None
        self._headers = []
        self._order = np.zeros(0, dtype=np.int64)
        self._all_points = None
        self._distance_order = None
        self._blocks.clear()
        self.endResetModel()

    def set_outside_only(self, outside_only: bool) -> None:
        """Show only the combinations outside the sphere (or all again)."""
        if bool(outside_only) == self._outside_only:
            return
        self.beginResetModel()
        self._outside_only = bool(outside_only)
        self._apply_order()
        self.endResetModel()

    @property
    def outside_only(self) -> bool:
        return self._outside_only

    @property
    def parameters(self) -> tuple[str, ...]:
        return () if self._grid is None else self._grid.parameters

    @property
    def combinations(self) -> int:
        """All combinations of the pose (rows before the filter)."""
        return 0 if self._grid is None else self._grid.count

    @property
    def distance_column(self) -> int:
        return len(self.parameters) + 3

    @property
    def angle_column(self) -> int | None:
        """Column of the rotation-error angle (None: the check had no orientation limit)."""
        return None if self._angles is None else len(self.parameters) + 4

    @property
    def outside_column(self) -> int:
        return len(self.parameters) + 4 + (self._angles is not None)

    @property
    def sort_column(self) -> int:
        """Column the rows are sorted by (-1: combination order)."""
        return self.distance_column if self._sort_column is None else self._sort_column

    @property
    def sort_descending(self) -> bool:
        return self._sort_descending

    def point_columns(self) -> tuple[int, int, int]:
        n = len(self.parameters)
        return (n, n + 1, n + 2)

    def combination_index(self, row: int) -> int:
        """Combination index shown at ``row``."""
        return int(self._order[row])

    def row_of_combination(self, combination: int) -> int | None:
        """Row showing ``combination`` (None if the filter hides it)."""
        rows = np.flatnonzero(self._order == combination)
        return int(rows[0]) if rows.size else None

    # ---- Qt API

    def rowCount(self, parent: Index = QModelIndex()) -> int:  # noqa: B008 (Qt signature)
        return 0 if parent.isValid() else int(self._order.size)

    def columnCount(self, parent: Index = QModelIndex()) -> int:  # noqa: B008 (Qt signature)
        return 0 if parent.isValid() else len(self._headers)

    def flags(self, index: Index) -> Qt.ItemFlag:
        if not index.isValid():
            return Qt.ItemFlag.NoItemFlags
        return Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable

    def headerData(self, section: int, orientation: Qt.Orientation,
                   role: int = Qt.ItemDataRole.DisplayRole) -> object:
        if orientation == Qt.Orientation.Horizontal:
            if not 0 <= section < len(self._headers):
                return None
            if role == Qt.ItemDataRole.DisplayRole:
                return self._headers[section]
            if role == Qt.ItemDataRole.ToolTipRole:
                return self._header_tooltip(section)
            return None
        if role == Qt.ItemDataRole.DisplayRole and 0 <= section < self._order.size:
            return str(int(self._order[section]) + 1)
        return None

    def data(self, index: Index, role: int = Qt.ItemDataRole.DisplayRole) -> object:
        if not index.isValid() or self._grid is None:
            return None
        row, column = index.row(), index.column()
        if not (0 <= row < self._order.size and 0 <= column < len(self._headers)):
            return None
        if role not in (Qt.ItemDataRole.DisplayRole, Qt.ItemDataRole.EditRole,
                        Qt.ItemDataRole.TextAlignmentRole, Qt.ItemDataRole.BackgroundRole,
                        Qt.ItemDataRole.ForegroundRole):
            return None
        values = self._block(row // BLOCK_ROWS)[row % BLOCK_ROWS]
        outside = bool(self._outside_mask(np.array([self._order[row]]))[0])
        if role == Qt.ItemDataRole.BackgroundRole:
            return _OUTSIDE_BRUSH if outside else None
        if role == Qt.ItemDataRole.ForegroundRole:
            if not outside:
                return None
            return _OUTSIDE_TEXT if column == self.outside_column else _OUTSIDE_ROW_TEXT
        if role == Qt.ItemDataRole.TextAlignmentRole:
            if column == self.outside_column:
                return int(Qt.AlignmentFlag.AlignCenter)
            return int(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
        if column == self.outside_column:
            if role == Qt.ItemDataRole.EditRole:
                return outside
            return "outside" if outside else "inside"
        value = float(values[column])
        if role == Qt.ItemDataRole.EditRole:
            return value
        if column < len(self.parameters):
            assert self._grid is not None
            shape = self._grid.shape
            level = (int(self._order[row]) // math.prod(shape[column + 1:])) % shape[column]
            mark = level_mark(level, shape[column], value)
            text = "0" if value == 0 else f"{value:+.6g}"
            return f"{text} ({mark})" if mark else text
        if column == self.angle_column:
            return units.number(value, 6)
        return f"{value:.6f}"

    def sort(self, column: int, order: Qt.SortOrder = Qt.SortOrder.AscendingOrder) -> None:
        """Sort the rows by ``column`` (-1: combination order); the filter stays."""
        if column >= len(self._headers):
            return
        self.layoutAboutToBeChanged.emit()
        self._sort_column = max(column, -1)
        self._sort_descending = order == Qt.SortOrder.DescendingOrder
        self._apply_order()
        self.layoutChanged.emit()

    # ---- Private API

    def _sort_key(self) -> ArrayLike | None:
        """Key of the current sort column (None: the combinations' own order)."""
        column = self.distance_column if self._sort_column is None else self._sort_column
        if column < 0 or self._grid is None:
            return None
        n = len(self._grid.parameters)
        if column < n:
            return level_index(self._grid, column)
        if column < n + 3:
            if self._all_points is None:
                assert self._robot is not None
                self._all_points = combination_points(
                    self._robot, self._q, np.arange(self._grid.count), levels=self._levels)
            return self._all_points[:, column - n]
        if column == n + 3:
            return self._distances
        if column == self.angle_column:
            return self._angles
        return self._outside_mask()

    def _outside_mask(self, indices: NDArray[np.int64] | None = None) -> NDArray[np.bool_]:
        """Outside r, or beyond the orientation limit when there is one, per combination."""
        pick = slice(None) if indices is None else indices
        mask = self._distances[pick] > self._radius
        if self._angles is not None and self._max_angle is not None:
            mask = mask | (self._angles[pick] > self._max_angle)
        return mask

    def _apply_order(self) -> None:
        self._blocks.clear()
        if self._grid is None:
            self._order = np.zeros(0, dtype=np.int64)
            return
        descending = self._sort_descending
        mask = self._outside_mask() if self._outside_only else None
        if self._distance_order is not None and descending and self.sort_column == self.distance_column:
            order = self._distance_order
            self._order = order if mask is None else order[mask[order]]
        else:
            key = self._sort_key()
            self._order = visible_order(key, self._grid.count, descending=descending, mask=mask)
        # Persistent indexes (a view's selection) would point at other combinations now.
        for index in self.persistentIndexList():
            self.changePersistentIndex(index, QModelIndex())

    def _block(self, block: int) -> Array:
        cached = self._blocks.get(block)
        if cached is not None:
            self._blocks.move_to_end(block)
            return cached
        assert self._grid is not None
        assert self._robot is not None
        indices = self._order[block * BLOCK_ROWS:(block + 1) * BLOCK_ROWS]
        points = (self._all_points[indices] if self._all_points is not None
                  else combination_points(self._robot, self._q, indices, levels=self._levels))
        values = row_values(self._grid, self._base, self._scales, points, self._distances, indices)
        if self._angles is not None:
            values = np.hstack([values, self._angles[indices][:, None] * units.to_shown(
                1.0, True, self._angle_unit)])
        self._blocks[block] = values
        if len(self._blocks) > CACHED_BLOCKS:
            self._blocks.popitem(last=False)
        return values

    def _build_headers(self) -> list[str]:
        assert self._robot is not None
        assert self._grid is not None
        return [units.header(f"Δ{pid}", is_angular(self._robot, pid), self._angle_unit)
                for pid in self._grid.parameters] + ["Px [mm]", "Py [mm]", "Pz [mm]", "distance [mm]"] + (
                    [] if self._angles is None else [units.header("angle", True, self._angle_unit)]
                ) + ["outside"]

    def _header_tooltip(self, section: int) -> str:
        n = len(self.parameters)
        if section < n:
            pid = self.parameters[section]
            assert self._robot is not None
            angular = is_angular(self._robot, pid)
            base = parameter_base_values(self._robot, self._q, (pid,))[0]
            what = "pose value" if pid.startswith("q") else "nominal value"
            return (f"{pid}: deviation of this combination from the {what} "
                    f"{units.value_text(base, angular, self._angle_unit)}")
        if section < n + 3:
            return "perturbed tool point, base frame"
        if section == n + 3:
            return "distance of the perturbed tool point from the nominal one"
        if section == self.angle_column:
            return "angle of the tool frame's rotation from its nominal orientation"
        if self._max_angle is not None:
            return (f"farther than r = {self._radius:g} mm from the nominal point, or turned by more "
                    f"than {units.value_text(self._max_angle, True, self._angle_unit)}")
        return f"farther than r = {self._radius:g} mm from the nominal point"
