"""``robotol check P --workspace [--samples N] [--json]`` (issue 8), run in-process."""

from __future__ import annotations

import json

import numpy as np
import pytest

from robotol.app.cli import main
from robotol.core.io.project import load_project, save_project
from robotol.core.serial.check import check_study, scan_pose
from robotol.core.serial.kinematics import tool_position

SAMPLES = 4000


def run_json(capsys, *argv: str) -> tuple[int, dict]:
    code = main(["check", "--scope", "survey", *argv, "--json"])
    out = capsys.readouterr().out
    return code, json.loads(out)


def test_json_adds_workspace_beside_the_survey_results(capsys):
    code, doc = run_json(capsys, "sample:robot-a", "--workspace", "--samples", str(SAMPLES),
                         "--levels", "2")
    # The survey part is exactly what check --json prints without --workspace.
    plain_code, plain = run_json(capsys, "sample:robot-a", "--levels", "2")
    assert {k: v for k, v in doc.items() if k != "workspace"} == plain
    for key in ("radius", "levels", "passed", "poses"):
        assert key in doc
    workspace = doc["workspace"]
    assert workspace["screened"] == SAMPLES
    assert isinstance(workspace["exceeding"], int)
    assert 0 <= workspace["exceeding"] <= SAMPLES
    worst = workspace["worst"]
    assert len(worst["q"]) == 6
    # Its largest distance is the exact one at that pose: recheck by plain FK of all corners.
    study = load_project("sample:robot-a").main
    robot = study.robot
    tolerances = robot.tolerances()
    ids = list(tolerances)
    corners = np.array(np.meshgrid(*[(tolerances[p].lower, tolerances[p].upper) for p in ids],
                                       indexing="ij")).reshape(len(ids), -1)
    q = np.broadcast_to(np.array(worst["q"]), (corners.shape[1], 6))
    perturbed = tool_position(robot, q, {p: corners[k] for k, p in enumerate(ids)})
    nominal = tool_position(robot, np.array(worst["q"]))
    assert worst["max_distance"] == pytest.approx(
        np.linalg.norm(perturbed - nominal, axis=1).max(), rel=1e-10)
    # The workspace worst is at least as bad as every survey pose (they are among its candidates).
    assert worst["max_distance"] >= max(p["max_distance"] for p in doc["poses"]) - 1e-12
    passed = doc["passed"] and worst["max_distance"] <= doc["radius"]
    assert code == plain_code == (0 if passed else 1)


def test_exit_code_fails_when_only_the_workspace_fails(tmp_path, capsys):
    project = load_project("sample:robot-a")
    study = project.main
    survey = check_study(study, levels=2).max_distance
    # A radius between the survey poses' worst and a pose found elsewhere in the ranges.
    elsewhere = scan_pose(study.robot, (0.0, 0.31, -1.97, 0.6, 1.3, 0.0), 1.0, levels=2).max_distance
    assert elsewhere > survey
    radius = 0.5 * (survey + elsewhere)
    path = tmp_path / "tight.robotol.json"
    save_project(project.replace_study(0, type(study)(study.robot, radius, study.poses)), path)

    code, doc = run_json(capsys, str(path), "--levels", "2")
    assert code == 0
    assert doc["passed"]
    code, doc = run_json(capsys, str(path), "--levels", "2", "--workspace", "--samples", str(SAMPLES))
    assert doc["passed"]  # the survey poses still pass ...
    assert doc["workspace"]["worst"]["max_distance"] > radius  # ... the workspace does not
    assert not doc["workspace"]["passed"]
    assert code == 1


def test_text_report_appends_the_workspace_section(capsys):
    assert main(["check", "--scope", "survey", "sample:robot-a", "--levels", "2"]) == 0
    plain = capsys.readouterr().out
    assert "Workspace" not in plain
    code = main(["check", "--scope", "survey",
                 "sample:robot-a", "--levels", "2", "--workspace", "--samples", "3000"])
    text = capsys.readouterr().out
    assert text.startswith(plain)
    assert "3,000 random poses" in text
    assert "Worst pose found" in text
    assert ("Workspace search: no pose above r found (searched, not certified" in text) == (code == 0)


@pytest.mark.parametrize(("argv", "message"), [
    (["--samples", "100"], "add --workspace"),
    (["--workspace", "--samples", "0"], "--samples must be >= 1"),
])
def test_bad_flags_give_a_clear_error(capsys, argv, message):
    code = main(["check", "--scope", "survey", "sample:robot-a", *argv])
    captured = capsys.readouterr()
    assert code == 2
    assert message in captured.err
    assert captured.out == ""
