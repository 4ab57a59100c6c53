"""Workspace verification (issue 8): linear bounds, worst-pose search, accuracy map, allocation loop.

Oracles: brute-force corner enumeration (plain loops), ``robotol.core.serial.linear_bounds.linear_bounds``
(its own corner enumeration), a dense grid of exact checks evaluated by batched
forward kinematics of every corner combination (not the meet-in-the-middle scan),
and exact checks at random poses.
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import replace

import numpy as np
import pytest

from robotol.core import Cancelled
from robotol.core.allocation.workspace_allocation import allocate_over_workspace
from robotol.core.io.project import load_project
from robotol.core.model import AllocationSettings, DHJoint, RobotStudy, SerialRobot, Tolerance
from robotol.core.serial.check import check_study, scan_pose
from robotol.core.serial.kinematics import parameter_jacobian, tool_position
from robotol.core.serial.linear_bounds import linear_bounds
from robotol.core.workspace import search as search_module
from robotol.core.workspace.bounds import corner_split_bound
from robotol.core.workspace.search import (
    DEFAULT_MAP_JOINTS,
    DEFAULT_MAP_STEPS,
    DEFAULT_SAMPLES,
    DEFAULT_SEED,
    AccuracyMap,
    accuracy_map,
    corner_max_bound,
    default_map_joints,
    find_worst_pose,
    verify_workspace,
    worst_case_bound,
)

# Table 11 of the serial paper (§VI.IV, after auto-fix), joints as Table 2.
TABLE_11 = {"d1": 0.100, "a1": 0.100, "a2": 0.096, "a3": 0.104, "d4": 0.100, "d6": 0.382}


@pytest.fixture(scope="module")
def robot_a() -> RobotStudy:
    return load_project("sample:robot-a").main


def small_spatial_robot() -> SerialRobot:
    """A 3R robot with skewed axes and asymmetric tolerances on five parameters."""
    return SerialRobot("spatial-3r", (
        DHJoint(d=120.0, a=40.0, alpha=math.radians(70), qlim=(-2.5, 2.5),
                tolerances={"a": (-0.05, 0.08), "q": (-0.0004, 0.0003)}),
        DHJoint(d=-30.0, a=210.0, alpha=math.radians(-25), qlim=(-1.2, 2.0),
                tolerances={"d": (-0.1, 0.06)}),
        DHJoint(theta=0.3, d=15.0, a=160.0, alpha=math.radians(40), qlim=(-2.6, 1.4),
                tolerances={"q": (-0.0005, 0.0005), "a": (-0.04, 0.04)}),
    ), tool=(10.0, -5.0, 25.0))


def planar_3r_robot() -> SerialRobot:
    return SerialRobot("planar-3r", (
        DHJoint(a=300.0, qlim=(-2.0, 2.0), tolerances={"a": (-0.1, 0.1), "q": (-0.0003, 0.0003)}),
        DHJoint(a=250.0, qlim=(-2.4, 2.4), tolerances={"a": (-0.08, 0.12)}),
        DHJoint(a=120.0, qlim=(-1.5, 2.5), tolerances={"q": (-0.0006, 0.0004), "a": (-0.05, 0.05)}),
    ))


def brute_force_corner_distances(robot: SerialRobot, poses: np.ndarray) -> np.ndarray:
    """Largest distance over every corner combination at each pose, by batched plain FK, mm."""
    tolerances = robot.tolerances()
    ids = list(tolerances)
    corners = np.array(list(itertools.product(*[(tolerances[p].lower, tolerances[p].upper)
                                                for p in ids])))  # (C, P)
    nominal = tool_position(robot, poses)  # (N, 3)
    q = np.broadcast_to(poses[:, None, :], (len(poses), len(corners), robot.dof))
    deviations = {p: np.broadcast_to(corners[:, k], q.shape[:-1]) for k, p in enumerate(ids)}
    perturbed = tool_position(robot, q, deviations)  # (N, C, 3)
    return np.linalg.norm(perturbed - nominal[:, None, :], axis=-1).max(axis=1)


def brute_force_corner_max(jac: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """max over the box corners of ‖J δ‖ by a plain loop over sign patterns (one pose)."""
    best = 0.0
    for corner in itertools.product(*zip(lower, upper, strict=True)):
        best = max(best, float(np.linalg.norm(jac @ np.array(corner))))
    return best


# ---- Linear bounds


@pytest.mark.parametrize("n_param", [1, 2, 5, 8, 9])
def test_corner_max_matches_plain_enumeration(n_param):
    rng = np.random.default_rng(n_param)
    jac = rng.normal(size=(7, 3, n_param)) * rng.uniform(0.1, 400, n_param)
    lower = -rng.uniform(0, 0.2, n_param)
    upper = rng.uniform(0, 0.2, n_param)
    centre, half = 0.5 * (lower + upper), 0.5 * (upper - lower)
    got = corner_max_bound(jac, centre, half)
    expected = [brute_force_corner_max(j, lower, upper) for j in jac]
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
    assert np.all(got <= worst_case_bound(jac, centre, half) * (1 + 1e-12))


@pytest.mark.parametrize("n_param", [1, 2, 5, 8, 9])
def test_split_bound_lies_above_plain_enumeration_and_below_the_triangle(n_param):
    rng = np.random.default_rng(10 + n_param)
    jac = rng.normal(size=(7, 3, n_param)) * rng.uniform(0.1, 400, n_param)
    lower, upper = -rng.uniform(0, 0.2, n_param), rng.uniform(0, 0.2, n_param)
    centre, half = 0.5 * (lower + upper), 0.5 * (upper - lower)
    split = corner_split_bound(jac, centre, half)
    expected = np.array([brute_force_corner_max(j, lower, upper) for j in jac])
    assert np.all(split >= expected * (1 - 1e-12))
    assert np.all(split <= worst_case_bound(jac, centre, half) * (1 + 1e-12))


@pytest.mark.parametrize(("limit", "radius"), [(None, 1.0), (0.002, 1.0), (None, 0.85)])
def test_screen_scores_the_poses_that_matter_as_scoring_every_pose_does(robot_a, monkeypatch, limit,
                                                                         radius):
    """The screen's pruning (split bound, then exact corners) keeps its count, pool and maximum."""
    study = replace(robot_a, max_angle=limit, radius=radius)
    pruned = find_worst_pose(study, samples=6000, candidates=5, refine=0, pool=300)
    real_scores = search_module._corner_scores

    def every_pose(model, jac, turn, radius, keep):
        score = corner_max_bound(jac, model.centre, model.half)
        if turn is not None:
            score = np.maximum(score, model.angle_weight * corner_max_bound(turn, model.centre, model.half))
        skipped = real_scores(model, jac, turn, radius, keep)
        scored = np.isfinite(skipped)
        assert np.array_equal(skipped[scored], score[scored])
        assert 0 < scored.sum() < len(score)  # it does skip poses, and scores some
        kth = np.sort(score)[-keep]
        assert np.all(score[~scored] < kth)
        assert np.all(score[~scored] <= radius)
        return score

    monkeypatch.setattr(search_module, "_corner_scores", every_pose)
    full = find_worst_pose(study, samples=6000, candidates=5, refine=0, pool=300)
    assert pruned.to_dict() == full.to_dict()
    assert (pruned.exceeding > 0) == (radius < 1.0)


