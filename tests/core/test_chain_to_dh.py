"""Chain robots back to D-H tables (with Hayati's β): FK equality against independent products."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from robotol.core.io.urdf import default_poses, import_urdf
from robotol.core.model import DHJoint, SerialRobot
from robotol.core.serial.chain import ChainJoint, ChainRobot, dh_to_chain
from robotol.core.serial.chain_to_dh import ChainToDHError, chain_to_dh, convert_chain_to_dh
from robotol.core.serial.kinematics import forward
from tests.core.random_robots import naive_matrix, random_robot
from tests.core.test_chain import plain_chain_transform, random_chain, random_pose
from tests.core.test_urdf import ROBOTS, independent_fk, robots_dir

CONVENTIONS = ("standard", "modified")
#: The URDF robots of test_urdf plus two more arms of example-robot-data (Unitree Z1, UFactory xArm7).
ARMS = [*ROBOTS, ("z1_description/urdf/z1.urdf", None, "gripperMover", 7),
        ("xarm_description/urdf/xarm7.urdf", None, "link_eef", 7)]


def naive_dh_transform(robot: SerialRobot, q) -> np.ndarray:
    """World←tool of a D-H robot by the textbook row matrices (independent of core.kinematics)."""
    t = np.eye(4) if robot.base is None else np.array(robot.base)
    for joint, qi in zip(robot.joints, q, strict=True):
        theta = joint.theta + (qi if joint.joint_type == "revolute" else 0.0)
        d = joint.d + (qi if joint.joint_type == "prismatic" else 0.0)
        t = t @ naive_matrix(theta, d, joint.a, joint.alpha, joint.beta, robot.convention)
    if robot.flange is not None:
        t = t @ np.array(robot.flange)
    point = np.eye(4)
    point[:3, 3] = robot.tool
    return t @ point


def frame_errors(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """(tool point distance mm, tool frame rotation angle rad) between two 4×4 frames."""
    angle = Rotation.from_matrix(a[:3, :3].T @ b[:3, :3]).magnitude()
    return float(np.linalg.norm(a[:3, 3] - b[:3, 3])), float(angle)


def assert_same_frames(expected: np.ndarray, actual: np.ndarray, mm: float = 1e-9,
                       rad: float = 1e-12) -> None:
    distance, angle = frame_errors(expected, actual)
    assert distance <= mm, (distance, angle)
    assert angle <= rad, (distance, angle)


@pytest.mark.parametrize("convention", CONVENTIONS)
@pytest.mark.parametrize(("file", "base", "tip", "dof"), ARMS, ids=[r[0].split("/")[-1] for r in ARMS])
def test_urdf_arms_as_dh_keep_the_tool_frame(file: str, base: str | None, tip: str, dof: int,
                                             convention: str) -> None:
    path = robots_dir() / file
    chain = import_urdf(path, base, tip).robot
    dh = chain_to_dh(chain, convention)
    assert not isinstance(dh, ChainRobot)
    assert dh.convention == convention
    assert dh.dof == dof
    assert [j.qlim for j in dh.joints] == [j.qlim for j in chain.joints]
    assert [j.joint_type for j in dh.joints] == [j.joint_type for j in chain.joints]
    for q in default_poses(chain, 50, seed=7):  # the middle and 49 uniform poses within the limits
        parser = independent_fk(path, base, tip, np.array(q))
        assert_same_frames(parser, naive_dh_transform(dh, q))
        assert_same_frames(forward(chain, q), forward(dh, q))


def test_ur5_table_is_the_published_one() -> None:
    """Magnitudes of UR's published D-H table; the URDF's base is UR's turned by π about z."""
    chain = import_urdf(robots_dir() / "ur_description/urdf/ur5_robot.urdf", tip="tool0").robot
    conversion = convert_chain_to_dh(chain)
    dh = conversion.robot
    assert conversion.hayati == (2, 3)  # axes 2, 3 and 4 are parallel
    assert [round(j.d, 9) for j in dh.joints] == [89.159, 0, 0, 109.15, 94.65, 82.3]
    assert [round(abs(j.a), 9) for j in dh.joints] == [0, 425, 392.25, 0, 0, 0]
    assert [round(abs(math.degrees(j.alpha)), 6) for j in dh.joints] == [90, 0, 0, 90, 90, 0]
    assert dh.base is None
    assert all(abs(j.beta) < 1e-12 for j in dh.joints)
    published = SerialRobot("UR5", tuple(DHJoint(d=d, a=a, alpha=alpha) for d, a, alpha in [
        (89.159, 0, math.pi / 2), (0, -425, 0), (0, -392.25, 0), (109.15, 0, math.pi / 2),
        (94.65, 0, -math.pi / 2), (82.3, 0, 0)]),
        base=((-1, 0, 0, 0), (0, -1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1)))
    for q in default_poses(chain, 20, seed=3):
        # the URDF writes π/2 as 1.570796325 (1.8e-9 rad short), hence 1e-7 mm rather than 1e-9
        assert np.linalg.norm(naive_dh_transform(published, q)[:3, 3] - forward(dh, q)[:3, 3]) < 1e-7


