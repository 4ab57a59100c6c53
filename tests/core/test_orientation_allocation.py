"""Allocation, auto-fix and the workspace search with an orientation limit (issue 19 item 3).

Oracles: the exact check (both limits) of the allocated sets, SciPy's SLSQP on the same group
problem, a brute force over the corners of the linear rotation model, and exact checks of
random poses for the workspace search. Without a limit nothing changes (the other tests).
"""

from __future__ import annotations

import itertools
import json
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from robotol.core.allocation.cost import cost_coefficients
from robotol.core.allocation.first_allocation import (
    allocate,
    autofix,
    optimise_group,
    parameter_bounds,
    surrogate_worst_case,
)
from robotol.core.allocation.problem import check_tolerances
from robotol.core.allocation.workspace_allocation import allocate_over_workspace
from robotol.core.io.project import load_sample
from robotol.core.model import AllocationSettings, RobotStudy, parse_parameter_id
from robotol.core.serial.check import check_study, scan_pose
from robotol.core.serial.contributions import angle_contributions_over_poses, angle_one_at_a_time
from robotol.core.serial.kinematics import forward, orientation_jacobian, parameter_jacobian
from robotol.core.serial.linear_bounds import linear_bounds
from robotol.core.similarity.transfer import transfer
from robotol.core.workspace.bounds import joint_ranges
from robotol.core.workspace.certificate import certify_workspace, rotation_bound
from robotol.core.workspace.scope import ORIENTATION_SEARCHED, workspace_verdict_line
from robotol.core.workspace.search import accuracy_map, find_worst_pose
from tests.core.test_workspace import planar_3r_robot

ROBOT_A = load_sample("robot-a").main


@pytest.fixture(scope="module")
def unlimited():
    """Robot A's allocation without a limit, and the largest angle of its set (rad)."""
    result = allocate(ROBOT_A)
    angle = check_study(replace(ROBOT_A.with_robot(result.robot), max_angle=3.0)).max_angle
    return result, angle


@pytest.fixture(scope="module")
def limited(unlimited):
    """Robot A with a binding limit: 0.8 of the angle its unlimited allocation turns by."""
    study = replace(ROBOT_A, max_angle=0.8 * unlimited[1])
    return study, allocate(study)


# ---- 1. the limit survives every rebuilt study


def test_check_tolerances_keeps_the_study_limit_unless_told():
    study = replace(ROBOT_A, max_angle=0.01)
    tolerances = ROBOT_A.robot.tolerances()
    assert check_tolerances(study, tolerances, levels=2, max_combinations=10**6).angle_limit == 0.01
    assert check_tolerances(study, tolerances, 0.5, levels=2, max_combinations=10**6,
                            max_angle=0.004).angle_limit == 0.004
    assert check_tolerances(study, tolerances, levels=2, max_combinations=10**6,
                            max_angle=None).angle_limit is None


def test_workspace_allocation_loop_keeps_the_limit():
    seen = []

    class Same:
        def __init__(self, robot):
            self.robot = robot

    def spy(current, settings, *, levels, progress=None):
        seen.append(current.max_angle)
        return Same(current.robot)

    study = RobotStudy(planar_3r_robot(), radius=0.05, poses=((0.3, 2.2, 2.0),), max_angle=0.0009)
    result = allocate_over_workspace(study, None, rounds=2, allocator=spy, levels=2, samples=300,
                                     candidates=3, seed=1)
    assert len(seen) == 2
    assert set(seen) == {0.0009}
    assert result.study.max_angle == 0.0009


def test_transfer_checks_the_target_against_its_limit():
    sample = ROBOT_A
    target = replace(load_sample("robot-b").main, max_angle=0.0005)
    result = transfer(sample, target, levels=2, autofix=False)
    assert result.study.max_angle == 0.0005
    assert result.check.angle_limit == 0.0005
    # the first approximation turns the tool by more than that: the verdict says FAIL
    assert result.check.max_angle > 0.0005
    assert not result.check.passed
    assert result.working.verdict == "FAIL"


# ---- 2. the first allocation


