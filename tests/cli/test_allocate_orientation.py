"""``robotol allocate/autofix/check --workspace`` with an orientation limit: ``--max-angle`` in the
project's angle unit, the JSON keys and the text, run in-process against the core results."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import pytest

from robotol.app.cli import main
from robotol.core.allocation.first_allocation import allocate, autofix
from robotol.core.io.project import load_project, save_project
from robotol.core.model import DisplaySettings
from robotol.core.serial.check import check_study

PROJECT = load_project("sample:robot-a")
ROBOT_A = PROJECT.main


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_allocate_with_max_angle_in_degrees_is_the_core_allocation(capsys):
    code, out, _ = run(capsys, "allocate", "sample:robot-a", "--scope", "survey", "--levels", "2",
                       "--max-angle", "0.08", "--json")
    doc = json.loads(out)
    core = allocate(replace(ROBOT_A, max_angle=math.radians(0.08)), PROJECT.allocation, levels=2)
    assert code == 0
    assert doc["angle_limit"] == pytest.approx(math.radians(0.08), rel=1e-15)
    assert doc["max_angle"] == pytest.approx(core.check.max_angle, rel=1e-12)
    assert doc["max_angle"] <= doc["angle_limit"]
    assert doc["cost"] == pytest.approx(core.cost, rel=1e-12)
    assert doc["groups"]["joint"]["angle_share"] == pytest.approx(math.radians(0.08))
    # an independent exact check of the printed tolerances against both limits
    tolerances = {pid: tuple(v) for pid, v in doc["tolerances"].items()}
    robot = ROBOT_A.robot.with_tolerances(tolerances, clear=True)
    again = check_study(replace(ROBOT_A, robot=robot, max_angle=doc["angle_limit"]), levels=2)
    assert again.passed


def test_allocate_text_shows_the_angle_in_the_project_unit(capsys):
    _, out, _ = run(capsys, "allocate", "sample:robot-a", "--scope", "survey", "--levels", "2",
                    "--max-angle", "0.08")
    assert "orientation limit 0.08°" in out
    assert "Largest angle" in out
    assert "(limit 0.08°)" in out


def test_allocate_without_a_limit_prints_no_angle(capsys):
    code, out, _ = run(capsys, "allocate", "sample:robot-a", "--scope", "survey", "--levels", "2")
    assert code == 0
    assert "angle" not in out.lower().replace("angle_unit", "")


def test_autofix_with_max_angle_in_rad(tmp_path, capsys):
    project = replace(load_project("sample:robot-a"), display=DisplaySettings(angle_unit="rad"))
    path = tmp_path / "rad.robotol.json"
    save_project(project, path)
    code, out, _ = run(capsys, "autofix", str(path), "--scope", "survey", "--levels", "2",
                       "--max-angle", "0.0012", "--json")
    doc = json.loads(out)
    core = autofix(replace(ROBOT_A, max_angle=0.0012), PROJECT.allocation, levels=2)
    assert code == 0
    assert doc["passed"] is True
    assert doc["angle_limit"] == 0.0012
    assert doc["max_angle"] == pytest.approx(core.check.max_angle, rel=1e-12)
    assert doc["max_angle"] <= 0.0012
    assert [s["max_angle"] for s in doc["steps"]] == pytest.approx([s.max_angle for s in core.steps])
    _, text, _ = run(capsys, "autofix", str(path), "--scope", "survey", "--levels", "2",
                     "--max-angle", "0.0012")
    assert "max angle [rad]" in text
    assert "(limit 0.0012 rad)" in text


@pytest.mark.parametrize("value", ["0", "-1", "200"])
def test_bad_max_angle_is_refused_with_its_unit(capsys, value):
    code, _, err = run(capsys, "allocate", "sample:robot-a", "--scope", "survey", "--max-angle", value)
    assert code == 2
    assert "--max-angle must be > 0 and at most 180°" in err


def test_check_workspace_reports_the_worst_angle(capsys):
    code, out, _ = run(capsys, "check", "sample:robot-a", "--scope", "survey", "--levels", "2",
                       "--workspace", "--samples", "2000", "--max-angle", "0.08", "--json")
    doc = json.loads(out)
    search = doc["workspace"]
    assert search["angle_limit"] == pytest.approx(math.radians(0.08))
    assert search["max_angle"] >= doc["max_angle"] * (1 - 1e-12)  # the survey poses are searched too
    assert search["worst_angle"]["max_angle"] == search["max_angle"]
    assert code == 1  # robot A's Table 2 set turns the tool by more than 0.08°
    _, text, _ = run(capsys, "check", "sample:robot-a", "--scope", "survey", "--levels", "2",
                     "--workspace", "--samples", "2000", "--max-angle", "0.08")
    assert "Largest angle found" in text
    assert "(limit 0.08°)" in text
