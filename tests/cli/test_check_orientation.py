"""``robotol check`` with an orientation limit: ``--max-angle`` in the project's angle unit,
the project file's ``max_angle``, the JSON keys and the text, run in-process."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import pytest

from robotol.app.cli import main
from robotol.core.io.project import load_project, save_project
from robotol.core.model import DisplaySettings
from robotol.core.serial.check import check_study


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(["check", "--scope", "survey", "--levels", "2", *argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_json_keys_are_null_without_a_limit(capsys):
    code, out, _ = run(capsys, "sample:robot-a", "--json")
    doc = json.loads(out)
    assert code == 0
    assert doc["max_angle"] is None
    assert doc["angle_limit"] is None
    for pose in doc["poses"]:
        assert pose["max_angle"] is None
        assert pose["outside_angle"] is None
        assert pose["worst_angle"] is None
        assert {"max_distance", "outside", "outside_percent", "worst"} <= set(pose)


def test_max_angle_in_degrees_matches_the_core_check(capsys):
    code, out, _ = run(capsys, "sample:robot-a", "--json", "--max-angle", "0.08")
    doc = json.loads(out)
    study = replace(load_project("sample:robot-a").main, max_angle=math.radians(0.08))
    exact = check_study(study, levels=2)
    assert doc["angle_limit"] == pytest.approx(math.radians(0.08), rel=1e-15)
    assert doc["max_angle"] == pytest.approx(exact.max_angle, rel=1e-12)
    assert [p["outside_angle"] for p in doc["poses"]] == [p.outside_angle for p in exact.poses]
    assert [p["outside"] for p in doc["poses"]] == [p.outside for p in exact.poses]
    assert doc["poses"][0]["worst_angle"] == pytest.approx(exact.poses[0].worst_angle)
    assert exact.outside_angle > 0
    assert doc["passed"] is False
    assert code == 1  # inside the sphere everywhere, but turned too far


def test_project_limit_in_rad_and_the_override(tmp_path, capsys):
    project = load_project("sample:robot-a")
    limited = replace(project, display=DisplaySettings(angle_unit="rad"),
                      studies=(replace(project.main, max_angle=1.0), *project.studies[1:]))
    path = tmp_path / "limited.robotol.json"
    save_project(limited, path)
    code, out, _ = run(capsys, str(path), "--json")
    doc = json.loads(out)
    assert (code, doc["angle_limit"], doc["passed"]) == (0, 1.0, True)
    assert all(p["outside_angle"] == 0 for p in doc["poses"])
    code, out, _ = run(capsys, str(path), "--json", "--max-angle", "0.0014")  # rad, the project's unit
    doc = json.loads(out)
    assert (code, doc["angle_limit"], doc["passed"]) == (1, 0.0014, False)
    code, out, _ = run(capsys, str(path), "--max-angle", "0.0014")
    assert "Largest angle 0.00150081 rad (limit 0.0014 rad) at pose 9" in out
    assert "max angle [rad]" in out
    assert "beyond the angle limit" in out


def test_text_shows_the_angle_in_degrees_only_with_a_limit(capsys):
    _, plain, _ = run(capsys, "sample:robot-a")
    assert "angle" not in plain
    _, out, _ = run(capsys, "sample:robot-a", "--max-angle", "0.1")
    assert "orientation limit 0.1°" in out
    assert "max angle [°]" in out
    assert "Largest angle 0.0859903° (limit 0.1°)" in out
    assert "Verdict: PASS" in out


@pytest.mark.parametrize("value", ["0", "-1", "181"])
def test_bad_max_angle_is_refused_in_the_projects_unit(capsys, value):
    code, out, err = run(capsys, "sample:robot-a", "--json", "--max-angle", value)
    assert code != 0
    assert out == ""
    assert "--max-angle must be > 0 and at most 180°" in err
