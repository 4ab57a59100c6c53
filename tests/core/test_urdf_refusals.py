"""A URDF whose check could only say "PASS 0.000000 mm" is refused with a message (issue 27 item 9)."""

from __future__ import annotations

from pathlib import Path

import pytest

from robotol.core.io.urdf import URDFError, read_urdf


def write(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "r.urdf"
    path.write_text(body, encoding="utf-8")
    return path


ONE_FIXED = """<robot name="fixed"><link name="a"/><link name="b"/>
  <joint name="f" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0.1 0 0"/></joint></robot>"""

ON_AXIS = """<robot name="on-axis"><link name="a"/><link name="b"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1"/></joint></robot>"""

OFF_AXIS = """<robot name="off-axis"><link name="a"/><link name="b"/><link name="c"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1"/></joint>
  <joint name="f" type="fixed"><parent link="b"/><child link="c"/><origin xyz="0.2 0 0"/></joint></robot>"""


def test_a_urdf_with_one_fixed_joint_is_refused(tmp_path: Path) -> None:
    with pytest.raises(URDFError, match="no revolute, continuous or prismatic joint between 'a' and 'b'"):
        read_urdf(write(tmp_path, ONE_FIXED))


def test_a_urdf_without_a_toleranced_number_is_refused(tmp_path: Path) -> None:
    path = write(tmp_path, OFF_AXIS)
    with pytest.raises(URDFError, match="no toleranced number between 'a' and 'c'.*nothing to check"):
        read_urdf(path, default_tolerances={"length": 0.0, "angle": 0.0, "joint": 0.0})


def test_a_tip_on_every_toleranced_axis_is_refused_and_an_offset_tip_is_taken(tmp_path: Path) -> None:
    with pytest.raises(URDFError, match="moves the tip .*q1.*would pass at 0 mm"):
        read_urdf(write(tmp_path, ON_AXIS))
    # The oracle: the same joint with its tip 200 mm off the axis moves it by 200 mm per rad.
    robot = read_urdf(write(tmp_path, OFF_AXIS))
    assert list(robot.tolerances()) == ["q1"]