def test_bounds_agree_with_check_linear_bounds(robot_a):
    robot = robot_a.robot
    ids = list(robot.tolerances())
    centre = np.array([robot.tolerance(p).center for p in ids])
    half = np.array([robot.tolerance(p).half_width for p in ids])
    poses = np.random.default_rng(3).uniform(-1.5, 1.5, (6, 6))
    jac = parameter_jacobian(robot, poses, ids)
    corner = corner_max_bound(jac, centre, half)
    triangle = worst_case_bound(jac, centre, half)
    for k, q in enumerate(poses):
        reference = linear_bounds(robot, q)
        assert corner[k] == pytest.approx(reference.corner_max, rel=1e-12)
        assert triangle[k] == pytest.approx(reference.worst_case, rel=1e-12)
        # Linearisation error is second order in the deviations: the exact corner scan agrees closely.
        exact = scan_pose(robot, q, robot_a.radius, levels=2).max_distance
        assert corner[k] == pytest.approx(exact, rel=2e-3)


# ---- Worst-pose search against a dense grid


@pytest.mark.parametrize("make_robot", [small_spatial_robot, planar_3r_robot])
def test_search_matches_dense_grid(make_robot):
    robot = make_robot()
    study = RobotStudy(robot, radius=1.0)
    lower = np.array([j.qrange[0] for j in robot.joints])
    upper = np.array([j.qrange[1] for j in robot.joints])
    steps = 25
    axes = [np.linspace(lo, hi, steps) for lo, hi in zip(lower, upper, strict=True)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, robot.dof)
    values = brute_force_corner_distances(robot, grid).reshape((steps,) * robot.dof)
    grid_max = float(values.max())
    # Resolution: the largest change between neighbouring grid poses bounds how far the true
    # maximum can lie above the grid's (per axis, half a step from a grid point).
    jumps = [np.abs(np.diff(values, axis=k)).max() for k in range(robot.dof)]
    slack = 0.5 * math.sqrt(sum(j * j for j in jumps))

    result = find_worst_pose(study, samples=5000, candidates=10, levels=2, seed=11)
    assert grid_max - slack <= result.max_distance <= grid_max + slack
    assert result.max_distance >= grid_max  # the local search beats the grid (it reaches between points)
    worst_q = np.array(result.worst_q)
    assert np.all(worst_q >= lower)
    assert np.all(worst_q <= upper)
    # The reported distance is the exact one at that pose (brute force, not the scan).
    oracle = brute_force_corner_distances(robot, worst_q[None])[0]
    assert result.max_distance == pytest.approx(oracle, rel=1e-10)