def test_allocation_meets_a_binding_limit_by_the_exact_check(unlimited, limited):
    study, result = limited
    free, angle = unlimited
    assert result.check.angle_limit == study.max_angle
    assert result.passed
    assert result.check.max_distance <= study.radius
    assert result.check.max_angle <= study.max_angle
    # the oracle: an independent exact check of the allocated set against both limits
    again = check_study(study.with_robot(result.robot), levels=3)
    assert again.passed
    assert again.outside == 0
    assert again.max_angle == result.check.max_angle
    # it binds: the joints come out tighter and the set costs more than without the limit
    assert result.cost > free.cost
    assert result.check.max_angle < angle
    # Robot A's links are lengths only: they cannot turn the tool and leave the joints the whole limit
    assert result.link_group.angle_share is None
    assert result.joint_group.angle_share == study.max_angle
    doc = result.to_dict()
    json.dumps(doc, allow_nan=False)
    assert doc["max_angle"] == result.check.max_angle
    assert doc["angle_limit"] == study.max_angle
    assert doc["groups"]["joint"]["max_angle"] == result.joint_group.max_angle
    assert doc["groups"]["joint"]["surrogate_angle_max"] == pytest.approx(study.max_angle, rel=1e-6)
    assert doc["groups"]["link"]["max_angle"] is None


def test_no_limit_leaves_the_allocation_as_it_was(unlimited):
    result, _ = unlimited
    assert result.check.angle_limit is None
    assert result.check.max_angle is None
    assert result.joint_group.optimum.angle_constraint is None
    doc = result.to_dict()
    assert doc["max_angle"] is None
    assert doc["groups"]["joint"]["surrogate_angle_max"] is None


def joint_problem(study):
    robot = study.robot
    ids = [f"q{i}" for i in range(1, robot.dof + 1)]
    poses = np.array(study.poses)
    settings = AllocationSettings()
    return (parameter_jacobian(robot, poses, ids), orientation_jacobian(robot, poses, ids),
            cost_coefficients(robot, ids, settings), [parameter_bounds(robot, p, settings) for p in ids])


def test_grg_optimum_with_the_angle_rows_matches_slsqp(limited):
    """SciPy's SLSQP on the same convex problem finds the same optimum (cost to 1e-6 relative)."""
    study, _ = limited
    jac, turn, b, bounds = joint_problem(study)
    share = study.radius * (1 - AllocationSettings().link_share)
    grg = optimise_group(jac, b, bounds, share, angle_jacobians=turn, angle_share=study.max_angle)
    slsqp = optimise_group(jac, b, bounds, share, angle_jacobians=turn, angle_share=study.max_angle,
                           method="slsqp")
    assert grg.result.success
    assert slsqp.result.success
    assert grg.cost == pytest.approx(slsqp.cost, rel=1e-6)
    # both constraints hold at the optimum, and the angle one is active (it binds)
    assert np.max(grg.constraint) <= share * (1 + 1e-8)
    assert np.max(grg.angle_constraint) <= study.max_angle * (1 + 1e-8)
    assert np.max(grg.angle_constraint) == pytest.approx(study.max_angle, rel=1e-6)
    assert np.allclose(grg.angle_constraint, surrogate_worst_case(turn, grg.half_widths))
    # without the angle rows the optimum is cheaper and breaks the limit
    free = optimise_group(jac, b, bounds, share)
    assert free.cost < grg.cost
    assert np.max(surrogate_worst_case(turn, free.half_widths)) > study.max_angle


def test_surrogate_angle_bounds_the_linear_rotation_over_the_corners(limited):
    """Brute force: max over the 2^6 corners of ‖J_ω δ‖ never exceeds ‖ |J_ω| h ‖."""
    study, result = limited
    _, turn, _, _ = joint_problem(study)
    h = result.joint_group.optimum.half_widths
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=len(h))))
    corners = np.linalg.norm(np.einsum("pai,ci->pca", turn, signs * h), axis=-1).max(axis=1)
    assert np.all(corners <= surrogate_worst_case(turn, h) * (1 + 1e-12))


def test_a_limit_the_tightest_bounds_cannot_meet_is_refused():
    from robotol.core.allocation.first_allocation import AllocationError

    with pytest.raises(AllocationError, match="orientation limit"):
        allocate(replace(ROBOT_A, max_angle=1e-6))


# ---- 3. the auto-fix


