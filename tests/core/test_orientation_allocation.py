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

from robotol.core.allocation import allocate, optimise_group, parameter_bounds, surrogate_worst_case
from robotol.core.allocation_problem import check_tolerances
from robotol.core.check import check_study
from robotol.core.cost import cost_coefficients
from robotol.core.io.project import load_sample
from robotol.core.kinematics import orientation_jacobian, parameter_jacobian
from robotol.core.model import AllocationSettings, RobotStudy
from robotol.core.similarity import transfer
from robotol.core.workspace_allocation import allocate_over_workspace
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
    from robotol.core.allocation import AllocationError

    with pytest.raises(AllocationError, match="orientation limit"):
        allocate(replace(ROBOT_A, max_angle=1e-6))