def test_screen_counts_match_an_independent_recount():
    robot = small_spatial_robot()
    samples, seed = 1000, 5  # every pose recounted by linear_bounds (the oracle is the cost)
    poses = np.random.default_rng(seed).uniform(
        [j.qrange[0] for j in robot.joints], [j.qrange[1] for j in robot.joints], (samples, robot.dof))
    reference = [linear_bounds(robot, q) for q in poses]
    corner = np.array([b.corner_max for b in reference])
    triangle = np.array([b.worst_case for b in reference])
    radius = float(np.median(corner))  # half the screen exceeds r by corners
    study = RobotStudy(robot, radius=radius)
    result = find_worst_pose(study, samples=samples, candidates=5, levels=2, seed=seed, refine=1,
                             max_evaluations=50)
    assert result.screened == samples
    assert result.bound == "corner_max"
    assert result.exceeding == int(np.count_nonzero(corner > radius))
    assert result.exceeding_worst_case == int(np.count_nonzero(triangle > radius))
    assert result.exceeding_worst_case > result.exceeding  # the triangle bound over-estimates
    assert result.max_bound == pytest.approx(corner.max(), rel=1e-12)
    worst_case_only = find_worst_pose(study, samples=samples, candidates=5, levels=2, seed=seed,
                                      refine=0, bound="worst_case")
    assert worst_case_only.exceeding == result.exceeding_worst_case


def test_robot_a_search_beats_exact_checks_at_random_poses(robot_a):
    result = find_worst_pose(robot_a, samples=5000, levels=2, seed=1, include_survey=False)
    rng = np.random.default_rng(99)
    lower = np.array([j.qrange[0] for j in robot_a.robot.joints])
    upper = np.array([j.qrange[1] for j in robot_a.robot.joints])
    random_worst = max(scan_pose(robot_a.robot, q, robot_a.radius, levels=2).max_distance
                       for q in rng.uniform(lower, upper, (300, 6)))
    assert result.max_distance > random_worst
    assert result.levels == 2
    assert result.candidates[0].max_distance == result.max_distance
    assert [c.max_distance for c in result.candidates] == sorted(
        (c.max_distance for c in result.candidates), reverse=True)
    doc = result.to_dict()
    json.dumps(doc, allow_nan=False)
    assert doc["worst"]["q"] == list(result.worst_q)
    assert doc["screened"] == 5000