def test_panda_table() -> None:
    chain = import_urdf(robots_dir() / "panda_description/urdf/panda.urdf", tip="panda_hand_tcp").robot
    conversion = convert_chain_to_dh(chain, "modified")
    dh = conversion.robot
    assert conversion.hayati == ()
    # Franka's published (Craig) table: a4 = 82.5, a5 = -82.5, a7 = 88, d1 = 333, d3 = 316, d5 = 384
    assert [round(j.a, 9) for j in dh.joints] == [0, 0, 0, 82.5, -82.5, 0, 88]
    assert [round(j.d, 9) for j in dh.joints] == [333, 0, 316, 0, 384, 0, 210.4]  # d7: flange + hand + TCP
    assert [round(math.degrees(j.alpha), 6) for j in dh.joints] == [0, -90, 90, 90, -90, 90, 90]
    assert round(math.degrees(dh.joints[6].theta), 9) == -45  # the hand's turn about the last axis
    assert dh.base is None
    assert dh.flange is None


def rigid(rng: np.random.Generator) -> tuple[tuple[float, ...], ...]:
    frame = np.eye(4)
    frame[:3, :3] = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
    frame[:3, 3] = rng.uniform(-100, 100, 3)
    return tuple(tuple(float(v) for v in row) for row in frame)


@pytest.mark.parametrize("convention", CONVENTIONS)
@pytest.mark.parametrize("target", CONVENTIONS)
def test_random_dh_robots_round_trip(convention: str, target: str) -> None:
    rng = np.random.default_rng(11)
    for _ in range(30):
        original = random_robot(rng, int(rng.integers(1, 8)), convention, beta=bool(rng.random() < 0.5))
        if rng.random() < 0.5:
            original = replace(original, base=rigid(rng), flange=rigid(rng))
        dh = chain_to_dh(dh_to_chain(original), target)
        for _ in range(10):
            q = random_pose(rng, original)
            assert_same_frames(naive_dh_transform(original, q), naive_dh_transform(dh, q), 1e-9, 1e-12)


