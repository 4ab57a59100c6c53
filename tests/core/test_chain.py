"""Chain robots (URDF-style joints): conversion from D-H, FK, exact check against brute force."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from robotol.core.io.project import load_sample, project_from_dict, project_to_dict
from robotol.core.model import RobotStudy, Tolerance
from robotol.core.serial.chain import URDF_ORDER, ChainJoint, ChainRobot, dh_to_chain
from robotol.core.serial.check import check_study, combination_grid, scan_pose
from robotol.core.serial.kinematics import forward, geometric_jacobian, parameter_jacobian
from robotol.core.serial.linear_bounds import linear_bounds
from robotol.core.serial.monte_carlo import monte_carlo
from tests.core.random_robots import random_robot


def plain_chain_transform(robot: ChainRobot, q, deviations: dict[str, float] | None = None) -> np.ndarray:
    """World←tool by a plain 4×4 product of each joint's factors (Rodrigues for the axis)."""
    dev = deviations or {}
    t = np.eye(4) if robot.base is None else np.array(robot.base)
    for i, (joint, qi) in enumerate(zip(robot.joints, q, strict=True), start=1):
        for name in joint.order:
            value = (qi if name == "q" else getattr(joint, name)) + dev.get(f"{name}{i}", 0.0)
            m = np.eye(4)
            if name in ("tx", "ty", "tz"):
                m[("tx", "ty", "tz").index(name), 3] = value
            elif name != "q":
                axis = np.eye(3)[("roll", "pitch", "yaw").index(name)]
                m[:3, :3] = Rotation.from_rotvec(value * axis).as_matrix()
            elif joint.joint_type == "revolute":
                m[:3, :3] = Rotation.from_rotvec(value * np.array(joint.axis)).as_matrix()
            else:
                m[:3, 3] = value * np.array(joint.axis)
            t = t @ m
    if robot.flange is not None:
        t = t @ np.array(robot.flange)
    point = np.eye(4)
    point[:3, 3] = robot.tool
    return t @ point


def random_chain(rng: np.random.Generator, dof: int, tolerated: int = 2) -> ChainRobot:
    """A random chain: random origins and unit axes, a few asymmetric tolerances per joint."""
    joints = []
    for _ in range(dof):
        kind = "prismatic" if rng.random() < 0.25 else "revolute"
        coordinate = np.eye(3)[rng.integers(3)] * rng.choice([1, -1])
        axis = rng.normal(size=3) if rng.random() < 0.6 else coordinate
        tols = {}
        for name in rng.choice(list(URDF_ORDER), size=tolerated, replace=False):
            angular = name in ("roll", "pitch", "yaw") or (name == "q" and kind == "revolute")
            scale = 0.002 if angular else 0.3
            tols[str(name)] = Tolerance(-scale * rng.random(), scale * rng.random())
        joints.append(ChainJoint(
            tx=rng.uniform(-200, 200), ty=rng.uniform(-200, 200), tz=rng.uniform(-200, 200),
            roll=rng.uniform(-3, 3), pitch=rng.uniform(-1.5, 1.5), yaw=rng.uniform(-3, 3),
            axis=tuple(axis), joint_type=kind, qlim=(-100.0, 100.0) if kind == "prismatic" else None,
            tolerances=tols,
        ))
    return ChainRobot("chain", tuple(joints), tool=tuple(rng.uniform(-50, 50, 3)))


def random_pose(rng: np.random.Generator, robot) -> np.ndarray:
    return np.array([rng.uniform(-3, 3) if j.joint_type == "revolute" else rng.uniform(-100, 100)
                     for j in robot.joints])


def test_robot_a_as_chain_gives_the_same_exact_check() -> None:
    study = load_sample("robot-a").main
    chain = dh_to_chain(study.robot)
    assert isinstance(chain, ChainRobot)
    assert chain.dof == study.robot.dof
    dh = check_study(study, levels=3)
    ch = check_study(study.with_robot(chain), levels=3)
    assert len(ch.poses) == 10
    assert ch.combinations == dh.combinations
    for a, b in zip(dh.poses, ch.poses, strict=True):
        assert b.combinations == a.combinations
        assert b.max_distance == pytest.approx(a.max_distance, abs=1e-9)
        assert b.outside == a.outside
        assert b.worst_index == a.worst_index
        assert np.allclose(b.nominal, a.nominal, atol=1e-9, rtol=0)
    tight = RobotStudy(study.robot, 0.5 * dh.max_distance, study.poses)  # outside counts > 0
    dh_t = check_study(tight, levels=3)
    ch_t = check_study(tight.with_robot(chain), levels=3)
    assert dh_t.outside > 0
    assert [p.outside for p in ch_t.poses] == [p.outside for p in dh_t.poses]


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_dh_to_chain_fk_and_jacobians_match_at_random_poses(convention: str) -> None:
    rng = np.random.default_rng(7)
    for _ in range(20):
        robot = random_robot(rng, int(rng.integers(1, 7)), convention,
                             ("theta", "d", "a", "alpha", "beta", "q"), beta=True)
        chain = dh_to_chain(robot)
        q = np.stack([random_pose(rng, robot) for _ in range(5)])
        assert np.allclose(forward(chain, q), forward(robot, q), atol=1e-9, rtol=0)
        names = {"theta": "yaw", "d": "tz", "a": "tx", "alpha": "roll", "beta": "pitch", "q": "q"}
        ids = list(robot.tolerances())
        chain_ids = [names[pid.rstrip("0123456789")] + pid[len(pid.rstrip("0123456789")):] for pid in ids]
        assert set(chain.tolerances()) == set(chain_ids)
        assert np.allclose(parameter_jacobian(chain, q, chain_ids), parameter_jacobian(robot, q, ids),
                           atol=1e-9, rtol=0)
        assert np.allclose(geometric_jacobian(chain, q), geometric_jacobian(robot, q), atol=1e-9, rtol=0)


