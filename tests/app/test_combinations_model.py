"""The combinations table model (serial paper Fig. 10) against numpy and independent FK."""

from __future__ import annotations

import math
import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PySide6.QtCore import Qt  # noqa: E402

import robotol.app.gui.models.combinations_model as cm  # noqa: E402
from robotol.app.gui.models.combinations_model import (  # noqa: E402
    BLOCK_ROWS,
    CombinationsModel,
    level_index,
    visible_order,
)
from robotol.core.io.project import load_sample  # noqa: E402
from robotol.core.model import DHJoint, SerialRobot, Tolerance, is_angular  # noqa: E402
from robotol.core.serial.check import combination_grid, scan_pose  # noqa: E402
from robotol.core.serial.kinematics import tool_position  # noqa: E402

EDIT = Qt.ItemDataRole.EditRole
DISPLAY = Qt.ItemDataRole.DisplayRole
#: Robot A's pose 5 with r = 0.6 mm: thousands of the 531,441 combinations fall outside.
TIGHT_RADIUS = 0.6


def _small_robot() -> SerialRobot:
    """Planar 2R arm with a prismatic third joint: 3^4 = 81 combinations at 3 levels."""
    return SerialRobot(
        name="small",
        joints=(
            DHJoint(a=300.0, tolerances={"a": Tolerance(-0.2, 0.1), "q": Tolerance.symmetric(0.001)}),
            DHJoint(a=200.0, alpha=math.pi / 2, tolerances={"q": Tolerance.symmetric(0.002)}),
            DHJoint(joint_type="prismatic", qlim=(0.0, 100.0), tolerances={"q": Tolerance(-0.05, 0.05)}),
        ),
        tool=(0.0, 0.0, 10.0),
    )


@pytest.fixture(scope="module")
def robot_a_tight():
    study = load_sample("robot-a").main
    q = study.poses[4]
    check = scan_pose(study.robot, q, TIGHT_RADIUS, keep_distances=True)
    assert 0 < check.outside < check.combinations
    return study.robot, q, check


@pytest.fixture
def small_model(qtbot):
    robot = _small_robot()
    q = (0.3, -0.7, 40.0)
    check = scan_pose(robot, q, 0.25, keep_distances=True)
    model = CombinationsModel()
    model.set_pose(robot, q, check.distances, 0.25)
    return robot, q, check, model


# ---- Qt model contract


def test_qtmodeltester_small_robot(qtmodeltester, small_model):
    robot, q, check, model = small_model
    assert model.rowCount() == 81
    qtmodeltester.check(model)
    model.set_outside_only(True)
    assert 0 < model.rowCount() < 81
    qtmodeltester.check(model)
    model.sort(0, Qt.SortOrder.AscendingOrder)
    qtmodeltester.check(model)
    model.clear()
    qtmodeltester.check(model)


def test_headers_carry_units_and_roles(small_model):
    robot, q, check, model = small_model
    headers = [model.headerData(c, Qt.Orientation.Horizontal) for c in range(model.columnCount())]
    # Chain order: joint 1's rotation q1 comes before its translation a1.
    assert headers == ["Δq1 [°]", "Δa1 [mm]", "Δq2 [°]", "Δq3 [mm]",
                       "Px [mm]", "Py [mm]", "Pz [mm]", "distance [mm]", "outside"]
    # EditRole is the full-precision float in the header's unit; DisplayRole is text, a
    # parameter's deviation marked with its level.
    value = model.data(model.index(0, model.distance_column), EDIT)
    assert isinstance(value, float)
    assert model.data(model.index(0, model.distance_column), DISPLAY) == f"{value:.6f}"
    model.sort(-1, Qt.SortOrder.AscendingOrder)  # combination 1: every parameter at its lower limit
    assert model.data(model.index(0, 1), EDIT) == pytest.approx(-0.2)
    assert model.data(model.index(0, 1), DISPLAY) == "-0.2 (lower)"
    assert model.data(model.index(1, 3), DISPLAY) == "0 (nominal)"
    assert model.data(model.index(2, 3), DISPLAY) == "+0.05 (upper)"
    model.set_angle_unit("rad")
    assert model.headerData(0, Qt.Orientation.Horizontal) == "Δq1 [rad]"
    assert model.data(model.index(0, 0), DISPLAY) == "-0.001 (lower)"
    assert isinstance(model.data(model.index(0, model.outside_column), EDIT), bool)
    # The vertical header numbers the combination shown in each row from 1, as the workbook.
    assert model.headerData(0, Qt.Orientation.Vertical) == str(model.combination_index(0) + 1)