def brute_angle_one_at_a_time(robot, q, ids):
    """Rotation angle (scipy) of the tool frame with each parameter alone at either limit (the oracle)."""
    nominal = forward(robot, q)[:3, :3]
    out = []
    for pid in ids:
        tol = robot.tolerance(pid)
        angles = [Rotation.from_matrix(nominal.T @ forward(robot, q, {pid: v})[:3, :3]).magnitude()
                  for v in (tol.lower, tol.upper)]
        out.append(max(angles))
    return np.array(out)


def test_angle_one_at_a_time_against_scipy_rotations():
    robot = ROBOT_A.robot.with_tolerances({"alpha2": (-0.001, 0.0004), "theta3": (-0.0002, 0.0003)})
    ids = list(robot.tolerances())
    for q in ROBOT_A.poses[:4]:
        ours = angle_one_at_a_time(robot, q, ids)
        assert np.allclose(ours, brute_angle_one_at_a_time(robot, q, ids), atol=1e-13, rtol=0)
        lengths = [k for k, pid in enumerate(ids) if parse_parameter_id(pid)[0] in ("a", "d")]
        assert np.all(ours[lengths] == 0.0)  # lengths do not turn the tool
    assert np.allclose(angle_contributions_over_poses(robot, ROBOT_A.poses[:4]),
                       np.max([brute_angle_one_at_a_time(robot, q, ids) for q in ROBOT_A.poses[:4]], axis=0))


def assert_narrowed_by_angle_contribution(study, result, settings):
    """Every narrowing step changed the parameter(s) of largest angle contribution at its failing poses."""
    robot = study.robot
    steps = result.steps
    narrowed = [s for s in steps if s.action == "narrow"]
    assert narrowed
    for before, step in zip(steps, steps[1:], strict=False):
        if step.action != "narrow":
            continue
        assert before.max_distance <= study.radius  # the poses failed on the angle only
        current = robot.with_tolerances(before.tolerances, clear=True)
        failing = [p.q for p in check_study(replace(study, robot=current), levels=2).poses if p.outside_angle]
        ids = list(before.tolerances)
        oracle = np.max([brute_angle_one_at_a_time(current, q, ids) for q in failing], axis=0)
        links = [k for k, pid in enumerate(ids) if not pid.startswith("q") and oracle[k] > 0]
        pool = links or [k for k, pid in enumerate(ids) if pid.startswith("q")]
        top = ids[max(pool, key=lambda k: oracle[k])]
        assert top in step.changed
        assert all(ids[k] in [ids[j] for j in pool] for k in [ids.index(p) for p in step.changed])


@pytest.mark.parametrize("encoders", [(), (16000, 20000, 2**17)])
def test_autofix_of_an_angle_failure_narrows_the_joints_that_turn_the_tool(encoders):
    study = replace(ROBOT_A, poses=ROBOT_A.poses[:4])
    limit = 0.75 * check_study(replace(study, max_angle=3.0), levels=2).max_angle
    study = replace(study, max_angle=limit)
    assert not check_study(study, levels=2).passed
    assert check_study(replace(study, max_angle=None), levels=2).passed  # only the angle fails
    settings = AllocationSettings(encoder_counts=encoders)
    result = autofix(study, settings, levels=2, margin=0.02)
    assert result.passed
    again = check_study(study.with_robot(result.robot), levels=2)  # the oracle: both limits
    assert again.passed
    loosened = [s for s in result.steps if s.action == "loosen" and s.tolerances == result.tolerances]
    if loosened:  # the loosening stops inside both targets, (1 - margin) of each limit
        assert again.max_angle <= 0.98 * limit * (1 + 1e-12)
        assert again.max_distance <= 0.98 * study.radius
        assert max(again.max_angle / (0.98 * limit), again.max_distance / 0.98) >= 1 - 0.006
    else:
        assert result.tolerances == [s for s in result.steps if s.action == "narrow"][-1].tolerances
    assert_narrowed_by_angle_contribution(study, result, settings)
    # the lengths were never narrowed (they do not turn the tool) and the joints came down
    for pid in ("d1", "a2"):
        assert all(s.tolerances[pid] == ROBOT_A.robot.tolerance(pid)
                   for s in result.steps if s.action == "narrow")
    doc = result.to_dict()
    json.dumps(doc, allow_nan=False)
    assert doc["max_angle"] == result.check.max_angle
    assert doc["angle_limit"] == limit
    assert doc["steps"][0]["max_angle"] == result.steps[0].max_angle
    assert "rad (limit" in result.message


