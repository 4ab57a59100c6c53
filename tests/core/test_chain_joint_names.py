"""Chain joints carry their names (issue 19 items 1-2): URDF import, project file, workbook, CSV.

Oracles: the URDF's own XML (the joint names read here with ElementTree, in chain order), the
project as it was before a round trip (equality includes the names), and hand-edited files
(an older project document without names, a workbook whose name column is deleted).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import xml.etree.ElementTree as ET
from pathlib import Path

import openpyxl
import pytest

from robotol.core import limits
from robotol.core.io.csv_export import export_csv
from robotol.core.io.excel import WorkbookError, export_workbook, read_workbook
from robotol.core.io.project import (
    load_project,
    load_sample,
    project_from_dict,
    project_to_dict,
    save_project,
)
from robotol.core.io.urdf import URDFError, import_urdf, urdf_project
from robotol.core.model import DisplaySettings, Project
from robotol.core.serial.chain import ChainJoint, ChainRobot, dh_to_chain, joint_label
from tests.core.test_urdf import robots_dir

UR5 = "ur_description/urdf/ur5_robot.urdf"
UR5_NAMES = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
             "wrist_2_joint", "wrist_3_joint")
HOSTILE = [("elbow\x07joint", "non-printable"), ("tab\there", "non-printable"),
           ("line\nbreak", "non-printable"), ("x" * 10_000, "10,000 characters")]


def ur5_project() -> Project:
    imported = import_urdf(robots_dir() / UR5, None, "tool0")
    return urdf_project(imported, "ur5_robot.urdf", poses=3)


def urdf_movable_names(path: Path, tip: str) -> list[str]:
    """The movable joints from the root to ``tip``, read from the XML directly."""
    root = ET.parse(path).getroot()
    by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
    names, link = [], tip
    while link in by_child:
        joint = by_child[link]
        if joint.get("type") != "fixed":
            names.append(joint.get("name"))
        link = joint.find("parent").get("link")
    return names[::-1]


def test_ur5_imports_with_its_six_joint_names() -> None:
    imported = import_urdf(robots_dir() / UR5, None, "tool0")
    names = tuple(j.name for j in imported.robot.chain_joints)
    assert names == UR5_NAMES
    assert names == tuple(urdf_movable_names(robots_dir() / UR5, "tool0"))
    assert names == imported.joint_names


@pytest.mark.parametrize(("file", "tip"), [
    ("panda_description/urdf/panda.urdf", "panda_leftfinger"),
    ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector"),
])
def test_other_robots_import_with_the_names_of_their_urdf(file: str, tip: str) -> None:
    robot = import_urdf(robots_dir() / file, None, tip).robot
    assert [j.name for j in robot.chain_joints] == urdf_movable_names(robots_dir() / file, tip)


def test_a_dh_robot_in_chain_form_has_unnamed_joints() -> None:
    chain = dh_to_chain(load_sample("robot-a").main.robot)
    assert all(j.name == "" for j in chain.chain_joints)
    assert [joint_label(j, k) for k, j in enumerate(chain.joints, start=1)][:2] == ["1", "2"]


def test_the_name_is_part_of_equality_but_not_of_parameter_ids() -> None:
    robot = ur5_project().main.robot
    renamed = dataclasses.replace(robot, joints=(dataclasses.replace(robot.joints[0], name="base"),
                                                 *robot.joints[1:]))
    assert renamed != robot
    assert ChainJoint(name="a") != ChainJoint(name="b")
    assert ChainJoint(name="a") == ChainJoint(name="a")
    assert hash(ChainJoint(name="a")) == hash(ChainJoint(name="a"))
    assert renamed.tolerances() == robot.tolerances()  # ids tz1, q1 … whatever the name
    assert joint_label(renamed.joints[0], 1) == "1 base"
    assert ChainJoint(name="  padded  ").name == "padded"


@pytest.mark.parametrize(("name", "why"), HOSTILE)
def test_a_hostile_name_is_refused_naming_the_joint(name: str, why: str) -> None:
    with pytest.raises(ValueError, match=rf"^joint 3: name .*{why}"):
        ChainJoint(name=name, number=3)
    with pytest.raises(ValueError, match="joint 3: name must be text"):
        ChainJoint(name=7, number=3)  # type: ignore[arg-type]
    ChainJoint(name="n" * limits.MAX_JOINT_NAME)  # the longest name is taken


def test_project_file_round_trip_keeps_the_names(tmp_path: Path) -> None:
    project = ur5_project()
    path = tmp_path / "ur5.robotol.json"
    save_project(project, path)
    doc = json.loads(path.read_text(encoding="utf-8"))
    assert [j["name"] for j in doc["robots"][0]["joints"]] == list(UR5_NAMES)
    back = load_project(path)
    assert back == project
    assert tuple(j.name for j in back.main.robot.chain_joints) == UR5_NAMES


def test_an_unnamed_joint_writes_no_name_and_an_older_file_loads(tmp_path: Path) -> None:
    project = ur5_project()
    doc = project_to_dict(project)
    for joint in doc["robots"][0]["joints"]:
        del joint["name"]  # a file written before joints had names
    older = project_from_dict(doc)
    assert all(j.name == "" for j in older.main.robot.chain_joints)
    assert older.main.robot.tolerances() == project.main.robot.tolerances()
    again = project_to_dict(older)
    assert all("name" not in j for j in again["robots"][0]["joints"])


@pytest.mark.parametrize(("name", "why"), HOSTILE)
def test_a_hostile_name_in_a_project_file_is_refused_naming_the_joint(name: str, why: str) -> None:
    doc = project_to_dict(ur5_project())
    doc["robots"][0]["joints"][2]["name"] = name
    with pytest.raises(ValueError, match=rf"joint 3: name .*{why}"):
        project_from_dict(doc)


def test_a_urdf_joint_name_is_cut_to_printable_text(tmp_path: Path) -> None:
    long = "j" * 150
    path = tmp_path / "odd.urdf"
    path.write_text(f"""<robot name="odd">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="{long}" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>
  <joint name="tab&#9;bed" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1"/></joint>
