"""The design report of chain (URDF) robots, and its ISO 9283 wording (no Qt)."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, fields, replace

import pytest

from robotol.app.report import Heading, Paragraph, ReportOptions, Table, build_report, render_html
from robotol.app.report.iso9283 import iso9283_text
from robotol.core.io.project import load_sample
from robotol.core.io.urdf import import_urdf, urdf_project
from robotol.core.model import RobotStudy
from robotol.core.serial.chain import dh_to_chain
from robotol.core.serial.check import check_study
from tests.core.test_urdf import robots_dir

OPTIONS = ReportOptions(levels=2, plots=False, scope="survey")
UR5 = "ur_description/urdf/ur5_robot.urdf"


def table(report, caption):
    return next(b for b in report.blocks if isinstance(b, Table) and b.caption == caption)


def texts(report):
    return [b.text for b in report.blocks if isinstance(b, Paragraph)]


def section(report, title):
    """The paragraphs of the section headed ``title``."""
    out, inside = [], False
    for block in report.blocks:
        if isinstance(block, Heading):
            inside = block.text == title
        elif inside and isinstance(block, Paragraph):
            out.append(block.text)
    return out


@pytest.fixture(scope="module")
def ur5_report():
    imported = import_urdf(robots_dir() / UR5, None, "tool0")
    return build_report(urdf_project(imported, "ur5_robot.urdf", poses=3), OPTIONS)


def test_a_chain_robot_shows_its_chain_table_and_the_same_verdict_as_its_dh_form():
    project = load_sample("robot-a")
    dh = project.main.robot
    chain = project.replace_study(0, project.main.with_robot(dh_to_chain(dh)))
    report = build_report(chain, OPTIONS)
    assert not [b for b in report.blocks if isinstance(b, Table) and b.caption == "Nominal D-H table."]
    rows = table(report, "Nominal chain table.").rows
    columns = table(report, "Nominal chain table.").columns
    assert columns[:9] == ("joint", "type", "axis", "tx [mm]", "ty [mm]", "tz [mm]", "roll [°]",
                           "pitch [°]", "yaw [°]")
    assert columns[-1] == "factors"  # converted from D-H: the rows' own order
    for row, joint in zip(rows, dh.joints, strict=True):
        assert float(row[3]) == pytest.approx(joint.a, rel=1e-4)
        assert float(row[5]) == pytest.approx(joint.d, rel=1e-4)
        assert float(row[6]) == pytest.approx(math.degrees(joint.alpha), abs=1e-3)
        assert row[-1] == "yaw · q · tz · tx · ty · roll · pitch"
    oracle = check_study(project.main, levels=2)  # the D-H form, checked directly
    assert report.summary["robots"][0]["max_distance"] == pytest.approx(oracle.max_distance, abs=1e-9)
    assert report.summary["robots"][0]["passed"] == oracle.passed
    assert "chain (URDF) form" in " ".join(texts(report))


def test_an_imported_ur5_report_shows_the_urdf_origins(ur5_report):
    # Oracle: the URDF's XML read here; joints 2..6 follow a movable joint, so their origins
    # are the file's own numbers (joint 1 takes the folded world joint, an identity).
    root = ET.parse(robots_dir() / UR5).getroot()
    xml = {j.get("name"): j for j in root.findall("joint")}
    names = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
             "wrist_2_joint", "wrist_3_joint")
    chain = table(ur5_report, "Nominal chain table.")
    assert "factors" not in chain.columns  # URDF order throughout
    assert chain.columns[:3] == ("joint", "name", "type")  # the URDF's joint names
    for row, name in zip(chain.rows, names, strict=True):
        assert row[1] == name
        row = (row[0], *row[2:])  # the columns of an unnamed chain from here on
        origin = xml[name].find("origin")
        xyz = [1000 * float(v) for v in origin.get("xyz").split()]
        rpy = [math.degrees(float(v)) for v in origin.get("rpy").split()]
        assert [float(v) for v in row[3:6]] == pytest.approx(xyz, abs=1e-3)
        assert [float(v) for v in row[6:9]] == pytest.approx(rpy, abs=1e-3)
        axis = [float(v) for v in xml[name].find("axis").get("xyz").split()]
        assert [float(v) for v in row[2].split()] == pytest.approx(axis)
        limit = xml[name].find("limit")
        shown = [float(v) for v in re.findall(r"-?\d+(?:\.\d+)?", row[9])]
        limits = [math.degrees(float(limit.get(side))) for side in ("lower", "upper")]
        assert shown == pytest.approx(limits, abs=1e-3)
    tolerances = table(ur5_report, "Tolerances to manufacture to (deviations from nominal).")
    assert {r[0] for r in tolerances.rows} >= {"tz1", "ty2", "pitch2", "q6"}
    assert "with a flange transform" in " ".join(texts(ur5_report))


def test_the_report_html_of_a_chain_robot_renders(ur5_report):
    page = render_html(ur5_report)
    assert "Nominal chain table." in page
    assert re.search(r"<th[^>]*>tx \[mm\]</th>", page)
    assert "ISO 9283" in page
    for name in ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
                 "wrist_2_joint", "wrist_3_joint"):
        assert f"<td class=\"l\">{name}</td>" in page  # a table cell, not the notes


def test_the_scope_section_says_what_the_figures_are_in_iso_9283_terms(ur5_report):
    for report in (ur5_report, build_report(load_sample("robot-a"), OPTIONS)):
        iso = [t for t in section(report, "Assumptions and limits") if "ISO 9283" in t]
        assert len(iso) == 1
        text = iso[0]
        assert "position part" in text
        assert "pose accuracy" in text
        for left_out in ("repeatability", "compliance", "thermal drift", "backlash", "calibration",
                         "path accuracy"):
            assert left_out in text
        assert "orientation part is not assessed" in text
        assert "angle of the tool frame" not in text


def test_the_iso_9283_wording_names_orientation_only_with_an_orientation_limit():
    project = load_sample("robot-a")
    study = project.main
    if "max_angle" in {f.name for f in fields(RobotStudy)}:
        oriented = replace(study, max_angle=math.radians(0.05))
    else:  # until the requirement carries one: a study that has the attribute
        @dataclass(frozen=True)
        class Oriented(RobotStudy):
            max_angle: float | None = math.radians(0.05)

        oriented = Oriented(study.robot, study.radius, study.poses)
    report = build_report(project.replace_study(0, oriented), OPTIONS)
    assert report.summary["robots"][0]["orientation_limit"] == pytest.approx(math.radians(0.05))
    text = next(t for t in section(report, "Assumptions and limits") if "ISO 9283" in t)
    assert "position and the orientation parts" in text
    assert "angle of the tool frame" in text
    assert "not assessed" not in text
    assert text.endswith(iso9283_text(True))


def test_a_delta_only_report_has_no_iso_9283_serial_wording():
    report = build_report(load_sample("delta"), OPTIONS)
    assert not [t for t in texts(report) if "ISO 9283" in t]


def test_a_transfer_report_of_chain_robots_is_refused_naming_them():
    from robotol.app.report import ReportError

    family = load_sample("robot-family")
    chain = replace(family, studies=tuple(s.with_robot(dh_to_chain(s.robot)) for s in family.studies))
    with pytest.raises(ReportError, match="in chain \\(URDF\\) form have none"):
        build_report(chain, replace(OPTIONS, transfer=True))