def test_parameter_cells_are_the_deviations_of_each_level(small_model):
    robot, q, check, model = small_model
    assert model.parameters == ("q1", "a1", "q2", "q3")
    for row in range(model.rowCount()):
        k = model.combination_index(row)
        # Independent decoding of the C-order index: first parameter slowest.
        digits = np.unravel_index(k, (3, 3, 3, 3))
        tol = [robot.tolerance(p) for p in model.parameters]
        expected = [
            math.degrees(tol[0].levels(3)[digits[0]]),
            tol[1].levels(3)[digits[1]],
            math.degrees(tol[2].levels(3)[digits[2]]),
            tol[3].levels(3)[digits[3]],
        ]
        got = [model.data(model.index(row, c), EDIT) for c in range(4)]
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


# ---- Robot A, 531,441 rows


def test_sort_descending_puts_the_maximum_first(qtbot, robot_a_tight):
    robot, q, check = robot_a_tight
    model = CombinationsModel()
    model.set_pose(robot, q, check.distances, TIGHT_RADIUS)
    assert model.rowCount() == 531_441
    model.sort(model.distance_column, Qt.SortOrder.DescendingOrder)
    top = model.data(model.index(0, model.distance_column), EDIT)
    assert top == pytest.approx(float(np.max(check.distances)), abs=1e-12)
    assert top == pytest.approx(check.max_distance, abs=1e-12)
    assert model.combination_index(0) == check.worst_index
    rows = np.r_[0:50, 265_000:265_050, 531_391:531_441]
    shown = [model.data(model.index(int(r), model.distance_column), EDIT) for r in rows]
    expected = np.sort(check.distances)[::-1][rows]
    np.testing.assert_allclose(shown, expected, rtol=0, atol=1e-12)

    model.sort(model.distance_column, Qt.SortOrder.AscendingOrder)
    assert model.data(model.index(0, model.distance_column), EDIT) == pytest.approx(
        float(np.min(check.distances)), abs=1e-12)


def test_filter_shows_exactly_the_outside_combinations(qtbot, robot_a_tight):
    robot, q, check = robot_a_tight
    model = CombinationsModel()
    model.set_pose(robot, q, check.distances, TIGHT_RADIUS)
    model.set_outside_only(True)
    assert model.rowCount() == check.outside
    shown = np.array([model.combination_index(r) for r in range(model.rowCount())])
    np.testing.assert_array_equal(np.sort(shown), np.flatnonzero(check.distances > TIGHT_RADIUS))
    flags = {model.data(model.index(r, model.outside_column), EDIT) for r in range(0, check.outside, 97)}
    assert flags == {True}
    # Sorted descending within the filter.
    dist = [model.data(model.index(r, model.distance_column), EDIT) for r in range(0, check.outside, 13)]
    assert all(a >= b for a, b in zip(dist, dist[1:], strict=False))
    model.set_outside_only(False)
    assert model.rowCount() == check.combinations


