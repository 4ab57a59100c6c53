"""The certificate's constants that do not depend on the box (core/workspace/chain_bounds.py,
merged columns and invariant joints) against brute-force measurements, on random standard,
modified, prismatic and chain robots. The per-box bound itself is tested step by step in
tests/core/test_box_arcs.py.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from robotol.core.model import DHJoint, SerialRobot, Tolerance
from robotol.core.serial.chain import ChainJoint, ChainRobot
from robotol.core.serial.kinematics import parameter_jacobian
from robotol.core.workspace.bounds import corner_max_bound
from robotol.core.workspace.box_arcs import merged_columns
from robotol.core.workspace.chain_bounds import chain_bounds, invariant_joints
from tests.core.random_robots import random_robot

NAMES = ("theta", "d", "a", "alpha", "q")


def _robots(rng, count, dof=3):
    for k in range(count):
        convention = ("standard", "modified")[k % 2]
        robot = random_robot(rng, dof, convention, tolerance_names=NAMES, prismatic=True, beta=k % 3 == 0)
        if robot.tolerances():
            yield robot


def _lever_robot(tool_z=0.0, a2_tolerance=True):
    """Two revolute joints; θ1 toleranced, link 1 of 200 mm, link 2 of 150 mm (planar)."""
    joints = (DHJoint(a=200.0, tolerances={"theta": Tolerance(-1e-3, 1e-3)}),
              DHJoint(a=150.0, tolerances={"a": Tolerance(-0.1, 0.1)} if a2_tolerance else {}))
    return SerialRobot("lever", joints, tool=(0.0, 0.0, tool_z))


def _prismatic_robot():
    joints = (DHJoint(alpha=math.pi / 2, tolerances={"theta": Tolerance(-1e-3, 1e-3)}),
              DHJoint(joint_type="prismatic", alpha=0.0, qlim=(100.0, 400.0),
                      tolerances={"d": Tolerance(-0.05, 0.05)}),
              DHJoint(a=80.0, tolerances={"alpha": Tolerance(-1e-3, 1e-3)}))
    return SerialRobot("slider", joints)


def _chain_robot():
    """A URDF-like chain: joint 1 with a toleranced height and zero roll/pitch/yaw, axis z."""
    def joint(xyz, rpy, axis, tol):
        return ChainJoint(tx=xyz[0], ty=xyz[1], tz=xyz[2], roll=rpy[0], pitch=rpy[1], yaw=rpy[2],
                          axis=axis, joint_type="revolute", qlim=(-3.0, 3.0), tolerances=tol)
    j1 = joint((0.0, 0.0, 89.0), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0),
               {"tz": Tolerance(-0.05, 0.05), "yaw": Tolerance(-1e-4, 2e-4), "q": Tolerance(-1e-4, 1e-4)})
    j2 = joint((0.0, 135.0, 0.0), (0.0, math.pi / 2, 0.0), (0.0, 1.0, 0.0), {"ty": Tolerance(-0.05, 0.05),
                                                                           "q": Tolerance(-1e-4, 1e-4)})
    j3 = joint((0.0, -120.0, 425.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), {"tz": Tolerance(-0.05, 0.05)})
    j4 = joint((0.0, 0.0, 392.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), {"q": Tolerance(-1e-4, 1e-4)})
    return ChainRobot("chain", (j1, j2, j3, j4))


def test_merged_columns_are_equal_at_every_pose_and_keep_the_corner_maximum():
    rng = np.random.default_rng(16)
    robots = [_chain_robot(), *list(_robots(rng, 6))]
    for robot in robots:
        b = chain_bounds(robot)
        merged = merged_columns(robot, b)
        q = rng.uniform(-2, 2, (5, robot.dof))
        jac = parameter_jacobian(robot, q, list(b.parameters))
        for c, g in enumerate(merged.group):
            assert np.allclose(jac[:, :, c], jac[:, :, merged.column[g]], atol=1e-9)
        reduced = jac[:, :, list(merged.column)]
        assert np.allclose(corner_max_bound(reduced, merged.centre, merged.half),
                           corner_max_bound(jac, b.centre, b.half), atol=1e-9)
    assert len(merged_columns(robots[0], chain_bounds(robots[0])).column) < len(robots[0].tolerances())


def test_chain_joint_one_behind_zero_rotation_steps_is_invariant_and_really_is():
    from robotol.core.serial.check import scan_pose

    robot = _chain_robot()
    fixed = invariant_joints(robot)
    assert 0 in fixed
    q = np.array([0.3, -0.7, 1.1, 0.4])
    for i in fixed:
        moved = q.copy()
        moved[i] += 1.7
        a = scan_pose(robot, q, 1.0, levels=2, keep_distances=True).distances
        b = scan_pose(robot, moved, 1.0, levels=2, keep_distances=True).distances
        assert np.allclose(a, b, atol=1e-9)


def test_meet_in_the_middle_corner_max_beyond_the_corner_limit_matches_brute_force(monkeypatch):
    import robotol.core.workspace.bounds as bounds_module
    from robotol.core.workspace.bounds import MAX_CORNER_PARAMETERS, corner_signs

    rng = np.random.default_rng(17)
    n_param = MAX_CORNER_PARAMETERS + 2
    jac = rng.normal(size=(2, 3, n_param))
    centre = rng.normal(size=n_param) * 0.01
    half = rng.uniform(0.01, 0.1, n_param)
    points = (centre + corner_signs(n_param) * half) @ np.transpose(jac, (0, 2, 1))  # (2, 2^P, 3)
    brute = np.linalg.norm(points, axis=2).max(axis=1)
    monkeypatch.setattr(bounds_module, "CORNER_BLOCK_ELEMENTS", 1 << 12)   # slices of both halves
    assert np.allclose(corner_max_bound(jac, centre, half), brute, rtol=1e-12)


def test_rho2_counts_the_deviation_of_a_translation_in_the_lever():
    # α1 turns a point that only a deviation of d2 puts off the axis (nominal d2 = 0): the α1-α1
    # curvature term's lever is that deviation alone, ρ₂ = m_α m_d + ½ m_α² Λ with Λ = m_d. The
    # exact remainder |δd|·2 sin(|α|/2) reaches 0.149 here; without the deviation in the lever
    # (or with it subtracted) ρ₂ would fall below it.
    from robotol.core.serial.kinematics import tool_position

    joints = (DHJoint(tolerances={"alpha": Tolerance(-0.3, 0.3)}),
              DHJoint(tolerances={"d": Tolerance(-0.5, 0.5)}))
    robot = SerialRobot("lever-of-a-deviation", joints)
    rho2 = chain_bounds(robot).rho2
    ids = list(robot.tolerances())
    q = np.zeros((1, 2))
    worst = 0.0
    for alpha, d in itertools.product(np.linspace(-0.3, 0.3, 13), (-0.5, 0.5)):
        dev = np.array([alpha, d])
        deviated = tool_position(robot, q, dict(zip(ids, dev[:, None], strict=True)))[0]
        exact = deviated - tool_position(robot, q)[0]
        linear = parameter_jacobian(robot, q, ids)[0] @ dev
        worst = max(worst, float(np.linalg.norm(exact - linear)))
    assert 0.14 < worst <= rho2 < 0.18


@pytest.mark.parametrize(("a2", "tool"), [(500.0, 0.0), (400.0, 100.0)], ids=["link", "tool"])
def test_rho2_is_reached_by_two_rotations_of_a_stretched_planar_arm(a2, tool):
    """Two parallel rotations δ1 = δ2 = δ of a stretched arm reaching 500 + 500 mm (link 2 of
    ``a2`` and a tool offset of ``tool`` along it): the tip's second-order error is ½·500 δ² (link 1
    turned δ) + ½·500 (2δ)² (link 2 and tool turned 2δ) = 1,250 δ², both along the arm. That is
    ½ mᵀ H m with H = [[1000, 500], [500, 500]]: ρ₂'s rotation–rotation terms and its levers,
    the tool's included, are reached, and no smaller factor of them would hold."""
    from robotol.core.serial.kinematics import tool_position

    delta = 2e-3
    joints = (DHJoint(a=500.0, qlim=(-1.0, 1.0), tolerances={"q": Tolerance(-delta, delta)}),
              DHJoint(a=a2, qlim=(-1.0, 1.0), tolerances={"q": Tolerance(-delta, delta)}))
    robot = SerialRobot("stretched", joints, tool=(tool, 0.0, 0.0))
    bounds = chain_bounds(robot)
    q = np.zeros(2)
    jac = parameter_jacobian(robot, q[None], list(bounds.parameters))[0]
    worst = 0.0
    for signs in itertools.product((-1.0, 1.0), repeat=2):
        d = np.array(signs) * delta  # a joint variable's deviation adds to the joint variable
        defect = tool_position(robot, q + d) - tool_position(robot, q) - jac @ d
        worst = max(worst, float(np.linalg.norm(defect)))
    assert worst == pytest.approx(1250.0 * delta ** 2, rel=1e-3)
    assert worst <= bounds.rho2 <= 1.001 * worst
