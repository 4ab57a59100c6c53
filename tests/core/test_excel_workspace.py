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
import openpyxl
import pytest

from robotol.core.io.excel import export_workbook, read_workbook
from robotol.core.io.project import load_sample
from robotol.core.model import Project, RobotStudy
from robotol.core.serial.check import scan_pose
from robotol.core.serial.linear_bounds import linear_bounds
from robotol.core.workspace.search import AccuracyMap, WorkspaceResult, accuracy_map, find_worst_pose
from tests.workbook_sheets import map_parts, sheet, sheet_names

#: A short search: few poses, one short local search (the sheet, not the search, is under test).
SEARCH = {"samples": 2000, "levels": 2, "refine": 1, "max_evaluations": 60}


@pytest.fixture(scope="module")
def failing() -> Project:
    """Robot A with r = 0.9 mm: the survey poses pass (0.869 mm), the workspace does not (~0.917 mm)."""
    project = load_sample("robot-a")
    return project.replace_study(0, RobotStudy(project.main.robot, 0.9, project.main.poses))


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


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory, failing: Project
             ) -> tuple[Path, WorkspaceResult, AccuracyMap]:
    study = failing.main
    result = find_worst_pose(study, **SEARCH)
    amap = accuracy_map(study, 2, 3, steps=(9, 7), q=result.worst_q)
    path = tmp_path_factory.mktemp("ws") / "w.xlsx"
    export_workbook(failing, path, workspace=result, accuracy_map=amap, combinations=False)
    return path, result, amap


def test_workspace_sheet_holds_the_worst_pose(exported: tuple[Path, WorkspaceResult, AccuracyMap],
                                              failing: Project) -> None:
    path, result, _ = exported
    rows = sheet(path, "Workspace")
    header, values = rows[1], dict(zip(rows[1], rows[2], strict=True))
    assert header[1:7] == [f"q{i} [°]" for i in range(1, 7)]
    assert [values[f"q{i} [°]"] for i in range(1, 7)] == [math.degrees(v) for v in result.worst_q]
    assert values["max distance [mm]"] == result.max_distance
    assert values["radius r [mm]"] == 0.9
    assert result.max_distance > 0.9
    assert values["verdict"] == "FAIL"
    assert values["poses screened"] == 2000
    assert values["exceeding r (screen bound)"] == result.exceeding > 0
    assert values["exceeding r (triangle bound)"] == result.exceeding_worst_case >= result.exceeding
    assert values["outside"] == result.worst.outside > 0
    # Oracle: the pose the sheet shows, checked again, gives the distance the sheet shows.
    q = [math.radians(values[f"q{i} [°]"]) for i in range(1, 7)]
    again = scan_pose(failing.main.robot, q, 0.9, levels=2)
    assert again.max_distance == pytest.approx(values["max distance [mm]"], rel=1e-9)
    # Deviations of the worst combination: q in degrees, lengths in mm.
    worst = result.worst.worst
    assert values["worst d1 [mm]"] == worst["d1"]
    assert values["worst q2 [°]"] == math.degrees(worst["q2"])


def test_workspace_sheet_lists_the_candidates_outside_r_highlighted(
        exported: tuple[Path, WorkspaceResult, AccuracyMap]) -> None:
    path, result, _ = exported
    rows = sheet(path, "Workspace")
    header = rows[5]
    assert header[:2] == ["candidate", "origin"]
    assert header[-3:] == ["linear bound [mm]", "max distance [mm]", "outside r"]
    body = rows[6:]
    assert len(body) == len(result.candidates)
    assert [r[1] for r in body] == [c.origin for c in result.candidates]
    assert [r[-2] for r in body] == [c.max_distance for c in result.candidates]
    assert [r[-1] for r in body] == [c.max_distance > 0.9 for c in result.candidates]
    assert any(r[-1] for r in body)
    assert not all(r[-1] for r in body)
    ws = openpyxl.load_workbook(path)["Workspace"]
    (rule_range,) = [str(r.sqref) for r in ws.conditional_formatting]
    assert rule_range == f"A7:{openpyxl.utils.get_column_letter(len(header))}{6 + len(body)}"