def special_chain(rng: np.random.Generator, dof: int) -> ChainRobot:
    """A chain with parallel, (nearly) coincident, intersecting and anti-parallel consecutive axes."""
    joints = list(random_chain(rng, dof, tolerated=0).joints)
    for i in range(1, dof):
        kind = rng.choice(["parallel", "coincident", "near", "intersecting", "antiparallel", "random"])
        if kind == "random":
            continue
        axis = joints[i - 1].axis
        offset = np.zeros(3) if kind != "parallel" else rng.uniform(-300, 300, 3)
        if kind in ("coincident", "near"):
            offset = rng.uniform(-300, 300) * np.array(axis)
        if kind == "near":  # a micrometre or less beside the axis
            offset = offset + np.cross(axis, rng.normal(size=3)) * 10.0 ** rng.uniform(-9, -3)
        if kind == "intersecting":
            axis = tuple(rng.normal(size=3))
        if kind == "antiparallel":
            axis = tuple(-np.array(axis))
        joints[i] = replace(joints[i], tx=float(offset[0]), ty=float(offset[1]), tz=float(offset[2]),
                            roll=0.0, pitch=0.0, yaw=0.0, axis=axis)
    return ChainRobot("special", tuple(joints), tool=tuple(rng.uniform(-50, 50, 3)))


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_random_chains_with_special_axes(convention: str) -> None:
    rng = np.random.default_rng(5)
    hayati_rows = 0
    for _ in range(40):
        chain = special_chain(rng, int(rng.integers(1, 8))) if rng.random() < 0.7 else random_chain(rng, 5)
        conversion = convert_chain_to_dh(chain, convention)
        hayati_rows += len(conversion.hayati)
        for _ in range(10):
            q = random_pose(rng, chain)
            assert_same_frames(plain_chain_transform(chain, q), naive_dh_transform(conversion.robot, q))
    assert hayati_rows > 20  # the parallel, coincident and anti-parallel pairs came out with β


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_parallel_axes_stay_well_conditioned(convention: str) -> None:
    """Tilting UR5's elbow axis by δ moves α/β of its Hayati row by δ and the rest by O(δ·reach).

    Plain D-H would put the common normal's foot about 425 mm / δ away along the axis.
    """
    chain = import_urdf(robots_dir() / "ur_description/urdf/ur5_robot.urdf", tip="tool0").robot
    row = 2 if convention == "standard" else 3
    nominal = convert_chain_to_dh(chain, convention)
    for delta in (1e-4, 1e-6, 1e-8):
        for name in ("roll", "yaw"):  # about the elbow frame's x and z: both tilt axis 3 (its y)
            joints = list(chain.joints)
            joints[2] = replace(joints[2], **{name: getattr(joints[2], name) + delta})
            tilted = convert_chain_to_dh(replace(chain, joints=tuple(joints)), convention)
            assert tilted.hayati == nominal.hayati
            old, new = nominal.robot.joints[row - 1], tilted.robot.joints[row - 1]
            tilt = math.hypot(new.alpha - old.alpha, new.beta - old.beta)
            assert tilt == pytest.approx(delta, rel=1e-6)
            for a, b in zip(nominal.robot.joints, tilted.robot.joints, strict=True):
                for p in ("theta", "alpha", "beta"):
                    assert abs(math.remainder(getattr(a, p) - getattr(b, p), math.tau)) <= 2 * delta
                for p in ("d", "a"):
                    assert abs(getattr(a, p) - getattr(b, p)) <= 1000 * delta
            q = default_poses(chain, 3)[2]
            assert_same_frames(forward(replace(chain, joints=tuple(joints)), q), forward(tilted.robot, q))
    # Why: plain D-H's d for the z axis and a line 425 mm away tilted by δ towards it is the
    # foot of their common normal, where they meet: 425 mm / tan δ (closest points by hand).
    delta = 1e-4
    p, w = np.array([425.0, 0.0, 0.0]), np.array([-math.sin(delta), 0.0, math.cos(delta)])
    s = (w[2] * p[2] - w @ p) / (1 - w[2] ** 2)
    assert p[2] + s * w[2] == pytest.approx(425.0 / math.tan(delta), rel=1e-6)  # 4,250 km


def test_default_tolerances_by_kind_and_beta_rows() -> None:
    chain = import_urdf(robots_dir() / "ur_description/urdf/ur5_robot.urdf", tip="tool0").robot
    dh = chain_to_dh(chain, length=0.02, angle=1e-4, joint=2e-4)
    tolerances = dh.tolerances()
    assert {pid for pid in tolerances if pid.startswith("q")} == {f"q{i}" for i in range(1, 7)}
    assert tolerances["q1"].upper == 2e-4
    assert tolerances["d1"].upper == 0.02
    assert {"alpha2", "beta2", "alpha3", "beta3"} <= set(tolerances)  # the tilts of the parallel rows
    assert "a1" not in tolerances
    assert "theta1" not in tolerances
    assert "beta1" not in tolerances
    assert "alpha1" in tolerances
    assert tolerances["alpha1"].upper == 1e-4
    assert len(tolerances) == 20
    assert chain_to_dh(chain).tolerances() == {}  # no defaults given: none set
    prismatic = ChainRobot("p", (ChainJoint(joint_type="prismatic", qlim=(0.0, 10.0)),))
    assert chain_to_dh(prismatic, length=0.1, joint=0.5).tolerances()["q1"].upper == 0.1


def test_small_cases_and_refusals() -> None:
    single = ChainRobot("one", (ChainJoint(tz=50.0, axis=(1.0, 0.0, 0.0)),), tool=(0.0, 0.0, 10.0))
    dh = chain_to_dh(single)
    for q in (-1.0, 0.3, 2.0):
        assert_same_frames(plain_chain_transform(single, [q]), naive_dh_transform(dh, [q]))
    assert chain_to_dh(dh, "modified").convention == "modified"  # a D-H robot is re-derived
    with pytest.raises(ChainToDHError, match="convention"):
        chain_to_dh(single, "craig")  # type: ignore[arg-type]
    with pytest.raises(ChainToDHError, match="default length tolerance"):
        chain_to_dh(single, length=-1.0)
    # The overflowing chain this once built (tx = 1e308) is refused by the model's bounds now.
    with pytest.raises(ValueError, match=r"joint tx 1e\+308 mm is beyond"):
        ChainJoint(tx=1e308)
