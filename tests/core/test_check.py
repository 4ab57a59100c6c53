"""The exact combination check against brute force, Monte Carlo against the exact answer,
linear bounds against finite-difference Jacobians."""

import itertools
import math

import numpy as np
import pytest

from robotol.core.errors import RoboTolError
from robotol.core.io.project import load_sample
from robotol.core.model import DHJoint, RobotStudy, SerialRobot
from robotol.core.progress import Cancelled
from robotol.core.serial.check import (
    TooManyCombinations,
    check_study,
    combination_grid,
    combination_points,
    largest_errors,
    scan_pose,
)
from robotol.core.serial.kinematics import tool_position
from robotol.core.serial.linear_bounds import linear_bounds
from robotol.core.serial.monte_carlo import monte_carlo
from tests.core.random_robots import naive_tool_point, random_robot

ROBOT_A = load_sample("robot-a").main


def brute_force_distances(robot, q, levels):
    """Every combination evaluated separately with the naive FK (the oracle)."""
    tolerances = robot.tolerances()
    grid = combination_grid(robot, levels)
    p0 = naive_tool_point(robot, q)
    distances = []
    for combo in itertools.product(*(tolerances[p].levels(levels) for p in grid.parameters)):
        dev = dict(zip(grid.parameters, combo, strict=True))
        distances.append(np.linalg.norm(naive_tool_point(robot, q, dev) - p0))
    return np.array(distances)


