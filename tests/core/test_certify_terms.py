"""Each term of the certificate's per-box bound (core/workspace/box_taylor.py) against a brute-force
measurement of what it bounds, on random standard, modified, prismatic and chain robots.

The oracles are finite differences of the (separately tested) analytic Jacobian, dense sampling of
small boxes, and robots on which a term is attained exactly, so that weakening a term (a sign, a
factor, a missing lever arm) makes one of these tests fail.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from robotol.core.io.project import load_project
from robotol.core.model import DHJoint, SerialRobot, Tolerance
from robotol.core.serial.chain import ChainJoint, ChainRobot
from robotol.core.serial.kinematics import parameter_jacobian
from robotol.core.workspace.bounds import corner_max_bound
from robotol.core.workspace.box_taylor import (
    BoxBounder,
    _lagrangian,
    jacobian_second_derivatives,
    merged_columns,
    third_order_constants,
)
from robotol.core.workspace.chain_bounds import chain_bounds, invariant_joints, jacobian_and_derivatives
from tests.core.random_robots import random_robot

NAMES = ("theta", "d", "a", "alpha", "q")


def _robots(rng, count, dof=3):
    for k in range(count):
        convention = ("standard", "modified")[k % 2]
        robot = random_robot(rng, dof, convention, tolerance_names=NAMES, prismatic=True, beta=k % 3 == 0)
        if robot.tolerances():
            yield robot


def test_second_pose_derivatives_of_the_jacobian_match_finite_differences():
    rng = np.random.default_rng(11)
    for robot in _robots(rng, 10):
        bounds = chain_bounds(robot)
        joints = list(range(robot.dof))
        q = rng.uniform(-2, 2, (3, robot.dof))
        jac, djac, d2jac = jacobian_second_derivatives(robot, bounds, q, joints)
        ref_jac, ref_djac = jacobian_and_derivatives(robot, bounds, q, joints)
        assert np.allclose(jac, ref_jac, atol=1e-9)
        assert np.allclose(djac, ref_djac, atol=1e-9)
        for i in joints:
            step = np.zeros(robot.dof)
            h = 1e-5 if robot.joints[i].joint_type == "revolute" else 1e-3
            step[i] = h
            fd = (jacobian_and_derivatives(robot, bounds, q + step, joints)[1]
                  - jacobian_and_derivatives(robot, bounds, q - step, joints)[1]) / (2 * h)
            assert np.allclose(d2jac[:, i], fd, atol=1e-4, rtol=1e-6)


def _third_derivative(robot, bounds, q, dev, i, j, l_):
    """∂_i ∂_j ∂_l (J(q) dev) by a central difference of the analytic second derivatives."""
    h = 1e-4
    step = np.zeros(robot.dof)
    step[l_] = h
    joints = list(range(robot.dof))
    up = jacobian_second_derivatives(robot, bounds, q + step, joints)[2][:, i, j]
    down = jacobian_second_derivatives(robot, bounds, q - step, joints)[2][:, i, j]
    return np.einsum("bxp,p->bx", (up - down) / (2 * h), dev)


def test_third_order_constants_bound_sampled_third_derivatives():
    rng = np.random.default_rng(12)
    for robot in _robots(rng, 4):
        bounds = chain_bounds(robot)
        joints = list(range(robot.dof))
        t = third_order_constants(bounds, joints)
        q = rng.uniform(-3, 3, (3, robot.dof))
        lo = np.array([tol.lower for tol in robot.tolerances().values()])
        hi = np.array([tol.upper for tol in robot.tolerances().values()])
        for i, j, l_ in itertools.product(joints, repeat=3):
            dev = np.where(rng.random(len(lo)) < 0.5, lo, hi)
            measured = np.linalg.norm(_third_derivative(robot, bounds, q, dev, i, j, l_), axis=1).max()
            assert measured <= t[i, j, l_] * (1 + 1e-6) + 1e-9


def _lever_robot(tool_z=0.0, a2_tolerance=True):
    """Two revolute joints; θ1 toleranced, link 1 of 200 mm, link 2 of 150 mm (planar)."""
    joints = (DHJoint(a=200.0, tolerances={"theta": Tolerance(-1e-3, 1e-3)}),
              DHJoint(a=150.0, tolerances={"a": Tolerance(-0.1, 0.1)} if a2_tolerance else {}))
    return SerialRobot("lever", joints, tool=(0.0, 0.0, tool_z))


def test_third_order_constant_is_attained_on_a_planar_arm():
    # J_θ1 = z × (p − o_1) turns with both joints; ∂³/∂q1³ of it has norm ‖p − o_1‖ · m, which at
    # the stretched pose is (200 + 150) × 1e-3: the lever Λ_1 counted in full (a missing or halved
    # lever term fails here).
    robot = _lever_robot(a2_tolerance=False)
    bounds = chain_bounds(robot)
    t = third_order_constants(bounds, [0, 1])
    q = np.zeros((1, 2))
    dev = np.array([1e-3])
    for i, j, l_ in itertools.product((0, 1), repeat=3):
        # joint 2 alone sees only link 2 (150 mm); any joint-1 derivative the whole 350 mm
        measured = np.linalg.norm(_third_derivative(robot, bounds, q, dev, i, j, l_))
        assert 0.98 * t[i, j, l_] < measured <= t[i, j, l_] * (1 + 1e-6)
    # a translation column (a2) turned by both joints: 1 mm/rad³ per mm
    robot = SerialRobot("a2", (DHJoint(a=200.0), DHJoint(a=150.0, tolerances={"a": Tolerance(-0.1, 0.1)})))
    bounds = chain_bounds(robot)
    t = third_order_constants(bounds, [0, 1])
    for i, j, l_ in itertools.product((0, 1), repeat=3):
        measured = np.linalg.norm(_third_derivative(robot, bounds, q, np.array([0.1]), i, j, l_))
        assert 0.98 * t[i, j, l_] < measured <= t[i, j, l_] * (1 + 1e-6)
    # a prismatic joint after a rotation column: 1 mm/rad²·mm⁻¹ per rad of the rotation's tolerance
    slider = SerialRobot("p", (DHJoint(alpha=math.pi / 2, tolerances={"theta": Tolerance(-1e-3, 1e-3)}),
                               DHJoint(joint_type="prismatic", qlim=(100.0, 300.0))))
    bounds = chain_bounds(slider)
    t = third_order_constants(bounds, [0, 1])
    measured = np.linalg.norm(_third_derivative(slider, bounds, np.array([[0.2, 150.0]]),
                                                np.array([1e-3]), 1, 0, 0))
    assert 0.98 * t[1, 0, 0] < measured <= t[1, 0, 0] * (1 + 1e-6)


def test_curvature_constant_is_attained_on_a_planar_arm():
    from robotol.core.workspace.chain_bounds import jacobian_curvature

    robot = _lever_robot(a2_tolerance=False)
    bounds = chain_bounds(robot)
    n = jacobian_curvature(bounds, [0, 1])
    joints = [0, 1]
    d2 = jacobian_second_derivatives(robot, bounds, np.zeros((1, 2)), joints)[2]
    for i, j in itertools.product((0, 1), repeat=2):
        measured = np.linalg.norm(d2[0, i, j] @ np.array([1e-3]))
        assert 0.98 * n[i, j] < measured <= n[i, j] * (1 + 1e-6)
    # a prismatic joint after a rotation column (the Ñ entry "1 if the prismatic acts after it")
    slider = SerialRobot("p", (DHJoint(alpha=math.pi / 2, tolerances={"theta": Tolerance(-1e-3, 1e-3)}),
                               DHJoint(joint_type="prismatic", qlim=(100.0, 300.0))))
    bounds = chain_bounds(slider)
    n = jacobian_curvature(bounds, [0, 1])
    d2 = jacobian_second_derivatives(slider, bounds, np.array([[0.2, 150.0]]), [0, 1])[2]
    measured = np.linalg.norm(d2[0, 0, 1] @ np.array([1e-3]))
    assert 0.98 * n[0, 1] < measured <= n[0, 1] * (1 + 1e-6)


def _prismatic_robot():
    joints = (DHJoint(alpha=math.pi / 2, tolerances={"theta": Tolerance(-1e-3, 1e-3)}),
              DHJoint(joint_type="prismatic", alpha=0.0, qlim=(100.0, 400.0),
                      tolerances={"d": Tolerance(-0.05, 0.05)}),
              DHJoint(a=80.0, tolerances={"alpha": Tolerance(-1e-3, 1e-3)}))
    return SerialRobot("slider", joints)


def test_box_bound_holds_on_dense_samples_of_small_boxes():
    rng = np.random.default_rng(13)
    robots = list(_robots(rng, 8)) + [_prismatic_robot(), _lever_robot(30.0), _chain_robot()]
    for robot in robots:
        lower = np.array([j.qrange[0] for j in robot.joints])
        upper = np.array([j.qrange[1] for j in robot.joints])
        free = list(range(robot.dof))
        bounder = BoxBounder(robot, free)
        b = bounder.bounds
        for _ in range(3):
            revolute = np.array([j.joint_type == "revolute" for j in robot.joints])
            centre = rng.uniform(np.where(revolute, np.maximum(lower, -3), lower),
                                 np.where(revolute, np.minimum(upper, 3), upper))
            span = np.where([j.joint_type == "revolute" for j in robot.joints], 0.15, 20.0)
            half = span * rng.uniform(0.2, 1.0, robot.dof)
            res = bounder.evaluate(centre[None], half[None])
            q = centre + rng.uniform(-1, 1, (300, robot.dof)) * half
            signs = np.array(list(itertools.product((-1, 1), repeat=robot.dof)))[:8]
            q[:len(signs)] = centre + signs * half
            jac = parameter_jacobian(robot, q, list(b.parameters))
            sampled = corner_max_bound(jac, b.centre, b.half).max()
            assert sampled <= res.upper[0] - b.rho2 + 1e-12
            assert res.linear[0] <= sampled + 1e-9 or res.linear[0] <= res.upper[0]


def test_box_bound_excess_is_of_third_order_in_the_width():
    # Shrinking a box about one pose by 2 shrinks the bound's excess over the sampled maximum by
    # more than 2 (second order or better, measured 2.7 with a sampled maximum that itself falls
    # short by O(w²)); a first-order remainder would only halve it.
    robot = load_project("sample:robot-a").main.robot
    free = [1, 2, 3, 4]
    bounder = BoxBounder(robot, free)
    b = bounder.bounds
    q0 = np.array([0.0, -0.3, 0.4, 1.0, -0.8, 0.0])
    rng = np.random.default_rng(14)
    excess = []
    for width in (0.08, 0.04):
        half = np.zeros(6)
        half[free] = width
        res = bounder.evaluate(q0[None], half[None])
        q = q0 + rng.uniform(-1, 1, (1500, 6)) * half
        sampled = corner_max_bound(parameter_jacobian(robot, q, list(b.parameters)), b.centre, b.half).max()
        excess.append(res.upper[0] - b.rho2 - sampled)
    assert excess[1] < excess[0] / 2.4


def test_lagrangian_bound_of_the_box_quadratic_holds_and_is_exact_when_concave():
    rng = np.random.default_rng(15)
    grid = np.array(list(itertools.product(np.linspace(-1, 1, 9), repeat=3)))
    for _ in range(40):
        g = rng.normal(size=3)
        a = rng.normal(size=(3, 3))
        m = 0.5 * (a + a.T) - rng.uniform(0, 3) * np.eye(3)
        bound = _lagrangian(g[None], m[None])[0]
        values = 2 * grid @ g + np.einsum("ni,ij,nj->n", grid, m, grid)
        assert values.max() <= bound + 1e-9
    # concave with the maximiser inside the box: the bound is the maximum
    m = -np.diag([4.0, 5.0, 6.0])
    g = np.array([0.5, -1.0, 0.3])
    x = -np.linalg.solve(m, g)
    exact = 2 * g @ x + x @ m @ x
    assert abs(_lagrangian(g[None], m[None])[0] - exact) < 1e-9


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


def test_taylor_remainder_is_the_measured_third_order_rest_on_a_circle():
    # One joint turning a 350 mm lever: v(t) = J(t) δ is a circle; v − (its second-order Taylor
    # polynomial) has norm m Λ w³ / 6 to leading order, which is ρ₃ (a halved ρ₃ fails here).
    from robotol.core.workspace.box_taylor import taylor_remainder

    robot = _lever_robot(a2_tolerance=False)
    bounds = chain_bounds(robot)
    t3 = third_order_constants(bounds, [0])
    w = 0.1
    jac, djac, d2jac = jacobian_second_derivatives(robot, bounds, np.zeros((1, 2)), [0])
    dev = np.array([1e-3])
    ts = np.linspace(-w, w, 201)
    moved = np.column_stack([ts, np.zeros_like(ts)])
    exact = parameter_jacobian(robot, moved, list(bounds.parameters)) @ dev
    taylor = (jac[0] @ dev)[None] + ts[:, None] * (djac[0, 0] @ dev)[None] \
        + 0.5 * ts[:, None] ** 2 * (d2jac[0, 0, 0] @ dev)[None]
    measured = np.linalg.norm(exact - taylor, axis=1).max()
    rho3 = taylor_remainder(t3, np.array([[w]]))[0]
    assert 0.95 * rho3 < measured <= rho3


def test_corner_terms_bound_the_square_of_the_quadratic_and_are_attained():
    # ‖a + Bt + ½H[t,t]‖² ≤ ‖a‖² + crude + βη + ¼η²; with one joint, a, b and h parallel and
    # t = w all inequalities are equalities (a dropped cubic or quartic term, or a halved
    # gradient term, fails here).
    from robotol.core.workspace.box_taylor import corner_terms

    rng = np.random.default_rng(18)
    e = rng.normal(size=3)
    e /= np.linalg.norm(e)
    a, b, h, w = 0.7 * e, 0.3 * e, 0.2 * e, 0.5
    aa, _g, _bn, _hn, _gt, _mt, crude, rest, _mag = corner_terms(
        a[None, :, None], b[None, None, :, None], h[None, None, None, :, None], np.array([[w]]))
    exact = np.linalg.norm(a + b * w + 0.5 * h * w * w) ** 2
    assert aa[0, 0] + crude[0, 0] + rest[0, 0] == pytest.approx(exact, rel=1e-12)
    for _ in range(30):   # random corners, two joints: the bound holds on a dense grid
        a, bb, hh = rng.normal(size=3), rng.normal(size=(2, 3)), rng.normal(size=(2, 2, 3))
        hh = 0.5 * (hh + hh.transpose(1, 0, 2))
        w = rng.uniform(0.1, 1.0, 2)
        aa, _g, _bn, _hn, _gt, _mt, crude, rest, _mag = corner_terms(
            a[None, :, None], bb[None, :, :, None], hh[None, :, :, :, None], w[None])
        grid = np.array(list(itertools.product(np.linspace(-1, 1, 15), repeat=2))) * w
        p = a + grid @ bb + 0.5 * np.einsum("ni,nj,ijx->nx", grid, grid, hh)
        assert (p ** 2).sum(axis=1).max() <= aa[0, 0] + crude[0, 0] + rest[0, 0] + 1e-12


def test_a_box_of_zero_width_is_bounded_by_its_linear_worst_case_plus_rho2():
    robot = load_project("sample:robot-a").main.robot
    bounder = BoxBounder(robot, [1, 2, 3, 4])
    q = np.array([[0.0, -0.3, 0.4, 1.0, -0.8, 0.0]])
    res = bounder.evaluate(q, np.zeros((1, 6)))
    b = bounder.bounds
    linear = corner_max_bound(parameter_jacobian(robot, q, list(b.parameters)), b.centre, b.half)[0]
    assert res.linear[0] == pytest.approx(linear, rel=1e-12)
    assert res.upper[0] == pytest.approx(linear + b.rho2, rel=1e-12)
    assert res.upper[0] >= linear + b.rho2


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