def test_autofix_narrows_an_angular_link_tolerance_before_the_joints():
    robot = ROBOT_A.robot.with_tolerances({"alpha2": (-0.002, 0.002), "alpha4": (-0.0005, 0.0005)})
    study = RobotStudy(robot, ROBOT_A.radius * 3, ROBOT_A.poses[:3])
    limit = 0.8 * check_study(replace(study, max_angle=3.0), levels=2).max_angle
    study = replace(study, max_angle=limit)
    result = autofix(study, levels=2, loosen=False)
    assert result.passed
    assert check_study(study.with_robot(result.robot), levels=2).passed
    first = next(s for s in result.steps if s.action == "narrow")
    assert first.changed == ("alpha2",)
    assert_narrowed_by_angle_contribution(study, result, AllocationSettings())
    # the joints kept their values while alpha2 could still come down by one step
    assert result.robot.tolerance("alpha2").half_width < 0.002


def test_autofix_that_cannot_meet_the_limit_says_so():
    study = replace(ROBOT_A, poses=ROBOT_A.poses[:2], max_angle=1e-7)
    result = autofix(study, AllocationSettings(divisions=4), levels=2)
    assert not result.passed
    assert "orientation limit" in result.message


# ---- 4. the workspace search, the map and the certificate


@pytest.fixture(scope="module")
def random_pose_checks():
    """2,000 random poses of robot A's joint ranges checked exactly at 2 levels (the oracle)."""
    lower, upper = joint_ranges(ROBOT_A.robot)
    poses = np.random.default_rng(2026).uniform(lower, upper, (2000, ROBOT_A.robot.dof))
    return [scan_pose(ROBOT_A.robot, q, ROBOT_A.radius, levels=2, max_angle=0.0014) for q in poses]


def test_workspace_search_finds_an_angle_at_least_as_large_as_a_dense_random_sample(random_pose_checks):
    study = replace(ROBOT_A, max_angle=0.0014)
    found = find_worst_pose(study, samples=5_000, levels=2, seed=11)  # beats 2,000 exact checks
    sampled = max(c.max_angle for c in random_pose_checks)
    assert found.angle_limit == 0.0014
    assert found.max_angle >= sampled * (1 - 1e-12)
    # it is a real pose, checked exactly (again, independently of the search)
    again = scan_pose(ROBOT_A.robot, found.worst_angle.q, study.radius, levels=2, max_angle=0.0014)
    assert again.max_angle == pytest.approx(found.max_angle, rel=1e-12)
    # the verdict: the limit is below the angle found, so the search fails and names the poses
    assert not found.passed
    assert found.worst_angle.q in found.failing_poses()
    doc = found.to_dict()
    json.dumps(doc, allow_nan=False)
    assert doc["max_angle"] == found.max_angle
    assert doc["worst_angle"]["q"] == list(found.worst_angle.q)
    assert doc["worst"]["max_angle"] == found.worst.max_angle
    # the worst pose is the one of the largest normalised score among the candidates
    score = [max(c.max_distance / study.radius, c.max_angle / 0.0014) for c in found.candidates]
    assert score[0] == max(score)


def test_workspace_search_without_a_limit_reports_no_angle():
    found = find_worst_pose(ROBOT_A, samples=500, levels=2, seed=1, refine=0)
    assert found.angle_limit is None
    assert found.max_angle is None
    assert found.worst_angle is None
    assert found.worst_distance is None
    assert all(c.max_angle is None for c in found.candidates)


def test_accuracy_map_angle_grid_is_the_linear_rotation_bound():
    """Oracle: check.linear_bounds().angle_worst_case (triangle bound from its own Jacobian) per cell."""
    study = replace(ROBOT_A, max_angle=0.0014)
    amap = accuracy_map(study, 2, 3, steps=4, bound="worst_case")
    assert amap.angle_limit == 0.0014
    base = np.array(amap.fixed_q)
    for i, y in enumerate(amap.y_values):
        for j, x in enumerate(amap.x_values):
            q = base.copy()
            q[1], q[2] = x, y
            assert amap.angle_grid[i, j] == pytest.approx(linear_bounds(ROBOT_A.robot, q).angle_worst_case,
                                                          rel=1e-12)
    doc = amap.to_dict()
    assert doc["max_angle"] == amap.max_angle
    assert doc["exceeding_angle_cells"] == int(np.count_nonzero(amap.angle_grid > 0.0014))
    plain = accuracy_map(ROBOT_A, 2, 3, steps=4, bound="worst_case")
    assert plain.angle_grid is None
    assert np.array_equal(plain.error_grid, amap.error_grid)


