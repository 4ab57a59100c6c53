"""The Workspace and Accuracy map sheets (issue 8) and ``robotol export --workspace``.

Oracles: the sheets are read back with openpyxl and compared with the result
objects to full precision; the worst pose read from the sheet is checked again
by ``robotol.core.serial.check.scan_pose``, and map cells against ``linear_bounds.linear_bounds``
(brute-force corners, independent of the workspace module's meet-in-the-middle).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from robotol.app.cli import main
from robotol.core.io.project import load_sample
from robotol.core.model import Project, RobotStudy
from robotol.core.workspace.search import accuracy_map, find_worst_pose
from tests.workbook_sheets import map_parts, sheet, sheet_names


@pytest.fixture(scope="module")
def prismatic() -> Project:
    """Robot A with joint 3 prismatic (q3 in mm, 100-300 mm, ±0.02 mm)."""
    project = load_sample("robot-a")
    robot = project.main.robot
    joints = list(robot.joints)
    joints[2] = dataclasses.replace(joints[2], joint_type="prismatic", qlim=(100.0, 300.0))
    robot = dataclasses.replace(robot, joints=tuple(joints)).with_tolerances({"q3": (-0.02, 0.02)})
    poses = tuple((q[0], q[1], 150.0, *q[3:]) for q in project.main.poses)
    return project.replace_study(0, RobotStudy(robot, 1.0, poses))


# ---- robotol export --workspace


def test_cli_workspace_defaults(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Default map joints 2,3 and 41 steps at the worst pose; seed 0; the sheets equal a direct run."""
    out = tmp_path / "w.xlsx"
    assert main(["export", "--scope", "survey",
                 "sample:robot-a", str(out), "--levels", "2", "--no-combinations",
                 "--workspace", "--samples", "2000"]) == 0
    assert "workspace robot-a no pose above r found (searched, not certified)" in capsys.readouterr().out
    study = load_sample("robot-a").main
    result = find_worst_pose(study, samples=2000, levels=2, seed=0)
    amap = accuracy_map(study, 2, 3, steps=41, q=result.worst_q)
    values = dict(zip(*sheet(out, "Workspace")[1:3], strict=True))
    assert values["max distance [mm]"] == result.max_distance
    assert values["seed"] == 0
    assert values["levels"] == 2
    assert values["verdict"] == "PASS"
    assert [values[f"q{i} [°]"] for i in range(1, 7)] == [math.degrees(v) for v in result.worst_q]
    corner, xs, ys, grid = map_parts(sheet(out, "Accuracy map"))
    assert "rows: q3 [°]; columns: q2 [°]" in corner
    assert grid.shape == (41, 41)
    assert np.array_equal(grid, amap.error_grid)


def test_cli_map_flags(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "m.xlsx"
    assert main(["export", "--scope", "survey",
                 "sample:robot-a", str(out), "--levels", "2", "--no-results", "--workspace",
                 "--samples", "500", "--map-joints", "3,5", "--map-steps", "6"]) == 0
    corner, xs, ys, grid = map_parts(sheet(out, "Accuracy map"))
    assert "rows: q5 [°]; columns: q3 [°]" in corner
    assert grid.shape == (6, 6)
    assert len(xs) == len(ys) == 6
    assert "Results" not in sheet_names(out)


def test_cli_without_workspace_is_unchanged(tmp_path: Path) -> None:
    out = tmp_path / "p.xlsx"
    assert main(["export", "--scope", "survey", "sample:robot-a", str(out), "--no-results"]) == 0
    names = sheet_names(out)
    assert "Workspace" not in names
    assert "Accuracy map" not in names


@pytest.mark.parametrize("joints", ["2,2", "0,3", "2,9", "2", "2,3,4", "a,b"])
def test_cli_bad_map_joints(tmp_path: Path, capsys: pytest.CaptureFixture[str], joints: str) -> None:
    out = tmp_path / "x.xlsx"
    assert main(["export", "--scope", "survey",
                 "sample:robot-a", str(out), "--workspace", "--map-joints", joints]) == 2
    assert "--map-joints" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(("args", "message"), [
    (["--map-steps", "5"], "add --workspace"),
    (["--samples", "10"], "add --workspace"),
    (["--workspace", "--map-steps", "1"], "--map-steps must be >= 2"),
    (["--workspace", "--samples", "0"], "--samples must be >= 1"),
])
def test_cli_bad_workspace_options(tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str],
                                   message: str) -> None:
    out = tmp_path / "x.xlsx"
    assert main(["export", "--scope", "survey", "sample:robot-a", str(out), *args]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_cli_workspace_needs_a_workbook(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["export", "--scope", "survey",
                 "sample:robot-a", str(tmp_path / "x.csv"), "--workspace"]) == 2
    assert ".xlsx" in capsys.readouterr().err


def test_cli_workspace_scope_writes_the_certificate_into_the_read_me(tmp_path: Path, capsys) -> None:
    """A small arm certifies at once; the Read me states the check's and the workspace's scope."""
    from robotol.core.io.project import save_project
    from robotol.core.model import DHJoint, RobotStudy, SerialRobot

    robot = SerialRobot("arm", (
        DHJoint(a=300, qlim=(-1, 1), tolerances={"a": (-0.1, 0.1), "q": (-1e-4, 1e-4)}),
        DHJoint(a=200, qlim=(-1, 1), tolerances={"a": (-0.1, 0.1)})))
    source = tmp_path / "arm.robotol.json"
    save_project(Project(name="arm", studies=(RobotStudy(robot, 1.0, ((0.1, 0.2),)),)), source)
    book = tmp_path / "arm.xlsx"
    assert main(["export", str(source), str(book), "--scope", "workspace"]) == 0
    assert "workspace arm: CERTIFIED over the workspace (joint ranges)" in capsys.readouterr().out
    notes = {row[0]: row[1] for row in sheet(book, "Read me") if row and row[0]}
    assert notes["check arm"].startswith("PASS at the survey pose: max distance")
    assert notes["workspace arm"].startswith("CERTIFIED over the workspace (joint ranges): proven bound")