def test_points_match_forward_kinematics_of_the_shown_deviations(qtbot, robot_a_tight):
    """Px Py Pz against kinematics.tool_position with deviations read back from the row."""
    robot, q, check = robot_a_tight
    model = CombinationsModel()
    model.set_pose(robot, q, check.distances, TIGHT_RADIUS)
    rng = np.random.default_rng(7)
    rows = np.concatenate([[0, 1, BLOCK_ROWS - 1, BLOCK_ROWS], rng.integers(0, model.rowCount(), 40)])
    nominal_point = tool_position(robot, np.asarray(q))
    for row in rows:
        row = int(row)
        deviations = {}
        for c, pid in enumerate(model.parameters):
            value = model.data(model.index(row, c), EDIT)  # the deviation, in degrees or mm
            value = math.radians(value) if is_angular(robot, pid) else value
            deviations[pid] = np.array(value)
            assert min(abs(deviations[pid] - lv) for lv in robot.tolerance(pid).levels(3)) < 1e-9
        expected = tool_position(robot, np.asarray(q), deviations)
        got = [model.data(model.index(row, c), EDIT) for c in model.point_columns()]
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-8)
        distance = model.data(model.index(row, model.distance_column), EDIT)
        assert distance == pytest.approx(float(np.linalg.norm(expected - nominal_point)), abs=1e-8)
        assert model.data(model.index(row, model.outside_column), EDIT) == (distance > TIGHT_RADIUS)


def test_sort_by_point_and_parameter_columns(qtbot, robot_a_tight):
    robot, q, check = robot_a_tight
    model = CombinationsModel()
    model.set_pose(robot, q, check.distances, TIGHT_RADIUS)
    px = model.point_columns()[0]
    model.sort(px, Qt.SortOrder.AscendingOrder)
    rows = range(0, model.rowCount(), 5003)
    values = [model.data(model.index(r, px), EDIT) for r in rows]
    assert values == sorted(values)
    model.sort(1, Qt.SortOrder.DescendingOrder)  # d1
    values = [model.data(model.index(r, 1), EDIT) for r in rows]
    assert values == sorted(values, reverse=True)
    model.sort(-1, Qt.SortOrder.AscendingOrder)  # combination order
    assert [model.combination_index(r) for r in range(5)] == [0, 1, 2, 3, 4]


def test_cells_are_computed_per_block_not_per_row(qtbot, robot_a_tight, monkeypatch):
    robot, q, check = robot_a_tight
    calls = []
    original = cm.combination_points

    def counting(*args, **kwargs):
        calls.append(len(args[2]))
        return original(*args, **kwargs)

    monkeypatch.setattr(cm, "combination_points", counting)
    model = CombinationsModel()
    model.set_pose(robot, q, check.distances, TIGHT_RADIUS)
    for row in range(0, BLOCK_ROWS, 7):
        for column in range(model.columnCount()):
            model.data(model.index(row, column), DISPLAY)
    assert calls == [BLOCK_ROWS]
    model.data(model.index(BLOCK_ROWS, 0), DISPLAY)
    assert calls == [BLOCK_ROWS, BLOCK_ROWS]


def test_wrong_number_of_distances_is_refused(qtbot, robot_a_tight):
    robot, q, check = robot_a_tight
    with pytest.raises(ValueError, match="531441 combinations.*keep_distances"):
        CombinationsModel().set_pose(robot, q, check.distances[:-1], TIGHT_RADIUS)


# ---- Pure helpers


def test_visible_order_against_numpy():
    rng = np.random.default_rng(3)
    key = rng.integers(0, 5, 200).astype(float)
    mask = rng.random(200) < 0.3
    np.testing.assert_array_equal(visible_order(key, 200), np.argsort(key, kind="stable"))
    descending = visible_order(key, 200, descending=True, mask=mask)
    assert set(descending) == set(np.flatnonzero(mask))
    assert np.all(np.diff(key[descending]) <= 0)
    # Ties keep ascending combination order.
    for value in np.unique(key[descending]):
        tied = descending[key[descending] == value]
        assert np.all(np.diff(tied) > 0)
    np.testing.assert_array_equal(visible_order(None, 5, descending=True), [4, 3, 2, 1, 0])


def test_level_index_against_unravel_index():
    grid = combination_grid(_small_robot(), 3)
    digits = np.unravel_index(np.arange(grid.count), grid.shape)
    for p in range(len(grid.parameters)):
        np.testing.assert_array_equal(level_index(grid, p), digits[p])