def test_chain_fk_equals_plain_product() -> None:
    rng = np.random.default_rng(3)
    for _ in range(30):
        robot = random_chain(rng, int(rng.integers(1, 7)))
        q = random_pose(rng, robot)
        assert np.allclose(forward(robot, q), plain_chain_transform(robot, q), atol=1e-9, rtol=0)


def test_chain_exact_check_equals_brute_force() -> None:
    rng = np.random.default_rng(11)
    for trial in range(12):
        robot = random_chain(rng, int(rng.integers(2, 5)))
        q = random_pose(rng, robot)
        # Three levels on the smaller chains (at most 3^6 = 729 plain products), corners on all.
        levels = 3 if trial % 2 and robot.dof <= 3 else 2
        grid = combination_grid(robot, levels)
        p0 = plain_chain_transform(robot, q)[:3, 3]
        combos = [dict(zip(grid.parameters, combo, strict=True)) for combo in itertools.product(*grid.levels)]
        distances = np.array([np.linalg.norm(plain_chain_transform(robot, q, c)[:3, 3] - p0) for c in combos])
        ordered = np.sort(distances)
        radius = float(0.5 * (ordered[len(ordered) // 2] + ordered[len(ordered) // 2 + 1]))  # no ties
        result = scan_pose(robot, q, radius, levels=levels, keep_distances=True)
        assert result.combinations == len(distances)
        assert result.max_distance == pytest.approx(distances.max(), abs=1e-9)
        assert np.allclose(result.distances, distances, atol=1e-9, rtol=0)
        assert result.outside == int(np.count_nonzero(distances > radius))


def test_monte_carlo_and_linear_bounds_run_on_a_chain() -> None:
    rng = np.random.default_rng(5)
    robot = random_chain(rng, 4, tolerated=3)
    q = random_pose(rng, robot)
    exact = scan_pose(robot, q, 1.0, levels=2)
    mc = monte_carlo(robot, q, 1.0, samples=2000)
    bounds = linear_bounds(robot, q)
    assert mc.max_distance <= exact.max_distance * (1 + 1e-6) + 1e-9
    assert bounds.corner_max == pytest.approx(exact.max_distance, rel=0.05)


def test_axis_is_normalised_and_bad_joints_are_refused() -> None:
    joint = ChainJoint(axis=(0.0, 3.0, 4.0))
    assert joint.axis == pytest.approx((0.0, 0.6, 0.8))
    with pytest.raises(ValueError, match="axis must not be zero"):
        ChainJoint(axis=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="order must name"):
        ChainJoint(order=("tx", "ty", "tz", "q"))
    with pytest.raises(ValueError, match="unknown parameter"):
        ChainJoint(tolerances={"d": (-1.0, 1.0)})
    with pytest.raises(ValueError, match="no D-H"):
        ChainJoint(d=3.0)
    with pytest.raises(ValueError, match="not a ChainJoint"):
        ChainRobot("mixed", (ChainJoint(), load_sample("robot-a").main.robot.joints[0]))


def test_parameter_ids_tolerances_and_nominal_of_a_chain() -> None:
    robot = ChainRobot("c", (ChainJoint(tz=100.0, tolerances={"tz": (-0.1, 0.2)}),
                             ChainJoint(roll=math.pi / 2, axis=(1.0, 0.0, 0.0))))
    assert robot.parameter_ids()[:7] == ["tx1", "ty1", "tz1", "yaw1", "pitch1", "roll1", "q1"]
    assert robot.nominal("tz1") == 100.0
    assert robot.nominal("roll2") == pytest.approx(math.pi / 2)
    widened = robot.with_tolerances({"roll2": (-1e-3, 1e-3), "q2": (-1e-4, 1e-4)})
    assert list(widened.tolerances()) == ["tz1", "roll2", "q2"]
    assert widened.with_nominal({"tx2": 5.0}).joints[1].tx == 5.0
    with pytest.raises(ValueError, match="has no 'd'"):
        robot.tolerance("d1")
    with pytest.raises(ValueError, match="has no 'tx'"):
        load_sample("robot-a").main.robot.tolerance("tx1")


def test_chain_project_round_trip_and_old_files() -> None:
    project = load_sample("robot-a")
    chained = project.replace_study(0, project.main.with_robot(dh_to_chain(project.main.robot)))
    doc = project_to_dict(chained)
    assert doc["robots"][0]["form"] == "chain"
    assert "convention" not in doc["robots"][0]
    back = project_from_dict(doc)
    assert back == chained
    assert isinstance(back.main.robot, ChainRobot)
    assert "form" not in project_to_dict(project)["robots"][0]  # D-H entries are unchanged
