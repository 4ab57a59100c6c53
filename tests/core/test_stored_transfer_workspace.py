"""Transfer and workspace results saved with a project (core/io/stored_results, issue 15 item 6).

The oracle of a round trip is the result it was written from: every field the Transfer
and Workspace tabs read comes back equal, through real JSON text.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import pytest

from robotol.core.io.project import ProjectFileError, load_sample, project_to_dict
from robotol.core.io.stored_results import (
    StoredResult,
    inputs_hash,
    json_safe,
    project_and_results_from_dict,
    results_from_dict,
    results_to_dict,
    transfer_from_dict,
    transfer_to_dict,
    workspace_from_dict,
    workspace_to_dict,
)
from robotol.core.model import AllocationSettings, CheckSettings
from robotol.core.similarity.transfer import transfer_family
from robotol.core.workspace.search import verify_workspace


@pytest.fixture(scope="module")
def family_project():
    """Robot A (the sample, with tolerances) followed by the bundled family's four targets."""
    a = load_sample("robot-a")
    return replace(a, studies=a.studies + load_sample("robot-family").studies)


@pytest.fixture(scope="module")
def family(family_project):
    p = family_project
    return transfer_family(p.studies[0], p.studies[1:], p.allocation, levels=p.check.levels)


@pytest.fixture(scope="module")
def verified():
    study = load_sample("robot-a").main
    return study, verify_workspace(study, samples=300, levels=3, map_joints=(2, 3), map_steps=7)


def _through_json(doc):
    return json.loads(json.dumps(doc, allow_nan=False))


def _with_length(project, index, joint, a):
    study = project.studies[index]
    joints = list(study.robot.joints)
    joints[joint] = replace(joints[joint], a=a)
    return project.replace_study(index, study.with_robot(replace(study.robot, joints=tuple(joints))))


# ---- Transfer


def test_a_family_transfer_round_trips_what_the_transfer_tab_reads(family):
    back = transfer_from_dict(_through_json(transfer_to_dict(family)))
    assert back.sample == family.sample
    assert [dict(row) for row in back.summary] == [dict(row) for row in family.summary]
    assert back.passed == family.passed
    assert len(back.results) == len(family.results) == 4
    for old, new in zip(family.results, back.results, strict=True):
        assert new.name == old.name
        assert new.robot == old.robot  # what Apply puts in the project
        assert new.tolerances == old.tolerances
        assert new.study == old.study
        assert new.problem == old.problem
        assert new.cost == old.cost
        assert new.verdict == old.verdict
        assert new.working.to_dict() == old.working.to_dict()
        assert new.check.to_dict() == old.check.to_dict()
        assert [p.worst_index for p in new.check.poses] == [p.worst_index for p in old.check.poses]
        assert new.classification == old.classification
    assert transfer_to_dict(back) == transfer_to_dict(family)
    problems = {r.problem for r in family.results}
    assert problems == {1, 2, 3}  # no intermediate robot, B with m, C with its radius search
    searched = [r for r in back.results if r.working.intermediate is not None
                and r.working.intermediate.radius_search is not None]
    assert searched
    assert all(len(r.working.intermediate.radius_search.per_pose) == len(r.check.poses)
                            for r in searched)


def test_the_transfer_hash_follows_sample_targets_and_settings_only(family_project):
    p = family_project
    sample = p.studies[0].robot.name
    base = inputs_hash("transfer", p, sample)
    assert inputs_hash("transfer", replace(p, name="renamed"), sample) == base
    assert inputs_hash("transfer", replace(p, check=replace(p.check, max_combinations=10**6)), sample) == base
    target_a = p.studies[1].robot.joints[1].a
    changed = [
        _with_length(p, 1, 1, target_a + 1.0),  # a target's length
        _with_length(p, 0, 1, p.studies[0].robot.joints[1].a + 1.0),  # the sample's
        replace(p, check=replace(p.check, levels=2)),
        replace(p, allocation=AllocationSettings(link_share=0.4)),
        replace(p, studies=p.studies[:-1]),  # a target fewer
        p.replace_study(2, replace(p.studies[2], radius=p.studies[2].radius * 2)),
    ]
    hashes = [inputs_hash("transfer", q, sample) for q in changed]
    assert base not in hashes
    assert len(set(hashes)) == len(hashes)
    with pytest.raises(ValueError, match="sample"):
        inputs_hash("transfer", p, p.studies[1].robot.name)  # not the sample robot
    item = StoredResult("transfer", sample, base, {})
    assert item.is_current(p)
    assert not item.is_current(changed[0])


# ---- Workspace


def test_a_workspace_search_and_its_map_round_trip(verified):
    study, v = verified
    doc = _through_json(workspace_to_dict(study, v.workspace, v.accuracy_map))
    back_study, back, amap = workspace_from_dict(doc)
    assert back_study == study
    assert back == v.workspace  # every field, the worst pose's check included
    assert back.worst.worst_point == v.workspace.worst.worst_point
    assert back.worst.worst_index == v.workspace.worst.worst_index
    assert amap.to_dict() == v.accuracy_map.to_dict()
    assert (amap.joint_x, amap.joint_y, amap.error_grid.shape) == (2, 3, (7, 7))
    assert (amap.error_grid == v.accuracy_map.error_grid).all()
    assert workspace_from_dict(_through_json(workspace_to_dict(study, v.workspace)))[2] is None


