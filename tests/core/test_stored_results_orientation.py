"""Stored results keep the orientation figures of a check: save, reopen, compare (issue 15 item 6)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import pytest

from robotol.core.io.project import ProjectFileError, load_sample
from robotol.core.io.stored_results import (
    StoredResult,
    check_from_dict,
    check_to_dict,
    inputs_hash,
    load_project_and_results,
    save_project_with_results,
)
from robotol.core.serial.check import check_study

LIMIT = math.radians(0.08)


@pytest.fixture(scope="module")
def limited():
    project = load_sample("robot-a")
    project = project.replace_study(0, dataclasses.replace(project.main, max_angle=LIMIT))
    return project, check_study(project.main, levels=2)


def _stored(project, check):
    return StoredResult("check", project.main.robot.name, inputs_hash("check", project, "robot-a"),
                        check_to_dict(check))


def test_a_saved_check_with_a_limit_reopens_with_every_angle_field(tmp_path: Path, limited) -> None:
    project, check = limited
    assert check.outside_angle > 0  # robot A turns past 0.08° at some poses
    path = tmp_path / "p.robotol.json"
    save_project_with_results(project, [_stored(project, check)], path)
    back, results = load_project_and_results(path)
    assert back.main.max_angle == LIMIT
    (stored,) = results
    assert stored.is_current(back)
    again = check_from_dict(stored.result)
    assert again.angle_limit == LIMIT
    assert again.max_angle == check.max_angle
    assert again.worst_angle_pose == check.worst_angle_pose
    assert again.outside_angle == check.outside_angle
    assert again.passed == check.passed
    for a, b in zip(again.poses, check.poses, strict=True):
        assert (a.max_angle, a.outside_angle, a.worst_angle, a.worst_angle_index, a.angle_limit) == (
            b.max_angle, b.outside_angle, b.worst_angle, b.worst_angle_index, b.angle_limit)
        assert (a.max_distance, a.outside, a.worst_index) == (b.max_distance, b.outside, b.worst_index)
    assert again.to_dict() == check.to_dict()
    # A new limit makes the stored check out of date.
    changed = back.replace_study(0, dataclasses.replace(back.main, max_angle=2 * LIMIT))
    assert not stored.is_current(changed)


def test_a_check_stored_without_orientation_still_loads_as_position_only(tmp_path: Path) -> None:
    project = load_sample("robot-a")
    check = check_study(project.main, levels=2)
    doc = check_to_dict(check)
    for key in ("max_angle", "angle_limit"):
        doc.pop(key)
    for pose in doc["poses"]:
        for key in ("max_angle", "outside_angle", "worst_angle"):
            pose.pop(key)
    path = tmp_path / "old.robotol.json"
    save_project_with_results(project, [StoredResult("check", "robot-a", "x", doc)], path)
    again = check_from_dict(load_project_and_results(path)[1][0].result)
    assert again.angle_limit is None
    assert again.max_angle is None
    assert again.max_distance == check.max_distance


@pytest.mark.parametrize(("key", "value"), [("angle_limit", "wide"), ("angle_limit", -1.0),
                                            ("max_angle", "x")])
def test_a_malformed_angle_is_refused(tmp_path: Path, limited, key: str, value: object) -> None:
    project, check = limited
    path = tmp_path / "bad.robotol.json"
    save_project_with_results(project, [_stored(project, check)], path)
    doc = json.loads(path.read_text())
    result = doc["results"]["items"][0]["result"]
    (result if key == "angle_limit" else result["poses"][0])[key] = value
    path.write_text(json.dumps(doc))
    with pytest.raises(ProjectFileError, match=key):
        load_project_and_results(path)