def test_rotation_bound_holds_at_random_poses_and_deviations():
    """Brute force: the rotation angle of random deviations in the box at random poses never
    exceeds Σ max(|lower|, |upper|) over the rotational tolerances."""
    rng = np.random.default_rng(4)
    robot = ROBOT_A.robot.with_tolerances({"alpha2": (-0.001, 0.0004), "theta5": (-0.0003, 0.0002)})
    bound = rotation_bound(robot)
    tolerances = robot.tolerances()
    rotational = [pid for pid in tolerances if parse_parameter_id(pid)[0] not in ("a", "d")]
    assert bound == pytest.approx(sum(max(-tolerances[p].lower, tolerances[p].upper) for p in rotational))
    lower, upper = joint_ranges(robot)
    q = rng.uniform(lower, upper, (4000, robot.dof))
    deviations = {pid: rng.choice([t.lower, t.upper], 4000) * rng.uniform(0.9, 1.0, 4000)
                  for pid, t in tolerances.items()}
    nominal = forward(robot, q)[:, :3, :3]
    turned = forward(robot, q, deviations)[:, :3, :3]
    angles = Rotation.from_matrix(np.einsum("kba,kbc->kac", nominal, turned)).magnitude()
    assert angles.max() <= bound
    assert angles.max() > 0.5 * bound  # not vacuous


def test_certificate_covers_the_orientation_only_as_far_as_it_proves():
    robot = planar_3r_robot()
    bound = rotation_bound(robot)  # the joint tolerances of q1 and q3
    roomy = certify_workspace(robot, 1.0, levels=2, budget=20_000, search_samples=500, refine=20,
                              max_angle=1.5 * bound)
    assert roomy.angle_verdict == "certified"
    assert roomy.angle_bound == pytest.approx(bound)
    assert roomy.verdict == roomy.position_verdict
    line = workspace_verdict_line(roomy)
    assert "orientation CERTIFIED" in line
    # a planar arm's axes are parallel: its rotation error is Σ δ exactly, reached at the corners
    tight = certify_workspace(robot, 1.0, levels=2, budget=20_000, search_samples=500, refine=20,
                              max_angle=0.9 * bound)
    assert tight.angle_verdict == "fails"
    assert tight.verdict == "fails"
    assert tight.worst_angle.max_angle == pytest.approx(bound, rel=1e-9)
    assert tight.failing_q == tight.worst_angle.q or tight.position_verdict == "fails"
    assert "orientation FAILS" in workspace_verdict_line(tight)
    doc = tight.to_dict()
    json.dumps(doc, allow_nan=False)
    assert doc["angle_verdict"] == "fails"
    assert doc["worst_angle"]["angle"] == tight.worst_angle.max_angle
    none = certify_workspace(robot, 1.0, levels=2, budget=20_000, search_samples=500, refine=20)
    assert none.angle_verdict is None
    assert "orientation" not in workspace_verdict_line(none)


def test_certificate_that_cannot_prove_the_angle_says_its_scope():
    """A limit just above robot A's largest angle, with 3 boxes of budget: UNDECIDED, scope named.

    Robot A's axes are not parallel, so the largest angle stays below the sum of the rotation
    tolerances; proving a limit 0.1 % above it takes the angle's branch and bound more boxes
    than the budget gives.
    """
    robot = ROBOT_A.robot
    bound = rotation_bound(robot)
    first = certify_workspace(robot, 5.0, levels=2, budget=3, search_samples=2_000, refine=20,
                              max_angle=bound)
    found = first.worst_angle.max_angle
    assert found < 0.99 * bound  # no pose reaches the sum of the tolerances
    cert = certify_workspace(robot, 5.0, levels=2, budget=3, search_samples=2_000, refine=20,
                             max_angle=1.001 * found)
    assert cert.worst_angle.max_angle <= 1.001 * found
    assert cert.angle_verdict == "undecided"
    assert cert.verdict != "certified"
    assert found <= cert.angle_bound <= bound
    assert ORIENTATION_SEARCHED in workspace_verdict_line(cert)
