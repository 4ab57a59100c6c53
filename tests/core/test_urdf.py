"""URDF import on real robot descriptions (the ``example-robot-data`` package) and on hostile files."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from robotol.core.io.urdf import URDFError, default_poses, import_urdf, read_urdf
from robotol.core.model import RobotStudy
from robotol.core.serial.chain import ChainRobot
from robotol.core.serial.check import check_study
from robotol.core.serial.kinematics import forward


def robots_dir() -> Path:
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install -e '.[test]')")
    return Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))


#: (file under robots/, base, tip, movable joints on the chain)
ROBOTS = [
    ("ur_description/urdf/ur5_robot.urdf", None, "tool0", 6),
    ("ur_description/urdf/ur10_robot.urdf", None, "tool0", 6),
    ("panda_description/urdf/panda.urdf", None, "panda_hand_tcp", 7),
    ("kinova_description/robots/kinova.urdf", None, "j2s6s200_end_effector", 6),
    ("so_arm_description/urdf/so100.urdf", None, "gripper", 5),
]


def independent_fk(path: Path, base: str | None, tip: str, q: np.ndarray) -> np.ndarray:
    """Base←tip of the URDF by composing its origins and joint motions with scipy, in mm.

    Reads the XML itself and never touches the chain model's elementary motions.
    """
    root = ET.parse(path).getroot()
    joints = {j.find("child").get("link"): j for j in root.findall("joint")}
    chain = []
    link = tip
    while link in joints and link != base:
        chain.append(joints[link])
        link = joints[link].find("parent").get("link")
    t = np.eye(4)
    k = 0
    for joint in reversed(chain):
        origin = joint.find("origin")
        m = np.eye(4)
        if origin is not None:
            rpy = [float(v) for v in origin.get("rpy", "0 0 0").split()]
            m[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()
            m[:3, 3] = [1000.0 * float(v) for v in origin.get("xyz", "0 0 0").split()]
        t = t @ m
        if joint.get("type") == "fixed":
            continue
        axis_element = joint.find("axis")
        axis_text = axis_element.get("xyz") if axis_element is not None else "1 0 0"
        axis = np.array([float(v) for v in axis_text.split()])
        axis /= np.linalg.norm(axis)
        motion = np.eye(4)
        if joint.get("type") == "prismatic":
            motion[:3, 3] = q[k] * axis
        else:
            motion[:3, :3] = Rotation.from_rotvec(q[k] * axis).as_matrix()
        t = t @ motion
        k += 1
    assert k == len(q)
    return t


@pytest.mark.parametrize(("file", "base", "tip", "dof"), ROBOTS, ids=[r[0].split("/")[-1] for r in ROBOTS])
def test_imported_fk_equals_an_independent_fk(file: str, base: str | None, tip: str, dof: int) -> None:
    path = robots_dir() / file
    imported = import_urdf(path, base, tip)
    robot = imported.robot
    assert isinstance(robot, ChainRobot)
    assert robot.dof == dof == len(imported.joint_names)
    rng = np.random.default_rng(0)
    for q in [np.zeros(dof), *(np.array(p) for p in default_poses(robot, 30, seed=1))]:
        expected = independent_fk(path, base, tip, q)
        assert np.allclose(forward(robot, q), expected, atol=1e-9, rtol=0)
    del rng


@pytest.mark.parametrize(("file", "base", "tip", "dof"), [ROBOTS[0], ROBOTS[2], ROBOTS[4]],
                         ids=["ur5", "panda", "so100"])
def test_exact_check_with_default_tolerances(file: str, base: str | None, tip: str, dof: int) -> None:
    robot = read_urdf(robots_dir() / file, base, tip)
    tolerances = robot.tolerances()
    assert sum(pid.startswith("q") for pid in tolerances) == dof  # every joint toleranced
    result = check_study(RobotStudy(robot, 1.0, default_poses(robot, 2)), levels=2)
    assert result.combinations == 2 * 2 ** len(tolerances)
    assert 0.0 < result.max_distance < 2.0


def test_units_ranges_and_folding() -> None:
    panda = import_urdf(robots_dir() / "panda_description/urdf/panda.urdf", tip="panda_hand_tcp")
    assert panda.robot.joints[0].tz == pytest.approx(333.0)  # metres become mm
    assert panda.robot.joints[3].qlim == (-3.0718, -0.0698)
    assert panda.folded == ("panda_joint8", "panda_hand_joint", "panda_hand_tcp_joint")
    assert panda.robot.flange is not None  # the trailing fixed joints
    finger = read_urdf(robots_dir() / "panda_description/urdf/panda.urdf", tip="panda_leftfinger")
    assert finger.joints[-1].joint_type == "prismatic"
    assert finger.joints[-1].qlim == (0.0, 40.0)
    kinova = read_urdf(robots_dir() / "kinova_description/robots/kinova.urdf", tip="j2s6s200_end_effector")
    assert kinova.joints[0].qlim is None  # continuous: no range, whatever <limit> says
    assert kinova.joints[1].qlim is not None
    start = read_urdf(robots_dir() / "panda_description/urdf/panda.urdf", base="panda_link3",
                      tip="panda_link5")
    assert start.dof == 2


def test_default_tolerances_by_kind() -> None:
    robot = read_urdf(robots_dir() / "ur_description/urdf/ur5_robot.urdf", tip="tool0",
                      default_tolerances={"length": 0.02, "angle": 0.0, "joint": 1e-3})
    tolerances = robot.tolerances()
    assert tolerances["tz1"].upper == 0.02
    assert tolerances["q3"].upper == 1e-3
    assert not any(pid.startswith(("roll", "pitch", "yaw")) for pid in tolerances)
    assert "tx1" not in tolerances  # a zero origin number stays exact
    with pytest.raises(URDFError, match="default length tolerance"):
        read_urdf(robots_dir() / "ur_description/urdf/ur5_robot.urdf", tip="tool0",
                  default_tolerances={"length": -1.0})


def test_choices_of_links_are_explained() -> None:
    panda = robots_dir() / "panda_description/urdf/panda.urdf"
    with pytest.raises(URDFError, match="tip links .*panda_hand_tcp.*give the tip link"):
        read_urdf(panda)
    with pytest.raises(URDFError, match="panda_finger_joint2.*mimic joint"):
        read_urdf(panda, tip="panda_rightfinger")
    with pytest.raises(URDFError, match="no link named 'nowhere'"):
        read_urdf(panda, tip="nowhere")
    with pytest.raises(URDFError, match="is not below link"):
        read_urdf(panda, base="panda_link5", tip="panda_link2")


def write(tmp_path: Path, body: str, name: str = "r.urdf") -> Path:
    path = tmp_path / name
    path.write_text(body, encoding="utf-8")
    return path


def urdf_with(joint_type: str, extra: str = "") -> str:
    return f"""<?xml version="1.0"?>
