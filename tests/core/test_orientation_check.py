"""The orientation limit: the exact check's angles against a brute force over every combination,
Monte Carlo and the linear bound against the exact maximum, the Jacobian against finite
differences, the project file round trip."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from robotol.core.io.project import load_sample, project_from_dict, project_to_dict
from robotol.core.model import RobotStudy, Tolerance
from robotol.core.serial.check import check_study, combination_grid, scan_pose
from robotol.core.serial.kinematics import forward, orientation_jacobian
from robotol.core.serial.linear_bounds import linear_bounds
from robotol.core.serial.monte_carlo import monte_carlo
from robotol.core.serial.monte_carlo_study import MonteCarloSettings, monte_carlo_study
from robotol.core.serial.rotation_split import rotation_angle
from tests.core.random_robots import random_robot
from tests.core.test_chain import random_chain, random_pose

ROBOT_A = load_sample("robot-a").main


def with_random_frames(rng: np.random.Generator, robot):
    """The robot with a random rigid base and flange (their rotations enter the angle)."""
    def frame() -> tuple[tuple[float, ...], ...]:
        m = np.eye(4)
        m[:3, :3] = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
        m[:3, 3] = rng.uniform(-100, 100, 3)
        return tuple(tuple(float(v) for v in row) for row in m)
    return replace(robot, base=frame(), flange=frame())


#: Most combinations a brute-force case may have (its 4×4 transforms are all held at once).
BRUTE_FORCE_LIMIT = 30_000


def small_enough(make, levels):
    """The first robot ``make()`` draws whose check has 2..BRUTE_FORCE_LIMIT combinations."""
    while True:
        robot = make()
        if 2 <= combination_grid(robot, levels).count <= BRUTE_FORCE_LIMIT:
            return robot


def brute_force(robot, q, levels):
    """Distance and rotation angle of every combination from full 4×4 forward kinematics (the oracle)."""
    grid = combination_grid(robot, levels)
    dev = grid.deviations(np.arange(grid.count))
    frames = forward(robot, np.broadcast_to(q, (grid.count, robot.dof)),
                     {pid: dev[:, k] for k, pid in enumerate(grid.parameters)})
    nominal = forward(robot, q)
    distances = np.linalg.norm(frames[:, :3, 3] - nominal[:3, 3], axis=-1)
    angles = Rotation.from_matrix(nominal[:3, :3].T @ frames[:, :3, :3]).magnitude()
    return distances, angles


def between(values: np.ndarray) -> float:
    """A limit strictly between two distinct values near the median (no ties at the limit)."""
    distinct = np.unique(values)
    k = len(distinct) // 2
    return float(0.5 * (distinct[k - 1] + distinct[k]))


def assert_matches_brute_force(robot, q, levels):
    distances, angles = brute_force(robot, q, levels)
    radius, limit = between(distances), between(angles)
    result = scan_pose(robot, q, radius, levels=levels, keep_distances=True, max_angle=limit)
    assert result.angle_limit == limit
    assert result.max_angle == pytest.approx(angles.max(), abs=1e-12)
    assert np.allclose(result.angles, angles, atol=1e-12, rtol=0)
    assert 0 < result.outside_angle == int(np.count_nonzero(angles > limit)) < len(angles)
    assert result.outside == int(np.count_nonzero((distances > radius) | (angles > limit)))
    assert angles[result.worst_angle_index] == pytest.approx(angles.max(), abs=1e-12)
    frame = forward(robot, q, result.worst_angle)
    worst = Rotation.from_matrix(forward(robot, q)[:3, :3].T @ frame[:3, :3]).magnitude()
    assert worst == pytest.approx(angles.max(), abs=1e-12)
    # the position part is what it is without a limit
    plain = scan_pose(robot, q, radius, levels=levels, keep_distances=True)
    assert (plain.max_distance, plain.worst_index, plain.worst) == (
        result.max_distance, result.worst_index, result.worst)
    assert np.array_equal(plain.distances, result.distances)
    assert plain.outside == int(np.count_nonzero(distances > radius))
    return result.outside > max(result.outside_angle, plain.outside)  # the union is neither part


@pytest.mark.parametrize("convention", ["standard", "modified"])
@pytest.mark.parametrize("levels", [2, 3])
def test_exact_angles_equal_brute_force_on_random_dh_robots(convention, levels):
    rng = np.random.default_rng(40 + levels)
    unions = []
    for trial in range(5):
        robot = small_enough(lambda: random_robot(
            rng, int(rng.integers(2, 5)), convention,
            tolerance_names=("theta", "d", "a", "alpha", "beta", "q"), beta=True), levels)
        if trial % 2:
            robot = with_random_frames(rng, robot)
        unions.append(assert_matches_brute_force(robot, rng.uniform(-2, 2, robot.dof), levels))
    assert any(unions)


@pytest.mark.parametrize("levels", [2, 3])
def test_exact_angles_equal_brute_force_on_random_chains(levels):
    rng = np.random.default_rng(50 + levels)
    unions = []
    for trial in range(5):
        robot = small_enough(lambda: random_chain(rng, int(rng.integers(2, 5)), tolerated=3), levels)
        if trial % 2:
            robot = with_random_frames(rng, robot)
        unions.append(assert_matches_brute_force(robot, random_pose(rng, robot), levels))
    assert any(unions)


def test_blocked_evaluation_gives_the_same_angles(monkeypatch):
    robot, q = ROBOT_A.robot, ROBOT_A.poses[2]
    whole = scan_pose(robot, q, 0.8, keep_distances=True, max_angle=1.2e-3)
    monkeypatch.setattr("robotol.core.serial.check.BLOCK_ELEMENTS", 1000)  # row and column blocks
    blocked = scan_pose(robot, q, 0.8, keep_distances=True, max_angle=1.2e-3)
    assert np.allclose(blocked.angles, whole.angles, atol=1e-15, rtol=0)
    assert blocked.max_angle == pytest.approx(whole.max_angle, abs=1e-15)
    assert (blocked.outside_angle, blocked.outside) == (whole.outside_angle, whole.outside)
    assert blocked.angles[whole.worst_angle_index] == pytest.approx(whole.max_angle, abs=1e-15)
    assert 0 < whole.outside_angle < whole.combinations


def test_tiny_rotations_keep_their_digits():
    """Tolerances of 1e-9 rad: arccos((trace - 1) / 2) would be off by ~1e-8 rad."""
    robot = ROBOT_A.robot
    joints = tuple(replace(j, tolerances={"q": Tolerance(-1e-9, 1e-9), "a": Tolerance(-0.1, 0.1)})
                   for j in robot.joints)
    tiny = replace(robot, joints=joints)
    q = ROBOT_A.poses[4]
    distances, angles = brute_force(tiny, q, 2)  # 2^12 combinations
    result = scan_pose(tiny, q, 1.0, levels=2, keep_distances=True, max_angle=between(angles))
    assert 1e-9 < angles.max() < 6e-9
    assert np.allclose(result.angles, angles, atol=1e-15, rtol=0)
    assert result.max_angle == pytest.approx(angles.max(), abs=1e-15)
    assert 0 < result.outside_angle < result.combinations


def test_rotation_angle_of_matrices_equals_scipy():
    rng = np.random.default_rng(3)
    directions = rng.normal(size=(200, 3))
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    magnitudes = np.concatenate([10.0 ** rng.uniform(-10, 0, 150), rng.uniform(3.0, math.pi, 50)])
    vectors = directions * magnitudes[:, None]
    matrices = Rotation.from_rotvec(vectors).as_matrix()
    expected = Rotation.from_matrix(matrices).magnitude()
    assert np.allclose(rotation_angle(matrices), expected, atol=1e-14, rtol=0)


def test_no_limit_is_todays_check_and_json_keys_are_null():
    study = RobotStudy(ROBOT_A.robot, 0.8, ROBOT_A.poses[:3])
    plain = check_study(study, levels=2)
    assert plain.angle_limit is None
    assert plain.max_angle is None
    assert plain.worst_angle_pose is None
    assert all(p.max_angle is None and p.outside_angle is None and p.worst_angle is None
               and p.worst_angle_index is None and p.angles is None for p in plain.poses)
    doc = plain.to_dict()
    assert doc["max_angle"] is None
    assert doc["angle_limit"] is None
    assert all(p["max_angle"] is None and p["outside_angle"] is None and p["worst_angle"] is None
               for p in doc["poses"])
    # a limit of pi passes every rotation: every position figure stays
    loose = check_study(replace(study, max_angle=math.pi), levels=2)
    assert [p.outside for p in loose.poses] == [p.outside for p in plain.poses]
    assert all(p.outside_angle == 0 for p in loose.poses)
    assert loose.verdict == plain.verdict


def test_check_study_angle_limit_drives_the_verdict_and_json():
    study = RobotStudy(ROBOT_A.robot, 5.0, ROBOT_A.poses, max_angle=1e-3)
    result = check_study(study, levels=2)
    assert all(p.max_distance < 5.0 for p in result.poses)  # the sphere alone would pass
    assert not result.passed
    assert result.verdict == "fail"
    assert result.outside == result.outside_angle > 0
    assert result.max_angle == max(p.max_angle for p in result.poses)
    assert result.poses[result.worst_angle_pose].max_angle == result.max_angle
    assert result.angle_limit == 1e-3
    doc = result.to_dict()
    assert doc["max_angle"] == result.max_angle
    assert doc["angle_limit"] == 1e-3
    pose = doc["poses"][0]
    assert pose["outside_angle"] == result.poses[0].outside_angle
    assert set(pose["worst_angle"]) == set(result.parameters)
    assert pose["outside"] == result.poses[0].outside
    assert pose["passed"] is False
    assert check_study(replace(study, max_angle=1.0), levels=2).passed


def test_monte_carlo_angles_stay_below_the_exact_maximum():
    rng = np.random.default_rng(8)
    robot = random_chain(rng, 4, tolerated=3)
    q = random_pose(rng, robot)
    exact = scan_pose(robot, q, 1.0, levels=2, max_angle=1e-3)
    limit = 0.8 * exact.max_angle
    exact = scan_pose(robot, q, 1.0, levels=2, max_angle=limit)
    mc = monte_carlo(robot, q, 1.0, samples=4000, seed=2, max_angle=limit)
    assert mc.angle_limit == limit
    assert 0.5 * exact.max_angle < mc.max_angle <= exact.max_angle * (1 + 1e-6)
    assert 0 < mc.outside_angle <= mc.outside
    assert monte_carlo(robot, q, 1.0, samples=500).max_angle is None


def test_monte_carlo_study_covers_both_limits():
    study = RobotStudy(ROBOT_A.robot, 5.0, ROBOT_A.poses[:3], max_angle=1.2e-3)
    exact = check_study(study, levels=2)
    mc = monte_carlo_study(study, MonteCarloSettings(samples=3000, seed=4))
    assert mc.angle_limit == 1.2e-3
    assert mc.max_angle <= exact.max_angle * (1 + 1e-6)
    assert mc.outside == mc.outside_angle > 0  # inside r everywhere, beyond the angle sometimes
    plain = monte_carlo_study(replace(study, max_angle=None), MonteCarloSettings(samples=3000, seed=4))
    assert plain.max_angle is None
    assert plain.outside_angle is None
    assert plain.outside == 0


def test_orientation_jacobian_equals_finite_differences_of_the_rotation_vector():
    rng = np.random.default_rng(12)
    robots = [random_robot(rng, 4, "standard", beta=True), random_robot(rng, 4, "modified", beta=True),
              random_chain(rng, 4), with_random_frames(rng, random_chain(rng, 3))]
    for robot in robots:
        q = random_pose(rng, robot)
        ids = robot.parameter_ids()
        jac = orientation_jacobian(robot, q, ids)
        nominal = forward(robot, q)[:3, :3]
        h = 1e-6
        for k, pid in enumerate(ids):
            plus = forward(robot, q, {pid: h})[:3, :3]
            minus = forward(robot, q, {pid: -h})[:3, :3]
            numeric = (Rotation.from_matrix(plus @ nominal.T).as_rotvec()
                       - Rotation.from_matrix(minus @ nominal.T).as_rotvec()) / (2 * h)
            assert jac[:, k] == pytest.approx(numeric, abs=1e-7), pid


@pytest.mark.parametrize("symmetric", [True, False])
def test_linear_angle_bound_covers_the_exact_maximum(symmetric):
    rng = np.random.default_rng(21 + symmetric)
    for _ in range(4):
        robot = random_chain(rng, 4, tolerated=3)
        joints = tuple(replace(j, tolerances={
            p: Tolerance(-1e-3 * t.half_width, 1e-3 * t.half_width) if symmetric else
            Tolerance(1e-3 * t.lower, 1e-3 * t.upper) for p, t in j.tolerances.items()})
            for j in robot.joints)
        robot = replace(robot, joints=joints)
        q = random_pose(rng, robot)
        exact = scan_pose(robot, q, 1.0, levels=3, max_angle=math.pi)
        bound = linear_bounds(robot, q).angle_worst_case
        assert exact.max_angle > 0
        assert bound >= exact.max_angle * (1 - 1e-9)
        assert bound <= 10 * exact.max_angle  # a bound, not a guess far above


def test_robot_study_validates_and_keeps_its_orientation_limit():
    study = RobotStudy(ROBOT_A.robot, 1.0, ROBOT_A.poses[:2], max_angle=0.01)
    assert study.with_robot(replace(ROBOT_A.robot, name="B")).max_angle == 0.01
    assert study != replace(study, max_angle=None)
    assert study == replace(study, max_angle=0.01)
    assert hash(study) == hash(replace(study, max_angle=0.01))
    assert RobotStudy(ROBOT_A.robot, 1.0, max_angle=math.pi).max_angle == math.pi
    for bad in (0.0, -0.1, 4.0, math.nan, math.inf, "1", True):
        with pytest.raises(ValueError, match=f"robot {ROBOT_A.robot.name!r}.*max_angle"):
            RobotStudy(ROBOT_A.robot, 1.0, max_angle=bad)
    with pytest.raises(ValueError, match="max_angle"):
        scan_pose(ROBOT_A.robot, ROBOT_A.poses[0], 1.0, max_angle=0.0)


def test_project_file_round_trip_and_old_files():
    project = load_sample("robot-a")
    doc = project_to_dict(project)
    assert "max_angle" not in doc["robots"][0]  # written only when set
    assert project_from_dict(doc).main.max_angle is None  # an old file: position only
    limited = replace(project, studies=(replace(project.main, max_angle=2e-3), *project.studies[1:]))
    doc = project_to_dict(limited)
    assert doc["robots"][0]["max_angle"] == 2e-3
    assert project_from_dict(doc) == limited
    assert project_from_dict(doc).main.max_angle == 2e-3
    name = project.main.robot.name
    for bad in (0, -1.0, 7.0, "0.01", True, [0.1]):
        doc["robots"][0]["max_angle"] = bad
        with pytest.raises(ValueError, match=rf"robots\[0\]: robot {name!r}: \"max_angle\""):
            project_from_dict(doc)
