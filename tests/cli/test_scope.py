"""``--scope survey|workspace`` on every command (issue 16 items 1, 2 and 4)."""

from __future__ import annotations

import dataclasses
import json

import pytest

from robotol.app.cli import main
from robotol.core.delta import DeltaWorkRegion
from robotol.core.io.project import load_project, save_project
from robotol.core.model import Tolerance

TABLE_11 = {"d1": 0.100, "a1": 0.100, "a2": 0.096, "a3": 0.104, "d4": 0.100, "d6": 0.382}


def _project_with(tmp_path, tolerances=None, scale=None, name="p.robotol.json"):
    project = load_project("sample:robot-a")
    robot = project.main.robot
    if tolerances is not None:
        robot = robot.with_tolerances({p: Tolerance.symmetric(h) for p, h in tolerances.items()})
    if scale is not None:
        robot = robot.with_tolerances({p: t.scaled(scale) for p, t in robot.tolerances().items()})
    path = tmp_path / name
    save_project(project.replace_study(0, project.main.with_robot(robot)), path)
    return path


def _json(capsys, argv):
    code = main(argv)
    return code, json.loads(capsys.readouterr().out)


def test_check_survey_scope_names_it_and_bounds_the_box_at_every_pose(capsys):
    code, doc = _json(capsys, ["check", "sample:robot-a", "--scope", "survey", "--json"])
    assert code == 0
    assert doc["scope"] == "survey"
    assert "workspace" not in doc
    for pose in doc["poses"]:
        assert pose["max_distance"] <= pose["box_upper_bound"] < pose["max_distance"] + 0.01
    assert doc["box_gap"]["box_upper_bound"] == max(p["box_upper_bound"] for p in doc["poses"])
    main(["check", "sample:robot-a", "--scope", "survey"])
    out = capsys.readouterr().out
    assert "PASS at the 10 survey poses" in out
    assert "continuous tolerance box" in out


def test_check_workspace_scope_certifies_a_tolerance_set_with_margin(tmp_path, capsys):
    path = _project_with(tmp_path, scale=0.5)
    code, doc = _json(capsys, ["check", str(path), "--json"])   # joint ranges given: workspace
    assert code == 0
    assert doc["scope"] == "workspace"
    assert doc["passed"] is True
    ws = doc["workspace"]
    assert ws["verdict"] == "certified"
    assert {"worst", "screened", "exceeding", "upper_bound"} <= set(ws)
    assert ws["worst"]["distance"] <= ws["upper_bound"] <= 1.0


def test_check_workspace_scope_fails_table_11_at_the_known_pose(tmp_path, capsys):
    path = _project_with(tmp_path, tolerances=TABLE_11)
    code, doc = _json(capsys, ["check", str(path), "--scope", "workspace", "--json"])
    assert code == 1
    assert doc["passed"] is False
    assert doc["workspace"]["verdict"] == "fails"
    assert doc["workspace"]["worst"]["distance"] == pytest.approx(1.0986, abs=2e-4)
    main(["check", str(path), "--scope", "workspace"])
    assert "FAILS over the workspace (joint ranges) at q = (" in capsys.readouterr().out


def test_check_undecided_states_the_bound_and_its_gap(capsys):
    code, doc = _json(capsys, ["check", "sample:robot-a", "--json", "--budget", "3"])
    assert code == 4  # not proven: neither a pass nor a failure (DESIGN.md, exit codes)
    assert doc["passed"] is False
    assert doc["verdict"] == "not_proven"
    assert doc["headline"].startswith("NOT PROVEN")
    assert doc["workspace"]["verdict"] == "undecided"
    assert doc["combined_verdict"] == "not_proven"
    assert doc["workspace"]["boxes"] == 3
    assert doc["workspace"]["worst"]["max_distance"] < 1.0
    assert doc["workspace"]["upper_bound"] > 1.0
    assert doc["headline"].startswith("NOT PROVEN over the workspace (joint ranges): bound ")
    assert "% above r" in doc["headline"]
    assert "FAIL" not in doc["headline"]
    main(["check", "sample:robot-a", "--budget", "3"])
    out = capsys.readouterr().out
    assert "NOT PROVEN over the workspace (joint ranges): bound" in out
    assert "no pose above r found" in out
    assert "FAIL" not in out


def test_the_project_setting_chooses_the_scope(tmp_path, capsys):
    import dataclasses

    project = load_project("sample:robot-a")
    path = tmp_path / "s.robotol.json"
    save_project(dataclasses.replace(project, check=dataclasses.replace(project.check, scope="survey")), path)
    code, doc = _json(capsys, ["check", str(path), "--json"])
    assert code == 0
    assert doc["scope"] == "survey"
    assert "workspace" not in doc


@pytest.mark.parametrize("command", ["check", "allocate", "autofix", "transfer", "delta-design",
                                     "report", "export"])