</robot>""", encoding="utf-8")
    imported = import_urdf(path)
    assert [j.name for j in imported.robot.chain_joints] == ["j" * limits.MAX_JOINT_NAME, "tabbed"]
    assert imported.joint_names == (long, "tab\tbed")  # the file's own names, for the notes


def test_a_hostile_urdf_still_names_the_joint_in_its_errors(tmp_path: Path) -> None:
    path = tmp_path / "mimic.urdf"
    path.write_text("""<robot name="m"><link name="a"/><link name="b"/>
  <joint name="copycat" type="revolute"><parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1"/><mimic joint="x"/></joint></robot>""",
                    encoding="utf-8")
    with pytest.raises(URDFError, match="joint 'copycat'"):
        import_urdf(path)


def sheet(path: Path) -> tuple[openpyxl.Workbook, object, list[object]]:
    wb = openpyxl.load_workbook(path)
    ws = wb["Chain robot"]
    return wb, ws, [c.value for c in ws[2]]


def test_workbook_round_trip_keeps_the_names(tmp_path: Path) -> None:
    project = ur5_project()
    path = tmp_path / "ur5.xlsx"
    export_workbook(project, path, combinations=False, solver=False)
    wb, ws, header = sheet(path)
    column = header.index("name") + 1
    assert header[:4] == ["robot", "joint", "name", "type"]
    assert [ws.cell(r, column).value for r in range(3, 9)] == list(UR5_NAMES)
    wb.close()
    back = read_workbook(path)
    assert back.main.robot == project.main.robot
    assert tuple(j.name for j in back.main.robot.chain_joints) == UR5_NAMES


def test_a_workbook_without_the_name_column_imports_unnamed_joints(tmp_path: Path) -> None:
    # In rad, so no cell is converted: the hidden exact values of degree cells are keyed by
    # cell address, which deleting a column moves (an older workbook's addresses agree).
    project = dataclasses.replace(ur5_project(), display=DisplaySettings("rad"))
    path = tmp_path / "older.xlsx"
    export_workbook(project, path, combinations=False, solver=False)
    wb, ws, header = sheet(path)
    ws.delete_cols(header.index("name") + 1)
    wb.save(path)
    robot = read_workbook(path).main.robot
    assert isinstance(robot, ChainRobot)
    assert all(j.name == "" for j in robot.chain_joints)
    unnamed = dataclasses.replace(project.main.robot, joints=tuple(
        dataclasses.replace(j, name="") for j in project.main.robot.joints))
    assert robot == unnamed


def test_a_number_or_an_emptied_name_cell_reads_as_text(tmp_path: Path) -> None:
    path = tmp_path / "edited.xlsx"
    export_workbook(ur5_project(), path, combinations=False, solver=False)
    wb, ws, header = sheet(path)
    column = header.index("name") + 1
    ws.cell(3, column).value = 7
    ws.cell(4, column).value = None
    wb.save(path)
    joints = read_workbook(path).main.robot.chain_joints
    assert [j.name for j in joints[:3]] == ["7", "", "elbow_joint"]


@pytest.mark.parametrize(("name", "why"), [("two\nlines", "non-printable"),
                                           ("x" * 10_000, "10,000 characters")])
def test_a_hostile_name_cell_is_refused_naming_cell_and_joint(tmp_path: Path, name: str,
                                                              why: str) -> None:
    path = tmp_path / "bad.xlsx"
    export_workbook(ur5_project(), path, combinations=False, solver=False)
    wb, ws, header = sheet(path)
    ws.cell(5, header.index("name") + 1).value = name  # joint 3
    wb.save(path)
    with pytest.raises(WorkbookError, match=rf"Chain robot!C5: robot 'ur5' joint 3: name .*{why}"):
        read_workbook(path)


def test_the_csv_chain_table_has_the_names(tmp_path: Path) -> None:
    out = tmp_path / "chain.csv"
    assert export_csv(ur5_project(), out, "chain-robot") == 6
    with out.open(encoding="utf-8-sig", newline="") as handle:
        rows = list(csv.reader(handle))
    header = next(r for r in rows if r and r[0] == "robot")
    body = rows[rows.index(header) + 1:]
    assert [r[header.index("name")] for r in body] == list(UR5_NAMES)