def test_table_11_set_fails_somewhere_in_the_workspace(robot_a):
    robot = robot_a.robot.with_tolerances({p: Tolerance.symmetric(h) for p, h in TABLE_11.items()})
    result = find_worst_pose(robot_a.with_robot(robot), samples=5000, levels=2, seed=0)
    assert not result.passed
    assert result.max_distance > robot_a.radius
    # Confirmed at that pose by plain FK of all 4096 corner combinations.
    oracle = brute_force_corner_distances(robot, np.array(result.worst_q)[None])[0]
    assert oracle == pytest.approx(result.max_distance, rel=1e-10)
    assert oracle > robot_a.radius
    assert result.failing_poses()[0] == result.worst_q


def test_the_refined_table_11_pose_is_a_local_maximum_of_the_corner_distance(robot_a):
    """Oracle: plain FK of all 4096 corners at the pose moved ±0.1 % of each range, joint by joint.

    The refinement is the one bounded polisher (core.optimize.polish); a polisher that stops early
    fails here (scipy's bounded Powell, reverted in f66be2b, reached 1.0968 mm from this start).
    """
    robot = robot_a.robot.with_tolerances({p: Tolerance.symmetric(h) for p, h in TABLE_11.items()})
    result = find_worst_pose(robot_a.with_robot(robot), samples=5000, candidates=5, levels=2, seed=0,
                             refine=1, max_evaluations=400)
    assert result.candidates[0].origin == "refined"
    assert result.max_distance == pytest.approx(1.0986, abs=2e-4)   # tests/core/test_certify.py
    assert result.evaluations <= 400 + robot.dof                     # one simplex step past the budget
    lower, upper = (np.array(side) for side in zip(*(j.qrange for j in robot.joints), strict=True))
    q = np.array(result.worst_q)
    moved = np.array([np.clip(q + sign * 1e-3 * (upper - lower) * np.eye(robot.dof)[k], lower, upper)
                      for k in range(robot.dof) for sign in (-1.0, 1.0)])
    assert brute_force_corner_distances(robot, moved).max() <= result.max_distance + 1e-9


def test_survey_poses_of_freely_turning_joints_are_searched_modulo_a_turn():
    # Robot A's joints have no limits (±π): a survey pose at q1 = 3.5 rad is the pose
    # q1 = 3.5 - 2π, still checked as a candidate (it was skipped as outside the range).
    robot = planar_3r_robot()
    free = SerialRobot("free-3r", tuple(replace(j, qlim=None) for j in robot.joints))
    q = (3.5, 0.2, -7.0)
    study = RobotStudy(free, radius=1.0, poses=(q,))
    result = find_worst_pose(study, samples=200, candidates=1, levels=2, refine=0)
    survey = [c for c in result.candidates if c.origin == "survey"]
    assert len(survey) == 1
    np.testing.assert_allclose(survey[0].q, [3.5 - 2 * math.pi, 0.2, -7.0 + 2 * math.pi])
    assert survey[0].max_distance == pytest.approx(
        brute_force_corner_distances(free, np.array([q]))[0], rel=1e-12)


def test_levels_three_is_at_least_the_corner_value(robot_a):
    result = find_worst_pose(robot_a, samples=2000, levels=3, seed=2, refine=1, max_evaluations=60)
    assert result.worst.combinations == 3 ** 12
    corners = scan_pose(robot_a.robot, result.worst_q, robot_a.radius, levels=2).max_distance
    assert result.max_distance >= corners - 1e-12