def test_every_command_takes_scope(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    assert "--scope {survey,workspace}" in capsys.readouterr().out


def test_nothing_to_verify_is_no_pass_in_check_report_and_export(tmp_path, capsys):
    assert main(["check", "sample:robot-family", "--scope", "workspace"]) == 3
    assert "NOTHING TO VERIFY" in capsys.readouterr().out
    code, doc = _json(capsys, ["report", "sample:robot-family", "-o", str(tmp_path / "r.html"),
                               "--no-plots", "--json"])
    assert code == 3
    assert doc["passed"] is False
    assert {r["verdict"] for r in doc["robots"]} == {"nothing to verify"}
    html = (tmp_path / "r.html").read_text(encoding="utf-8")
    assert "NOTHING TO VERIFY" in html
    assert "PASS" not in html.replace("PASS —", "")
    assert main(["export", "sample:robot-family", str(tmp_path / "f.xlsx"), "--no-combinations"]) == 3
    assert "nothing to verify" in capsys.readouterr().out
    from openpyxl import load_workbook

    readme = load_workbook(tmp_path / "f.xlsx", read_only=True)["Read me"]
    texts = [str(c.value) for row in readme.iter_rows() for c in row if c.value]
    assert any(t.startswith("NOTHING TO VERIFY at the 10 survey poses") for t in texts)
    assert not any(t.startswith("PASS") for t in texts)


def test_allocate_in_workspace_scope_loops_and_certifies(tmp_path, capsys):
    code, doc = _json(capsys, ["allocate", "sample:robot-a", "--levels", "2", "--json",
                               "--time-limit", "60"])
    assert doc["scope"] == "workspace"
    assert doc["rounds"]
    assert doc["workspace"]["verdict"] in ("certified", "undecided", "fails")
    assert doc["passed"] == (doc["check"]["passed"] and doc["workspace"]["verdict"] == "certified")
    assert code == {"pass": 0, "fail": 1, "not_proven": 4}[doc["verdict"]]
    assert doc["reason"]


def test_delta_design_over_the_work_region(tmp_path, capsys):
    code, doc = _json(capsys, ["delta-design", "sample:delta", "--scope", "workspace", "--json",
                               "--samples", "600", "--budget", "40"])
    assert doc["scope"] == "workspace"
    assert doc["workspace"]["verdict"] == "undecided"  # 40 cells do not prove the whole workspace
    assert doc["verdict"] == "not_proven"
    assert code == 4
    assert doc["passed"] is False
    bound = doc["workspace"]["upper_bound"]
    assert bound is None or bound > doc["check"]["f_max"]
    assert doc["workspace"]["headline"].startswith("NOT PROVEN")
    assert doc["workspace"]["worst"]["f"] <= doc["check"]["f_max"] * (1 + 1e-9)
    assert doc["added_poses"]  # the survey poses alone do not hold over the workspace
    code, survey = _json(capsys, ["delta-design", "sample:delta", "--json"])
    assert survey["scope"] == "survey"
    assert doc["cost"] > survey["cost"]


def test_delta_design_certifies_a_small_work_region_and_saves_it(tmp_path, capsys):
    project = load_project("sample:delta")
    cylinder = DeltaWorkRegion(radius=100.0, z_range=(-820.0, -760.0))
    region = dataclasses.replace(project.delta, work_region=cylinder)
    path = tmp_path / "delta.robotol.json"
    save_project(dataclasses.replace(project, delta=region), path)
    out = tmp_path / "out.robotol.json"
    code, doc = _json(capsys, ["delta-design", str(path), "--json", "--samples", "200", "--budget", "2000",
                               "-o", str(out)])
    assert doc["scope"] == "workspace"
    assert doc["workspace"]["verdict"] == "certified"
    assert doc["verdict"] == "pass"
    assert code == 0
    assert doc["passed"] is True
    assert doc["workspace"]["upper_bound"] <= doc["check"]["f_max"] * (1 + 1e-9)
    assert load_project(str(out)).delta.work_region == region.work_region
    code = main(["delta-design", str(path), "--samples", "200", "--budget", "2000"])
    text = capsys.readouterr().out
    assert code == 0
    assert "Work-region verdict: CERTIFIED over the work region" in text


def test_report_in_workspace_scope_states_the_certificate(tmp_path, capsys):
    path = _project_with(tmp_path, scale=0.5)
    code, doc = _json(capsys, ["report", str(path), "-o", str(tmp_path / "r.html"), "--no-plots",
                               "--json", "--levels", "2"])
    assert code == 0
    assert doc["scope"] == "workspace"
    assert doc["robots"][0]["workspace"]["verdict"] == "certified"
    assert doc["passed"] is True
    html = (tmp_path / "r.html").read_text(encoding="utf-8")
    assert "CERTIFIED over the workspace (joint ranges)" in html


def test_transfer_in_workspace_scope_lists_the_workspace_autofix_as_its_own_step(capsys):
    code, doc = _json(capsys, ["transfer", "sample:robot-a", "--target", "sample:robot-d", "--levels",
                               "2", "--json", "--budget", "300", "--samples", "2000"])
    assert doc["scope"] == "workspace"
    robot = doc["robots"][0]
    assert robot["working"] == doc["working"]  # the paper's working is unchanged
    assert set(robot["workspace_autofix"]) >= {"rounds", "added_poses", "search", "check"}
    assert robot["survey_tolerances"] != robot["tolerances"] or not robot["workspace_autofix"]["added_poses"]
    assert robot["workspace"]["verdict"] in ("certified", "undecided", "fails")
    assert code == (0 if doc["passed"] else 1)


def test_transfer_refuses_a_workspace_search_without_samples(capsys):
    code = main(["transfer", "sample:robot-a", "--target", "sample:robot-d", "--levels", "2",
                 "--scope", "workspace", "--samples", "0"])
    assert code == 2
    assert "--samples must be >= 1, got 0" in capsys.readouterr().err