<robot name="t"><link name="a"/><link name="b"/><link name="c"/>
<joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
  <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>
<joint name="odd" type="{joint_type}"><parent link="b"/><child link="c"/>{extra}</joint>
</robot>"""


@pytest.mark.parametrize("joint_type", ["floating", "planar", "bogus"])
def test_unsupported_joints_are_refused_by_name(tmp_path: Path, joint_type: str) -> None:
    with pytest.raises(URDFError, match=f"joint 'odd': a {joint_type} joint cannot be imported"):
        read_urdf(write(tmp_path, urdf_with(joint_type)))


def test_hostile_and_malformed_files(tmp_path: Path) -> None:
    with pytest.raises(URDFError, match="no such file"):
        read_urdf(tmp_path / "missing.urdf")
    with pytest.raises(URDFError, match="not well-formed"):
        read_urdf(write(tmp_path, "<robot><link name='a'>"))
    with pytest.raises(URDFError, match="not a URDF"):
        read_urdf(write(tmp_path, "<sdf/>"))
    bomb = ('<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;">]>'
            '<robot name="&b;"/>')
    with pytest.raises(URDFError, match="unsafe XML"):
        read_urdf(write(tmp_path, bomb))
    with pytest.raises(URDFError, match="xyz=.*3 finite numbers"):
        read_urdf(write(tmp_path, urdf_with("revolute", '<origin xyz="0 nan 0"/><limit upper="1"/>')))
    with pytest.raises(URDFError, match="axis must not be zero"):
        read_urdf(write(tmp_path, urdf_with("revolute", '<axis xyz="0 0 0"/><limit lower="0" upper="1"/>')))
    with pytest.raises(URDFError, match="prismatic joint needs"):
        read_urdf(write(tmp_path, urdf_with("prismatic")))
    with pytest.raises(URDFError, match="lower limit"):
        read_urdf(write(tmp_path, urdf_with("revolute", '<limit lower="2" upper="1"/>')))
    loop = """<robot name="l"><link name="a"/><link name="b"/>
      <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
      <joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint></robot>"""
    with pytest.raises(URDFError):
        read_urdf(write(tmp_path, loop), base="a", tip="a")
    with pytest.raises(URDFError):
        read_urdf(write(tmp_path, loop))


def test_arbitrary_axis_and_fixed_only_chain(tmp_path: Path) -> None:
    body = """<robot name="skew"><link name="a"/><link name="b"/><link name="c"/>
      <joint name="f" type="fixed"><parent link="a"/><child link="b"/>
        <origin xyz="0.1 0 0" rpy="0.3 0.2 0.1"/></joint>
      <joint name="j" type="continuous"><parent link="b"/><child link="c"/>
        <origin xyz="0 0.2 0" rpy="0 0 0"/><axis xyz="1 1 1"/></joint></robot>"""
    path = write(tmp_path, body)
    robot = read_urdf(path)
    assert robot.joints[0].axis == pytest.approx((1 / math.sqrt(3),) * 3)
    for qv in (-2.0, 0.0, 0.7):
        q = np.array([qv])
        assert np.allclose(forward(robot, q), independent_fk(path, None, "c", q), atol=1e-9, rtol=0)
    with pytest.raises(URDFError, match="no revolute, continuous or prismatic joint"):
        read_urdf(path, tip="b")
