"""Forward kinematics and Jacobians against hand computation, a naive second implementation
and finite differences."""

import math

import numpy as np
import pytest

from robotol.core.io.project import load_sample
from robotol.core.serial.conventions import convert, to_modified, to_standard
from robotol.core.serial.kinematics import forward, geometric_jacobian, parameter_jacobian, tool_position
from tests.core.random_robots import naive_tool_point, random_robot

ROBOT_A = load_sample("robot-a").main.robot


def test_robot_a_hand_computed_poses():
    # q = 0: a1 along x to (75, 0, 335), a2 and a3 along x, d4 up, d6 up -> (435, 0, 710).
    assert tool_position(ROBOT_A, np.zeros(6)) == pytest.approx([435.0, 0.0, 710.0], abs=1e-9)
    # Turning the base by 90° swings that point onto the y axis.
    q = [math.pi / 2, 0, 0, 0, 0, 0]
    assert tool_position(ROBOT_A, q) == pytest.approx([0.0, 435.0, 710.0], abs=1e-9)
    # Shoulder q2 = 90° lifts the upper arm: a2 and a3 point up, d4 and d6 point along -x.
    q = [0, math.pi / 2, 0, 0, 0, 0]
    assert tool_position(ROBOT_A, q) == pytest.approx([75 - 295 - 80, 0.0, 335 + 270 + 90], abs=1e-9)


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_fk_matches_naive_implementation_on_random_robots(convention):
    rng = np.random.default_rng(1)
    for _ in range(25):
        robot = random_robot(rng, int(rng.integers(1, 8)), convention, beta=True)
        q = rng.uniform(-3, 3, robot.dof)
        dev = {pid: rng.uniform(tol.lower, tol.upper) for pid, tol in robot.tolerances().items()}
        assert tool_position(robot, q, dev) == pytest.approx(naive_tool_point(robot, q, dev), abs=1e-9)


def test_fk_batches_over_any_shape():
    rng = np.random.default_rng(2)
    robot = random_robot(rng, 5)
    q = rng.uniform(-2, 2, (4, 3, 5))
    batched = tool_position(robot, q)
    assert batched.shape == (4, 3, 3)
    assert batched[2, 1] == pytest.approx(naive_tool_point(robot, q[2, 1]), abs=1e-9)
    assert forward(robot, q).shape == (4, 3, 4, 4)


def test_fk_rejects_bad_pose_shape():
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 6\)"):
        tool_position(ROBOT_A, [0, 0, 0])
    with pytest.raises(ValueError, match="NaN"):
        tool_position(ROBOT_A, [0, 0, math.nan, 0, 0, 0])


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_parameter_jacobian_matches_finite_differences(convention):
    rng = np.random.default_rng(3)
    for _ in range(10):
        robot = random_robot(rng, 6, convention, beta=True)
        q = rng.uniform(-2, 2, 6)
        ids = robot.parameter_ids()
        jac = parameter_jacobian(robot, q, ids)
        h = 1e-6
        for c, pid in enumerate(ids):
            fd = (tool_position(robot, q, {pid: h}) - tool_position(robot, q, {pid: -h})) / (2 * h)
            assert jac[:, c] == pytest.approx(fd, abs=1e-5 * max(1.0, np.abs(fd).max())), pid


def test_geometric_jacobian_matches_finite_differences_and_angular_velocity():
    rng = np.random.default_rng(4)
    robot = random_robot(rng, 6, "standard")
    q = rng.uniform(-2, 2, 6)
    jac = geometric_jacobian(robot, q)
    h = 1e-6
    for i in range(6):
        dq = np.zeros(6)
        dq[i] = h
        fd = (tool_position(robot, q + dq) - tool_position(robot, q - dq)) / (2 * h)
        assert jac[:3, i] == pytest.approx(fd, abs=1e-5 * max(1, np.abs(fd).max()))
        r_plus, r_minus = forward(robot, q + dq)[:3, :3], forward(robot, q - dq)[:3, :3]
        skew = (r_plus - r_minus) / (2 * h) @ forward(robot, q)[:3, :3].T
        omega = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
        assert jac[3:, i] == pytest.approx(omega, abs=1e-5)


def test_batched_jacobian_equals_per_pose():
    q = np.random.default_rng(5).uniform(-1, 1, (7, 6))
    batched = parameter_jacobian(ROBOT_A, q, ["d1", "a2", "q3"])
    for k in range(7):
        assert batched[k] == pytest.approx(parameter_jacobian(ROBOT_A, q[k], ["d1", "a2", "q3"]))


@pytest.mark.parametrize("start", ["standard", "modified"])
def test_convention_conversion_keeps_kinematics_and_tolerances(start):
    rng = np.random.default_rng(6)
    for _ in range(10):
        robot = random_robot(rng, 6, start, tolerance_names=("d", "q", "theta"))
        other = convert(robot, "modified" if start == "standard" else "standard")
        assert other.convention != robot.convention
        back = convert(other, start)
        for q in rng.uniform(-2, 2, (5, 6)):
            assert tool_position(other, q) == pytest.approx(tool_position(robot, q), abs=1e-9)
            assert forward(other, q) == pytest.approx(forward(robot, q), abs=1e-9)
            assert tool_position(back, q) == pytest.approx(tool_position(robot, q), abs=1e-9)
        assert set(other.tolerances()) == set(robot.tolerances())


def test_conversion_moves_link_tolerances_to_the_next_row():
    modified = to_modified(ROBOT_A)
    assert set(modified.tolerances()) == {"q1", "d1", "a2", "q2", "a3", "q3", "a4", "q4", "d4",
                                          "q5", "q6", "d6"}
    q = [0.3, 0.2, -0.4, 0.1, 0.5, 0.2]
    dev = {"a1": 0.1, "d4": -0.05}
    moved = {"a2": 0.1, "d4": -0.05}
    assert tool_position(modified, q, moved) == pytest.approx(tool_position(ROBOT_A, q, dev), abs=1e-9)
    assert to_standard(modified).tolerances() == ROBOT_A.tolerances()


def test_conversion_refuses_what_it_cannot_keep():
    with pytest.raises(ValueError, match="Hayati beta"):
        to_modified(ROBOT_A.with_nominal({"beta2": 0.01}))
    with pytest.raises(ValueError, match="a6 would move into the fixed flange"):
        to_modified(ROBOT_A.with_tolerances({"a6": (-0.1, 0.1)}))
