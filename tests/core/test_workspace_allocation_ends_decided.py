"""Issue 24 item 6: allocation and auto-fix in workspace scope end decided or with a stated reason.

The planar two-link robot's workspace error is checked independently by a dense grid of its
joint ranges (the exact check at every grid pose) against the loop's verdict.
"""

from __future__ import annotations

import numpy as np

from robotol.core.allocation.first_allocation import autofix
from robotol.core.allocation.workspace_allocation import allocate_over_workspace
from robotol.core.model import DHJoint, RobotStudy, SerialRobot, Tolerance
from robotol.core.serial.check import check_study


def _planar_robot() -> RobotStudy:
    joints = (DHJoint(a=100.0, qlim=(-1.5, 1.5), tolerances={"a": Tolerance.symmetric(0.05)}),
              DHJoint(a=80.0, qlim=(-2.0, 2.0), tolerances={"a": Tolerance.symmetric(0.05)}))
    robot = SerialRobot(name="planar", joints=joints).with_tolerances(
        {"q1": Tolerance.symmetric(0.002), "q2": Tolerance.symmetric(0.002)})
    return RobotStudy(robot, 0.5, ((0.0, 1.8),))


def _dense_max(study: RobotStudy) -> float:
    grid = [(float(a), float(b)) for a in np.linspace(-1.5, 1.5, 7) for b in np.linspace(-2.0, 2.0, 9)]
    return check_study(RobotStudy(study.robot, study.radius, tuple(grid)), levels=2).max_distance


def test_a_certified_loop_says_why_and_holds_on_a_dense_grid():
    loop = allocate_over_workspace(_planar_robot(), rounds=6, allocator=autofix, levels=2,
                                   samples=100, candidates=5,
                                   certify=True)
    assert loop.verdict == "certified"
    assert loop.exit_code == 0
    assert loop.reason.startswith("CERTIFIED: proven bound")
    assert _dense_max(loop.study) <= loop.certificate.upper_bound <= loop.study.radius
    assert loop.to_dict()["verdict"] == "certified"


def test_a_budget_too_small_to_prove_stops_not_proven_with_its_bound_and_the_cut_saved():
    loop = allocate_over_workspace(_planar_robot(), rounds=6, allocator=autofix, levels=2,
                                   samples=100, candidates=5,
                                   certify=True, budget=3)
    assert loop.certificate.verdict == "undecided"
    assert loop.verdict == "not_proven"
    assert loop.exit_code == 4
    assert loop.reason.startswith("NOT PROVEN: bound")
    assert "FAIL" not in loop.reason
    assert "% above r" in loop.reason
    # the worst pose of the undecided certificate was tried as a cut before stopping
    assert tuple(loop.certificate.worst.q) in loop.study.poses or "rounds" in loop.reason
    # no pose of a dense grid is above r: not proven is not a failure
    assert _dense_max(loop.study) <= loop.study.radius


def test_a_loop_out_of_rounds_says_so():
    loop = allocate_over_workspace(_planar_robot(), rounds=1, allocator=autofix, levels=2,
                                   samples=100, candidates=5,
                                   certify=True, budget=3)
    assert loop.reason.endswith("the budget of 1 rounds was spent") or loop.verdict == "certified"


def _project(tmp_path):
    from robotol.core.io.project import load_project, save_project

    path = tmp_path / "planar.robotol.json"
    save_project(load_project("sample:robot-a").replace_study(0, _planar_robot()), path)
    return path


def test_cli_autofix_not_proven_says_so_exits_4_and_saves_its_cuts(tmp_path, capsys):
    import json

    from robotol.app.cli import main
    from robotol.core.io.project import load_project

    path, out = _project(tmp_path), tmp_path / "out.robotol.json"
    code = main(["autofix", str(path), "--levels", "2", "--samples", "100", "--budget", "3", "--json",
                 "-o", str(out)])
    doc = json.loads(capsys.readouterr().out)
    assert doc["workspace"]["verdict"] == "undecided"
    assert doc["verdict"] == "not_proven"
    assert code == 4                                   # DESIGN.md: 4 for not proven
    assert doc["passed"] is False
    assert doc["message"].startswith("NOT PROVEN: bound")
    assert doc["survey_message"].startswith("passes")  # the survey step's words, kept apart
    saved = load_project(str(out)).studies[0]
    assert len(saved.poses) == 1 + len(doc["added_poses"]) > 1
    assert [list(q) for q in saved.poses[1:]] == doc["added_poses"]
    code = main(["autofix", str(path), "--levels", "2", "--samples", "100", "--budget", "3"])
    text = capsys.readouterr().out
    assert code == 4
    assert "Verdict (survey poses and workspace): NOT PROVEN" in text
    assert "\nVerdict: PASS" not in text                # the survey line is labelled as such
    assert "Survey-pose verdict: PASS" in text


def test_cli_autofix_certified_exits_0(tmp_path, capsys):
    import json

    from robotol.app.cli import main

    # The first fix leaves a worst pose within 0.1 % of r, which no budget proves quickly: that
    # round ends undecided, its worst pose is cut in, and the next round is certified.
    code = main(["autofix", str(_project(tmp_path)), "--levels", "2", "--samples", "100",
                 "--budget", "5000", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert doc["verdict"] == "pass"
    assert doc["workspace"]["verdict"] == "certified"
    assert code == 0
    assert doc["message"].startswith("CERTIFIED")
