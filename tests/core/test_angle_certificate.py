"""The workspace certificate of the tool's rotation-error angle, step by step, against oracles.

Oracles: forward kinematics of the deviated chain with scipy's Rotation for the exact angle, the
kinematics module's orientation Jacobian for the linear angle, and dense sampling of boxes.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from robotol.core.io.project import load_project
from robotol.core.model import DHJoint, SerialRobot, Tolerance
from robotol.core.serial.kinematics import forward, orientation_jacobian
from robotol.core.workspace.bounds import corner_max_bound
from robotol.core.workspace.box_arcs import ArcBoxBounder
from robotol.core.workspace.certificate import certify_workspace
from robotol.core.workspace.chain_bounds import angle_invariant_joints, chain_bounds, rotation_remainder
from tests.core.random_robots import random_robot

ROBOT_A = load_project("sample:robot-a").main.robot
NAMES = ("theta", "d", "a", "alpha", "q")


def _angles(robot: SerialRobot, q: np.ndarray, deviations: dict[str, np.ndarray]) -> np.ndarray:
    """The exact rotation-error angle at poses ``q`` for per-pose deviations (rad)."""
    nominal = forward(robot, q)[:, :3, :3]
    turned = forward(robot, q, deviations)[:, :3, :3]
    return Rotation.from_matrix(np.einsum("kba,kbc->kac", nominal, turned)).magnitude()


def _robots(rng, count):
    out = []
    for k in range(count):
        robot = random_robot(rng, 4, ("standard", "modified")[k % 2], tolerance_names=NAMES,
                             prismatic=True, beta=k % 3 == 0)
        if robot.tolerances():
            out.append(robot)
    return out


def _widened(robot: SerialRobot, angle: float) -> SerialRobot:
    """``robot`` with every rotational tolerance set to ±``angle`` (second order made visible)."""
    rotational = {p: Tolerance(-angle, angle) for p, t in robot.tolerances().items()
                  if not p.startswith(("a", "d")) or p.startswith("alpha")}
    return robot.with_tolerances(rotational)


def test_rotation_remainder_bounds_the_angle_minus_its_linearisation():
    rng = np.random.default_rng(41)
    for robot in [_widened(r, 0.05) for r in _robots(rng, 6)] + [_widened(ROBOT_A, 0.02)]:
        ids = list(robot.tolerances())
        tols = robot.tolerances()
        rho = rotation_remainder(robot)
        q = rng.uniform(-3, 3, (400, robot.dof))
        dev = np.stack([rng.uniform(tols[p].lower, tols[p].upper, len(q)) for p in ids], axis=1)
        dev[:50] = np.where(rng.random((50, len(ids))) < 0.5, [tols[p].lower for p in ids],
                            [tols[p].upper for p in ids])
        exact = _angles(robot, q, {p: dev[:, k] for k, p in enumerate(ids)})
        linear = np.linalg.norm(np.einsum("kxp,kp->kx", orientation_jacobian(robot, q, ids), dev), axis=1)
        assert np.all(np.abs(exact - linear) <= rho + 1e-12)


def test_rotation_remainder_is_nearly_reached_by_two_perpendicular_rotations():
    # exp(a) exp(b) against exp(a + b), a ⟂ b of μ each: the distance is ½ μ² + O(μ³), the bound
    # ¾ e^μ μ²: a remainder at half its value fails here.
    mu = 0.05
    robot = SerialRobot("two-axes", (
        DHJoint(alpha=math.pi / 2, tolerances={"theta": Tolerance(-mu, mu)}),
        DHJoint(a=100.0, tolerances={"theta": Tolerance(-mu, mu)})))
    first = Rotation.from_rotvec([0.0, 0.0, mu])
    axes = orientation_jacobian(robot, np.zeros(2), ["theta1", "theta2"])
    a, b = axes[:, 0] * mu, axes[:, 1] * mu
    product = Rotation.from_rotvec(a) * Rotation.from_rotvec(b)
    distance = (product.inv() * Rotation.from_rotvec(a + b)).magnitude()
    assert np.allclose(a, first.as_rotvec())
    rho = rotation_remainder(robot)
    assert 0.5 * rho < distance <= rho


def test_angle_box_bound_holds_on_dense_samples():
    rng = np.random.default_rng(42)
    for robot in _robots(rng, 8) + [ROBOT_A]:
        lower = np.array([max(j.qrange[0], -3.0) for j in robot.joints])
        upper = np.array([min(j.qrange[1], 3.0) for j in robot.joints])
        bounder = ArcBoxBounder(robot, list(range(robot.dof)), angle=True)
        b = chain_bounds(robot)
        for span in (0.1, 0.7):
            centre = rng.uniform(lower, upper)
            revolute = np.array([j.joint_type == "revolute" for j in robot.joints])
            half = np.where(revolute, span, 40.0 * span) * rng.uniform(0.3, 1.0, robot.dof)
            res = bounder.evaluate(centre[None], half[None])
            q = centre + rng.uniform(-1, 1, (400, robot.dof)) * half
            jac = orientation_jacobian(robot, q, list(b.parameters))
            sampled = corner_max_bound(jac, b.centre, b.half).max()
            assert sampled <= res.upper[0] - bounder.remainder + 1e-15


def test_angle_invariant_joints_really_do_not_change_the_angle():
    rng = np.random.default_rng(43)
    for robot in _robots(rng, 8) + [ROBOT_A, ROBOT_A.with_tolerances({"alpha6": Tolerance(-1e-3, 1e-3)})]:
        ids = list(robot.tolerances())
        tols = robot.tolerances()
        q = rng.uniform(-2, 2, (30, robot.dof))
        dev = {p: rng.choice([tols[p].lower, tols[p].upper], len(q)) for p in ids}
        base = _angles(robot, q, dev)
        for j in angle_invariant_joints(robot):
            moved = q.copy()
            scale = 1.0 if robot.joints[j].joint_type == "revolute" else 50.0
            moved[:, j] += rng.uniform(-1.5, 1.5, len(q)) * scale
            assert np.allclose(_angles(robot, moved, dev), base, atol=1e-11)
    # robot A's tool axis joint 6 turns no toleranced rotation after it; with α6 toleranced it does
    assert 5 in angle_invariant_joints(ROBOT_A)
    assert 5 not in angle_invariant_joints(ROBOT_A.with_tolerances({"alpha6": Tolerance(-1e-3, 1e-3)}))


def test_robot_a_orientation_is_certified_within_two_percent_and_the_bound_is_sound():
    cert = certify_workspace(ROBOT_A, 1.0, levels=2, max_angle=0.0016, search_samples=3000)
    assert cert.angle_verdict == "certified"
    assert cert.worst_angle.max_angle <= cert.angle_bound <= 1.02 * cert.worst_angle.max_angle
    assert cert.angle_boxes > 0
    assert cert.to_dict()["angle_boxes"] == cert.angle_boxes
    # brute force: random poses and corner deviations never turn the tool beyond the bound
    rng = np.random.default_rng(44)
    lower = np.array([j.qrange[0] for j in ROBOT_A.joints])
    upper = np.array([j.qrange[1] for j in ROBOT_A.joints])
    q = rng.uniform(lower, upper, (3000, ROBOT_A.dof))
    tols = ROBOT_A.tolerances()
    dev = {p: rng.choice([t.lower, t.upper], len(q)) for p, t in tols.items()}
    assert _angles(ROBOT_A, q, dev).max() <= cert.angle_bound
    # a limit just below the worst angle found fails, with the pose
    below = certify_workspace(ROBOT_A, 1.0, levels=2, max_angle=0.999 * cert.worst_angle.max_angle,
                              search_samples=3000)
    assert below.angle_verdict == "fails"
    assert below.worst_angle.max_angle > below.angle_limit


def test_a_spent_budget_leaves_the_angle_not_proven_never_failed():
    # 0.00152 rad lies 1.2 % above the worst angle (0.0015013): five boxes cannot settle it
    cert = certify_workspace(ROBOT_A, 1.0, levels=2, max_angle=0.00152, search_samples=3000, budget=5)
    assert cert.angle_verdict == "undecided"
    assert cert.angle_bound > 0.00152 >= cert.worst_angle.max_angle
    assert cert.verdict == "undecided"
    assert "budget" in cert.angle_reason