def test_the_workspace_hash_follows_the_robot_ranges_poses_limit_and_search(verified):
    study, v = verified
    project = load_sample("robot-a")
    name = study.robot.name
    doc = workspace_to_dict(study, v.workspace, v.accuracy_map)
    base = inputs_hash("workspace", project, name, doc)
    joints = list(study.robot.joints)
    joints[0] = replace(joints[0], qlim=(-1.0, 1.0))
    ranged = study.with_robot(replace(study.robot, joints=tuple(joints)))
    same = [replace(project, name="renamed"), replace(project, allocation=AllocationSettings(link_share=0.4)),
            replace(project, check=replace(project.check, scope="survey"))]
    assert all(inputs_hash("workspace", q, name, doc) == base for q in same)
    changed = [
        project.replace_study(0, ranged),  # a joint range
        project.replace_study(0, replace(study, radius=study.radius * 2)),
        project.replace_study(0, replace(study, poses=study.poses[:-1])),
        project.replace_study(0, replace(study, max_angle=0.01)),  # an orientation limit
        _with_length(project, 0, 1, study.robot.joints[1].a + 1.0),
        replace(project, check=CheckSettings(levels=2)),
        replace(project, check=replace(project.check, max_combinations=10**6)),
    ]
    hashes = [inputs_hash("workspace", q, name, doc) for q in changed]
    searched = {**doc, "workspace": {**doc["workspace"], "screened": 301}}
    reseeded = {**doc, "workspace": {**doc["workspace"], "seed": 7}}
    hashes += [inputs_hash("workspace", project, name, d) for d in (searched, reseeded)]
    assert base not in hashes
    assert len(set(hashes)) == len(hashes)
    item = StoredResult("workspace", name, base, doc)
    assert item.is_current(project)
    assert not item.is_current(changed[0])
    assert not StoredResult("workspace", name, base, {}).is_current(project)  # no search: not current


# ---- The section: total readers, tolerant of newer kinds


def test_the_results_section_carries_both_kinds_and_skips_unknown_ones(family, family_project, verified):
    study, v = verified
    p = family_project
    digest = inputs_hash("transfer", p, "robot-a")
    items = [StoredResult("transfer", "robot-a", digest, transfer_to_dict(family)),
             StoredResult("workspace", "robot-a", "h", workspace_to_dict(study, v.workspace, v.accuracy_map))]
    section = _through_json(results_to_dict(items))
    section["items"].insert(1, {"kind": "from-a-newer-robotol", "robot": 3, "anything": [1]})
    read = results_from_dict(section)
    assert [(r.kind, r.robot, r.inputs) for r in read] == [(i.kind, i.robot, i.inputs) for i in items]
    assert read[0].is_current(p)
    doc = {**project_to_dict(p), "results": section}
    project, stored = project_and_results_from_dict(_through_json(doc))
    assert project == p
    assert len(stored) == 2
    old = project_to_dict(p)  # no results at all: an old file
    assert project_and_results_from_dict(old)[1] == ()


@pytest.mark.parametrize(("kind", "spoil"), [
    ("transfer", lambda d: d.update(robots="no")),
    ("transfer", lambda d: d["robots"][0]["working"].update(k="big")),
    ("transfer", lambda d: d["robots"][0].update(name="someone-else")),
    ("transfer", lambda d: d["robots"][1]["working"]["first_approximation"]["tolerances"].update(d1=[1])),
    ("transfer", lambda d: d["summary"].pop()),
    ("workspace", lambda d: d["accuracy_map"].update(error_grid=[[1.0, 2.0]])),
    ("workspace", lambda d: d["workspace"]["worst"].update(q=[0.0])),
    ("workspace", lambda d: d["workspace"].pop("candidates")),
    ("workspace", lambda d: d["study"].update(poses="none")),
])
def test_a_malformed_transfer_or_workspace_names_the_item(kind, spoil, family, verified):
    study, v = verified
    doc = (transfer_to_dict(family) if kind == "transfer"
           else workspace_to_dict(study, v.workspace, v.accuracy_map))
    doc = _through_json(doc)
    spoil(doc)
    good = StoredResult("check", "robot-a", "x", {})  # not read: only its kind is checked
    section = results_to_dict([StoredResult(kind, "robot-a", "x", doc)])
    section["items"].insert(0, {**results_to_dict([good])["items"][0], "kind": "delta"})
    with pytest.raises(ProjectFileError, match=rf"\[1\]: malformed {kind} result"):
        results_from_dict(section, "p.robotol.json")


def test_non_finite_numbers_are_stored_as_null_and_read_as_nan(family):
    doc = transfer_to_dict(family)
    doc["robots"][0]["cost"] = doc["robots"][0]["working"]["cost"] = None
    doc["summary"][0]["cost"] = None
    back = transfer_from_dict(_through_json(doc))
    assert math.isnan(back.results[0].cost)
    assert math.isnan(back.results[0].working.cost)
    assert math.isnan(back.summary[0]["cost"])
    assert json_safe({"a": [1.0, float("inf"), {"b": float("nan")}], "c": (2,)}) == {
        "a": [1.0, None, {"b": None}], "c": [2]}
    assert json.dumps(transfer_to_dict(back), allow_nan=False)  # and it can be written again