def test_progress_is_monotone_and_cancel_raises():
    study = RobotStudy(planar_3r_robot(), radius=1.0)
    seen: list[tuple[int, int]] = []
    find_worst_pose(study, samples=2000, candidates=3, levels=2, refine=1, max_evaluations=40,
                    progress=lambda d, t: seen.append((d, t)) is None)
    fractions = [d / t for d, t in seen]
    assert fractions == sorted(fractions)
    assert seen[-1] == (1000, 1000)
    calls = []

    def stop_in_refine(done: int, total: int) -> bool:
        calls.append(done)
        return done < 700

    with pytest.raises(Cancelled):
        find_worst_pose(study, samples=2000, candidates=3, levels=2, refine=1, max_evaluations=400,
                        progress=stop_in_refine)
    assert calls[-1] >= 700


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"samples": 0}, "samples must be a positive integer"),
    ({"candidates": 0}, "candidates must be a positive integer"),
    ({"levels": 1}, "levels and refine_levels must be integers >= 2"),
    ({"bound": "exact"}, "bound must be 'auto', 'worst_case' or 'corner_max'"),
])
def test_bad_arguments_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        find_worst_pose(RobotStudy(planar_3r_robot(), radius=1.0), **kwargs)


# ---- Accuracy map


def test_accuracy_map_fixed_pose_matches_linear_bounds_per_cell(robot_a):
    q = (0.2, 0.5, -0.4, 0.3, 0.8, 0.0)
    result = accuracy_map(robot_a, 2, 3, steps=(7, 5), q=q)
    assert isinstance(result, AccuracyMap)
    assert result.error_grid.shape == (5, 7)
    j2, j3 = robot_a.robot.joints[1].qrange, robot_a.robot.joints[2].qrange
    np.testing.assert_allclose(result.x_values, np.linspace(*j2, 7))
    np.testing.assert_allclose(result.y_values, np.linspace(*j3, 5))
    assert result.bound == "corner_max"
    for i, y in enumerate(result.y_values):
        for j, x in enumerate(result.x_values):
            pose = list(q)
            pose[1], pose[2] = x, y
            assert result.error_grid[i, j] == pytest.approx(
                linear_bounds(robot_a.robot, pose).corner_max, rel=1e-12)
    doc = result.to_dict()
    json.dumps(doc, allow_nan=False)
    assert doc["joint_x"] == 2
    assert doc["joint_y"] == 3
    assert len(doc["error_grid"]) == 5
    assert len(doc["error_grid"][0]) == 7
    assert doc["max_error"] == pytest.approx(result.error_grid.max())
    assert doc["exceeding_cells"] == int(np.count_nonzero(result.error_grid > 1.0))


def test_accuracy_map_maximised_over_sampled_other_joints():
    robot = small_spatial_robot()
    study = RobotStudy(robot, radius=1.0)
    samples, seed = 16, 4
    result = accuracy_map(study, 3, 2, x_values=[-1.0, 0.0, 1.2], y_values=[-0.5, 1.5],
                          samples=samples, seed=seed, bound="worst_case")
    others = np.random.default_rng(seed).uniform(
        [j.qrange[0] for j in robot.joints], [j.qrange[1] for j in robot.joints], (samples, 3))
    for i, y in enumerate([-0.5, 1.5]):
        for j, x in enumerate([-1.0, 0.0, 1.2]):
            poses = others.copy()
            poses[:, 2], poses[:, 1] = x, y
            expected = max(linear_bounds(robot, p).worst_case for p in poses)
            assert result.error_grid[i, j] == pytest.approx(expected, rel=1e-12)
    assert result.worst_cell in [(x, y) for x in (-1.0, 0.0, 1.2) for y in (-0.5, 1.5)]


@pytest.mark.parametrize(("args", "message"), [
    ((0, 2), "joint_x must be a joint number from 1 to 3"),
    ((1, 4), "joint_y must be a joint number from 1 to 3"),
    ((2, 2), "joint_x and joint_y must differ"),
])
def test_accuracy_map_refuses_bad_joints(args, message):
    with pytest.raises(ValueError, match=message):
        accuracy_map(RobotStudy(planar_3r_robot(), radius=1.0), *args)


