"""The scope setting, the delta work region and the cutting-plane loop with a certificate."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from robotol.core.allocation.first_allocation import autofix
from robotol.core.allocation.workspace_allocation import allocate_over_workspace
from robotol.core.delta import DeltaWorkRegion, design_tolerances
from robotol.core.delta.model import DeltaRobot
from robotol.core.delta.work_region import design_over_region, find_worst_f
from robotol.core.io.project import load_project, project_from_dict, project_to_dict
from robotol.core.model import CheckSettings, DHJoint, RobotStudy, SerialRobot, Tolerance
from robotol.core.workspace.scope import resolve_scope


def test_scope_is_workspace_whenever_joint_ranges_are_given():
    project = load_project("sample:robot-a")
    assert resolve_scope(None, studies=project.studies) == "workspace"
    free = dataclasses.replace(project.main.robot, joints=tuple(
        dataclasses.replace(j, qlim=None) for j in project.main.robot.joints))
    assert resolve_scope(None, studies=(project.main.with_robot(free),)) == "survey"
    assert resolve_scope("survey", studies=project.studies) == "survey"
    assert resolve_scope(None) == "survey"
    with pytest.raises(ValueError, match="scope"):
        resolve_scope("everywhere")


def test_scope_setting_round_trips_and_old_files_load():
    with pytest.raises(ValueError, match="check scope"):
        CheckSettings(scope="everywhere")
    project = load_project("sample:robot-a")
    doc = project_to_dict(project)
    assert "scope" not in doc["check"]  # automatic: the file stays as before
    assert project_from_dict(doc).check.scope is None
    doc["check"]["scope"] = "survey"
    again = project_from_dict(json.loads(json.dumps(doc)))
    assert again.check.scope == "survey"
    assert project_to_dict(again)["check"]["scope"] == "survey"


def test_delta_work_region_round_trips_and_drives_the_scope():
    delta = load_project("sample:delta").delta
    assert delta.work_region is None
    assert "work_region" not in delta.to_dict()
    assert resolve_scope(None, delta=delta) == "survey"
    region = dataclasses.replace(delta, work_region=DeltaWorkRegion(radius=300.0, z_range=(-800.0, -500.0)))
    assert DeltaRobot.from_dict(region.to_dict()) == region
    assert resolve_scope(None, delta=region) == "workspace"
    with pytest.raises(ValueError, match="z_range"):
        DeltaWorkRegion(z_range=(1.0, 0.0))
    with pytest.raises(ValueError, match="unknown"):
        DeltaWorkRegion.from_dict({"radius": 1.0, "height": 2.0})


def test_worst_f_search_finds_the_survey_design_failing_between_the_poses():
    delta = load_project("sample:delta").delta
    designed = design_tolerances(delta).robot
    search = find_worst_f(designed, samples=400)
    assert search.verdict == "fails"
    assert search.max_f > 0.1 > designed.f_max  # the 0.127 mm over the θ-limited workspace
    assert search.exceeding > 0
    assert search.failing[0] == search.worst_xyz
    # a cylinder inside the region keeps every sample inside it
    cylinder = DeltaWorkRegion(radius=200.0, z_range=(-800.0, -600.0))
    region = dataclasses.replace(designed, work_region=cylinder)
    small = find_worst_f(region, samples=200)
    x, y, z = small.worst_xyz
    assert np.hypot(x, y) <= 200.0 + 1e-9
    assert -800.0 <= z <= -600.0


def test_design_over_region_ends_with_the_certificates_verdict():
    delta = load_project("sample:delta").delta
    region = dataclasses.replace(delta, work_region=DeltaWorkRegion(radius=250.0))
    result = design_over_region(region, samples=400, budget=40)
    assert result.verdict == result.certificate.verdict in ("certified", "undecided")
    assert result.certificate.worst_f <= delta.f_max * (1 + 1e-9)  # no pose above f_max is left
    assert result.robot.poses == delta.poses  # the added poses are not saved as survey poses
    assert result.rounds[-1]["certificate"] == result.verdict
    assert result.reason


def _planar_robot():
    joints = (DHJoint(a=100.0, qlim=(-1.5, 1.5), tolerances={"a": Tolerance.symmetric(0.05)}),
              DHJoint(a=80.0, qlim=(-2.0, 2.0), tolerances={"a": Tolerance.symmetric(0.05)}))
    robot = SerialRobot(name="planar", joints=joints).with_tolerances(
        {"q1": Tolerance.symmetric(0.002), "q2": Tolerance.symmetric(0.002)})
    return RobotStudy(robot, 0.5, ((0.0, 1.8),))  # bent: the stretched arm is worse


def test_cutting_planes_with_a_certificate_end_certified_on_a_small_robot():
    study = _planar_robot()
    loop = allocate_over_workspace(study, rounds=6, method="autofix", allocator=autofix, levels=2,
                                   samples=2000, certify=True, time_limit=60)
    assert loop.certificate is not None
    assert loop.certificate.verdict == "certified"
    assert loop.passed
    assert loop.rounds[-1].certificate == "certified"
    assert len(loop.study.poses) > 1  # the single survey pose was not enough
    assert "certificate" in loop.to_dict()
