"""The combinations table with an orientation limit: an angle column against forward kinematics,
and outside = beyond r or beyond the limit."""

from __future__ import annotations

import math
import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PySide6.QtCore import Qt  # noqa: E402

from robotol.app.gui.models.combinations_model import BLOCK_ROWS, CombinationsModel  # noqa: E402
from robotol.core.io.project import load_sample  # noqa: E402
from robotol.core.model import is_angular  # noqa: E402
from robotol.core.serial.check import scan_pose  # noqa: E402
from robotol.core.serial.kinematics import forward  # noqa: E402

EDIT = Qt.ItemDataRole.EditRole
DISPLAY = Qt.ItemDataRole.DisplayRole
RADIUS = 0.6
LIMIT = math.radians(0.06)


@pytest.fixture(scope="module")
def oriented():
    study = load_sample("robot-a").main
    q = study.poses[4]
    check = scan_pose(study.robot, q, RADIUS, keep_distances=True, max_angle=LIMIT)
    # Both kinds of outside occur: beyond r only, beyond the limit only.
    assert np.any((check.distances > RADIUS) & (check.angles <= LIMIT))
    assert np.any((check.distances <= RADIUS) & (check.angles > LIMIT))
    return study.robot, q, check


def _angle(rotation: np.ndarray) -> float:
    """Brute force: arccos((trace - 1) / 2) of R_nomᵀ·R."""
    return math.acos(max(-1.0, min(1.0, (np.trace(rotation) - 1.0) / 2.0)))


def test_angle_column_equals_the_rotation_of_the_shown_deviations(qtbot, oriented):
    robot, q, check = oriented
    model = CombinationsModel()
    model.set_pose(robot, q, check.distances, RADIUS, angles=check.angles, max_angle=LIMIT)
    column = model.angle_column
    assert model.headerData(column, Qt.Orientation.Horizontal) == "angle [°]"
    assert model.outside_column == column + 1
    nominal = forward(robot, np.asarray(q))[:3, :3]
    rng = np.random.default_rng(3)
    for row in np.concatenate([[0, BLOCK_ROWS], rng.integers(0, model.rowCount(), 30)]):
        row = int(row)
        deviations = {}
        for c, pid in enumerate(model.parameters):
            value = model.data(model.index(row, c), EDIT)
            deviations[pid] = np.array(math.radians(value) if is_angular(robot, pid) else value)
        rotation = forward(robot, np.asarray(q), deviations)[:3, :3]
        expected = _angle(nominal.T @ rotation)
        shown = model.data(model.index(row, column), EDIT)
        assert math.radians(shown) == pytest.approx(expected, rel=1e-6, abs=1e-10)
        distance = model.data(model.index(row, model.distance_column), EDIT)
        assert model.data(model.index(row, model.outside_column), EDIT) == (
            distance > RADIUS or math.radians(shown) > LIMIT)
    model.set_angle_unit("rad")
    assert model.headerData(column, Qt.Orientation.Horizontal) == "angle [rad]"
    index = model.combination_index(0)
    assert model.data(model.index(0, column), EDIT) == check.angles[index]


def test_outside_filter_and_angle_sort(qtbot, oriented):
    robot, q, check = oriented
    model = CombinationsModel()
    model.set_pose(robot, q, check.distances, RADIUS, angles=check.angles, max_angle=LIMIT)
    model.set_outside_only(True)
    assert model.rowCount() == check.outside
    shown = np.sort([model.combination_index(r) for r in range(model.rowCount())])
    np.testing.assert_array_equal(
        shown, np.flatnonzero((check.distances > RADIUS) | (check.angles > LIMIT)))
    model.set_outside_only(False)
    model.sort(model.angle_column, Qt.SortOrder.DescendingOrder)
    assert math.radians(model.data(model.index(0, model.angle_column), EDIT)) == pytest.approx(
        check.max_angle, rel=1e-12)
    # Without angles the table is as before: no angle column.
    model.set_pose(robot, q, check.distances, RADIUS)
    assert model.angle_column is None
    assert model.outside_column == len(model.parameters) + 4