# ---- Search, then map (verify_workspace)


def test_verify_workspace_is_the_search_then_the_map_at_the_worst_pose(robot_a):
    """Oracle: find_worst_pose and accuracy_map called directly with the same settings."""
    verification = verify_workspace(robot_a, samples=3000, levels=2, map_steps=7)
    search = find_worst_pose(robot_a, samples=3000, levels=2, seed=DEFAULT_SEED)
    amap = accuracy_map(robot_a, *DEFAULT_MAP_JOINTS, steps=7, q=search.worst_q)
    assert verification.workspace.to_dict() == search.to_dict()
    assert verification.accuracy_map.to_dict() == amap.to_dict()
    assert (verification.accuracy_map.joint_x, verification.accuracy_map.joint_y) == (2, 3)
    assert verification.accuracy_map.fixed_q == search.worst_q
    assert verification.passed == search.passed
    assert verification.to_dict() == {"workspace": search.to_dict(), "accuracy_map": amap.to_dict()}


def test_verify_workspace_options_and_progress():
    study = RobotStudy(planar_3r_robot(), radius=0.2, poses=((0.1, 0.2, 0.3),))
    seen: list[tuple[int, int]] = []
    verification = verify_workspace(study, samples=2000, levels=2, seed=5, map_joints=(1, 3),
                                    map_steps=5, progress=lambda d, t: seen.append((d, t)) is None)
    search = find_worst_pose(study, samples=2000, levels=2, seed=5)
    assert verification.workspace.to_dict() == search.to_dict()
    assert verification.accuracy_map.to_dict() == accuracy_map(study, 1, 3, steps=5,
                                                               q=search.worst_q).to_dict()
    fractions = [d / t for d, t in seen]
    assert fractions == sorted(fractions)
    assert seen[-1] == (1000, 1000)
    with pytest.raises(Cancelled):
        verify_workspace(study, samples=2000, levels=2, progress=lambda d, t: d / t < 0.5)


def test_default_samples_and_map_settings():
    assert (DEFAULT_SAMPLES, DEFAULT_SEED, DEFAULT_MAP_STEPS, DEFAULT_MAP_JOINTS) == (100_000, 0, 41, (2, 3))
    assert default_map_joints(6) == (2, 3)
    assert default_map_joints(3) == (2, 3)
    assert default_map_joints(2) == (1, 2)
    with pytest.raises(ValueError, match="at least 2 joints"):
        default_map_joints(1)


# ---- Allocation over the workspace (cutting planes)


def scale_to_survey(study: RobotStudy, settings, *, levels: int, progress=None):
    """A real (simple) allocator: the study's tolerances scaled by the largest factor that passes
    every survey pose at ``levels`` (bisection on exact checks)."""
    base = study.robot.tolerances()

    class Scaled:
        def __init__(self, robot, check):
            self.robot, self.check = robot, check

        def to_dict(self):
            return {"tolerances": {p: [t.lower, t.upper] for p, t in self.robot.tolerances().items()}}

    def robot_at(k):
        return study.robot.with_tolerances({p: t.scaled(k) for p, t in base.items()})

    lo, hi = 0.0, 4.0
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        if check_study(study.with_robot(robot_at(mid)), levels=levels).max_distance <= 0.999 * study.radius:
            lo = mid
        else:
            hi = mid
    robot = robot_at(lo)
    return Scaled(robot, check_study(study.with_robot(robot), levels=levels))