def test_accuracy_map_sheet_is_the_grid(exported: tuple[Path, WorkspaceResult, AccuracyMap],
                                        failing: Project) -> None:
    path, result, amap = exported
    corner, xs, ys, grid = map_parts(sheet(path, "Accuracy map"))
    assert "q3 [°]" in corner
    assert "q2 [°]" in corner
    assert "[mm]" in corner
    assert corner.index("q3") < corner.index("q2")  # rows named first
    assert grid.shape == (7, 9) == amap.error_grid.shape
    assert np.array_equal(grid, amap.error_grid)  # full precision
    assert xs == [math.degrees(v) for v in amap.x_values]
    assert ys == [math.degrees(v) for v in amap.y_values]
    lower, upper = failing.main.robot.joints[1].qrange
    assert math.radians(xs[0]) == pytest.approx(lower, rel=1e-15)
    assert math.radians(xs[-1]) == pytest.approx(upper, rel=1e-15)
    # Oracle: brute-force corners of robotol.core.serial.check at the cell's pose (rows are q3, columns q2).
    robot = failing.main.robot
    for i, j in ((0, 0), (2, 5), (6, 8), (4, 1)):
        q = list(result.worst_q)
        q[1], q[2] = math.radians(xs[j]), math.radians(ys[i])
        assert grid[i, j] == pytest.approx(linear_bounds(robot, q).corner_max, rel=1e-9)


def test_accuracy_map_formats_colour_scale_and_cells_above_r(
        exported: tuple[Path, WorkspaceResult, AccuracyMap]) -> None:
    path, _, amap = exported
    ws = openpyxl.load_workbook(path)["Accuracy map"]
    rules = {r.type: (str(cf.sqref), r) for cf in ws.conditional_formatting for r in cf.rules}
    assert set(rules) == {"cellIs", "colorScale"}
    area, above = rules["cellIs"]
    assert area == rules["colorScale"][0] == "B3:J9"
    assert above.operator == "greaterThan"
    assert float(above.formula[0]) == 0.9
    assert above.stopIfTrue
    assert above.priority < rules["colorScale"][1].priority
    exceeding = int(np.count_nonzero(amap.error_grid > 0.9))
    assert 0 < exceeding < amap.error_grid.size  # both kinds of cell are present
    assert f"({exceeding} of 63)" in ws["A1"].value
    settings = {ws.cell(r, 1).value: ws.cell(r, 2).value for r in range(11, ws.max_row + 1)}
    assert settings["cells above r"] == exceeding
    assert settings["max error [mm]"] == amap.error_grid.max()


def test_import_ignores_the_workspace_sheets(exported: tuple[Path, WorkspaceResult, AccuracyMap],
                                             failing: Project) -> None:
    path, _, _ = exported
    assert {"Workspace", "Accuracy map"} <= set(sheet_names(path))
    assert read_workbook(path) == failing


def test_prismatic_joint_is_in_mm(tmp_path: Path, prismatic: Project) -> None:
    study = prismatic.main
    result = find_worst_pose(study, **SEARCH)
    amap = accuracy_map(study, 3, 2, steps=(5, 4), q=result.worst_q)
    path = tmp_path / "p.xlsx"
    export_workbook(prismatic, path, workspace=result, accuracy_map=amap, combinations=False, solver=False)
    rows = sheet(path, "Workspace")
    values = dict(zip(rows[1], rows[2], strict=True))
    assert values["q3 [mm]"] == result.worst_q[2]
    assert values["q2 [°]"] == math.degrees(result.worst_q[1])
    assert "q3 [mm]" in rows[5]
    corner, xs, ys, grid = map_parts(sheet(path, "Accuracy map"))
    assert "columns: q3 [mm]" in corner
    assert "rows: q2 [°]" in corner
    assert xs == list(amap.x_values)
    assert xs[0] == 100.0
    assert xs[-1] == 300.0
    assert ys == [math.degrees(v) for v in amap.y_values]
    assert np.array_equal(grid, amap.error_grid)
    q = list(result.worst_q)
    q[2], q[1] = xs[3], math.radians(ys[2])
    assert grid[2, 3] == pytest.approx(linear_bounds(study.robot, q).corner_max, rel=1e-9)
    assert read_workbook(path) == prismatic


def test_a_grid_of_the_wrong_shape_is_refused_and_nothing_written(
        tmp_path: Path, exported: tuple[Path, WorkspaceResult, AccuracyMap], failing: Project) -> None:
    _, _, amap = exported
    doc = amap.to_dict()
    doc["error_grid"] = doc["error_grid"][:-1]
    path = tmp_path / "bad.xlsx"
    with pytest.raises(ValueError, match=r"Accuracy map.*\(7, 9\), got 6 rows"):
        export_workbook(failing, path, accuracy_map=doc, combinations=False)
    assert not path.exists()
    assert list(tmp_path.iterdir()) == []


# ---- robotol export --workspace