@pytest.mark.parametrize("convention", ["standard", "modified"])
@pytest.mark.parametrize("levels", [2, 3])
def test_fast_check_equals_brute_force_on_random_small_robots(convention, levels):
    rng = np.random.default_rng(10 + levels)
    for _ in range(6):
        # At most 3^7 (or 2^11) combinations: the brute force is a Python loop over them.
        robot = random_robot(rng, int(rng.integers(2, 5)), convention,
                             tolerance_names=("theta", "d", "a", "alpha", "q"), beta=True)
        while not 2 <= len(robot.tolerances()) <= (7 if levels == 3 else 11):
            robot = random_robot(rng, int(rng.integers(2, 5)), convention,
                                 tolerance_names=("theta", "d", "a", "alpha", "q"), beta=True)
        q = rng.uniform(-2, 2, robot.dof)
        expected = brute_force_distances(robot, q, levels)
        values = np.unique(np.round(expected, 6))
        radius = float(values[len(values) // 2] + values[len(values) // 2 + 1]) / 2  # not a tie
        result = scan_pose(robot, q, radius, levels=levels, keep_distances=True)
        assert result.combinations == len(expected)
        assert result.distances == pytest.approx(expected, abs=1e-9)
        assert result.max_distance == pytest.approx(expected.max(), abs=1e-9)
        assert result.outside == int(np.count_nonzero(expected > radius))
        assert result.distances[result.worst_index] == pytest.approx(expected.max(), abs=1e-9)
        worst_point = naive_tool_point(robot, q, result.worst)
        assert np.linalg.norm(worst_point - result.nominal) == pytest.approx(expected.max(), abs=1e-9)


def test_combination_points_match_fk_of_their_deviations():
    robot = ROBOT_A.robot
    q = ROBOT_A.poses[0]
    grid = combination_grid(robot, 3)
    idx = np.random.default_rng(0).integers(0, grid.count, 50)
    points = combination_points(robot, q, idx)
    dev = grid.deviations(idx)
    expected = tool_position(robot, np.broadcast_to(q, (50, 6)),
                             {p: dev[:, k] for k, p in enumerate(grid.parameters)})
    assert points == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize(("levels", "block"), [(3, 200_000), (2, 40)])
def test_blocked_evaluation_equals_one_block(monkeypatch, levels, block):
    # 729 × 729 in blocks of 200,000: row blocks; 64 × 64 in blocks of 40: row and column blocks.
    robot, q = ROBOT_A.robot, ROBOT_A.poses[1]
    whole = scan_pose(robot, q, 0.8, levels=levels, keep_distances=True)
    monkeypatch.setattr("robotol.core.serial.check.BLOCK_ELEMENTS", block)
    blocked = scan_pose(robot, q, 0.8, levels=levels, keep_distances=True)
    assert np.abs(blocked.distances - whole.distances).max() <= 1e-12
    assert (blocked.max_distance, blocked.outside, blocked.worst_index) == (
        pytest.approx(whole.max_distance), whole.outside, whole.worst_index)


@pytest.mark.parametrize(("levels", "block", "max_angle"),
                         [(2, None, None), (3, None, 1.2e-3), (2, 40, 1.2e-3), (3, 200_000, None)])
def test_largest_errors_are_the_checks_maxima(monkeypatch, levels, block, max_angle):
    """The search's objective equals scan_pose's maxima bit for bit, in one block or several, and
    the distance is the brute force's (random robots with their own FK)."""
    if block is not None:
        monkeypatch.setattr("robotol.core.serial.check.BLOCK_ELEMENTS", block)
    rng = np.random.default_rng(levels)
    for q in [*ROBOT_A.poses[:2], *rng.uniform(-2, 2, (3, 6))]:
        check = scan_pose(ROBOT_A.robot, q, 0.8, levels=levels, max_angle=max_angle)
        assert largest_errors(ROBOT_A.robot, q, levels=levels, max_angle=max_angle) == (
            check.max_distance, check.max_angle)
    robot = random_robot(rng, 3)
    q = rng.uniform(-2, 2, 3)
    distance, angle = largest_errors(robot, q, levels=levels)
    assert angle is None
    assert distance == pytest.approx(brute_force_distances(robot, q, levels).max(), abs=1e-9)
    with pytest.raises(ValueError, match="max_angle"):
        largest_errors(robot, q, max_angle=4.0)


def test_robot_a_balanced_split_and_counts():
    result = scan_pose(ROBOT_A.robot, ROBOT_A.poses[0], 1.0, levels=3)
    assert result.combinations == 3 ** 12 == 531_441
    assert result.split == (729, 729)  # the design's 729 × 729 split
    assert scan_pose(ROBOT_A.robot, ROBOT_A.poses[0], 1.0, levels=2).combinations == 4096


def test_check_study_verdict_and_worst_pose():
    result = check_study(ROBOT_A, levels=2)
    assert len(result.poses) == 10
    assert result.worst_pose == int(np.argmax([p.max_distance for p in result.poses]))
    tight = check_study(RobotStudy(ROBOT_A.robot, 0.5, ROBOT_A.poses), levels=2)
    assert not tight.passed
    assert all(p.outside > 0 for p in tight.poses)
    doc = tight.to_dict()
    assert {"radius", "levels", "passed", "poses"} <= set(doc)
    pose_keys = {"q", "combinations", "max_distance", "outside", "outside_percent", "worst"}
    assert pose_keys <= set(doc["poses"][0])


def test_budget_refusal_names_the_count_and_the_remedies():
    with pytest.raises(TooManyCombinations,
                       match=r"531,441 combinations .* corners only \(2 levels, 4,096 .* Monte Carlo"):
        check_study(ROBOT_A, levels=3, max_combinations=100_000)


def test_budget_hint_at_two_levels_does_not_suggest_two_levels():
    with pytest.raises(TooManyCombinations, match=r"4,096 combinations") as info:
        check_study(ROBOT_A, levels=2, max_combinations=1_000)
    assert "2 levels" not in str(info.value).split(";")[1]
    assert "Monte Carlo" in str(info.value)


@pytest.mark.parametrize("levels", [1_000, 10**9, 10**30])
def test_huge_level_counts_are_refused_before_any_level_is_built(levels):
    """3^12 at 1000 levels is 10^36: refused from the count, not after building the grid."""
    with pytest.raises(RoboTolError, match=r"combinations|levels must be"):
        check_study(ROBOT_A, levels=levels)


@pytest.mark.parametrize("levels", [1, 0, -3, 2.5, float("nan"), float("inf"), True, "3"])
def test_nonsense_level_counts_are_refused(levels):
    with pytest.raises(RoboTolError, match="levels must be a whole number"):
        check_study(ROBOT_A, levels=levels)


def test_progress_reaches_the_end_and_cancel_raises():
    calls = []
    check_study(ROBOT_A, levels=2, progress=lambda d, t: calls.append((d, t)) or True)
    assert calls[-1] == (1000, 1000)
    assert all(b[0] >= a[0] for a, b in itertools.pairwise(calls))
    with pytest.raises(Cancelled):
        check_study(ROBOT_A, levels=3, progress=lambda d, t: d < 300)


def test_untoleranced_robot_has_one_combination_at_distance_zero():
    robot = SerialRobot("bare", (DHJoint(a=100), DHJoint(a=50)))
    result = scan_pose(robot, (0.1, 0.2), 0.1)
    assert (result.combinations, result.max_distance, result.outside) == (1, 0.0, 0)


def test_monte_carlo_never_exceeds_the_exact_maximum_and_finds_outside_points():
    robot, q = ROBOT_A.robot, ROBOT_A.poses[8]
    exact = scan_pose(robot, q, 0.5, levels=2, keep_distances=True)
    mc = monte_carlo(robot, q, 0.5, samples=20_000, seed=1)
    assert mc.max_distance <= exact.max_distance + 1e-9  # the worst case is at a corner here
    lo, hi = mc.outside_interval
    assert lo <= mc.outside_fraction <= hi
    assert mc.outside > 0
    again = monte_carlo(robot, q, 0.5, samples=20_000, seed=1)
    assert again.outside == mc.outside  # seeded
    normal = monte_carlo(robot, q, 0.5, samples=20_000, seed=1, distribution="normal")
    assert normal.outside_fraction < mc.outside_fraction


def test_linear_bounds_bracket_the_exact_corner_maximum():
    robot, q = ROBOT_A.robot, ROBOT_A.poses[3]
    bounds = linear_bounds(robot, q)
    exact = scan_pose(robot, q, 1.0, levels=2).max_distance
    # Tolerances are tiny next to the arm, so the linear corner max is within 0.1 % of the exact one.
    assert bounds.corner_max == pytest.approx(exact, rel=1e-3)
    assert bounds.worst_case >= bounds.corner_max - 1e-12
    assert bounds.rss <= bounds.corner_max + 1e-12
    assert math.hypot(*bounds.per_axis) >= bounds.corner_max - 1e-12