def test_allocation_loop_adds_worst_poses_until_the_workspace_passes():
    robot = planar_3r_robot()
    # A folded survey pose: the arm's reach there is short, so a set fitted to it fails stretched out.
    study = RobotStudy(robot, radius=0.5, poses=((0.3, 2.2, 2.0),))
    result = allocate_over_workspace(study, None, rounds=5, allocator=scale_to_survey, levels=2,
                                     samples=3000, candidates=5, seed=3)
    rounds = result.rounds
    assert len(rounds) >= 2
    assert not rounds[0].passed
    assert rounds[0].poses_added == 0
    assert rounds[0].survey_poses == 1
    assert rounds[1].poses_added >= 1
    assert rounds[1].survey_poses == 1 + rounds[1].poses_added
    assert rounds[0].worst_distance > study.radius
    assert result.passed
    assert rounds[-1].passed
    assert result.workspace.max_distance <= study.radius
    assert len(result.study.poses) > 1
    # Independent confirmation: exact corner checks at random poses all pass with the final set.
    rng = np.random.default_rng(8)
    poses = rng.uniform([-2.0, -2.4, -1.5], [2.0, 2.4, 2.5], (400, 3))
    assert brute_force_corner_distances(result.robot, poses).max() <= study.radius
    # Tighter than round 1's set (the cuts removed the failing poses).
    first = rounds[0].tolerances["a1"]
    assert result.tolerances["a1"].upper < first.upper
    doc = result.to_dict()
    json.dumps(doc, allow_nan=False)
    assert [r["round"] for r in doc["rounds"]] == list(range(1, len(rounds) + 1))
    assert doc["rounds"][0]["tolerances"]["a1"] == [first.lower, first.upper]


def test_allocation_loop_checks_the_survey_poses_of_an_allocator_without_a_check():
    # An allocator that reports only a robot (here: the study's set, far too loose for
    # r = 0.05 mm) is not taken at its word: the survey poses get their own exact check.
    study = RobotStudy(planar_3r_robot(), radius=0.05, poses=((0.3, 2.2, 2.0),))

    class RobotOnly:
        def __init__(self, robot):
            self.robot = robot

    def unchecked(current, settings, *, levels, progress=None):
        return RobotOnly(current.robot)

    seen: list[tuple[int, int]] = []
    result = allocate_over_workspace(study, None, rounds=3, allocator=unchecked, levels=2,
                                     samples=500, candidates=3, seed=1, include_survey=False,
                                     progress=lambda d, t: seen.append((d, t)) is None)
    assert not check_study(study, levels=2).passed
    assert not result.rounds[0].survey_passed
    assert not result.passed
    assert seen[-1] == (1000, 1000)


def test_allocation_loop_refuses_bad_rounds():
    with pytest.raises(ValueError, match="rounds must be a positive integer"):
        allocate_over_workspace(RobotStudy(planar_3r_robot(), radius=1.0), rounds=0,
                                allocator=scale_to_survey)


@pytest.mark.parametrize("method", ["autofix", "allocate"])
def test_allocation_loop_with_core_allocate(method):
    robot = planar_3r_robot()
    study = RobotStudy(robot, radius=0.5, poses=((0.3, 2.2, 2.0),))
    seen: list[tuple[int, int]] = []
    result = allocate_over_workspace(study, AllocationSettings(), rounds=5, method=method, levels=2,
                                     samples=3000, candidates=5, seed=3,
                                     progress=lambda d, t: seen.append((d, t)) is None)
    assert len(result.rounds) < 5   # it stops early, and the progress still reaches the end
    assert seen[-1] == (1000, 1000)
    assert result.method == method
    assert not result.rounds[0].passed  # fitted to the folded survey pose only
    assert result.rounds[0].survey_passed
    assert result.passed
    assert result.rounds[-1].survey_poses > 1
    # The final set holds at exact corner checks of random poses (independent of the search).
    poses = np.random.default_rng(21).uniform([-2.0, -2.4, -1.5], [2.0, 2.4, 2.5], (400, 3))
    assert brute_force_corner_distances(result.robot, poses).max() <= study.radius
    # ... and at every survey pose, the added ones included (exact check of the study).
    assert check_study(result.study, levels=2).passed
    assert result.to_dict()["tolerances"] == {
        p: [t.lower, t.upper] for p, t in result.robot.tolerances().items()}
