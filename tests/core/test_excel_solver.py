"""The Solver sheet ready on open (issue 18): Excel Solver's hidden model names, cached formula
values equal to RoboTol's numbers, styled cells, and ``import --solver`` keeping asymmetric
tolerances and rounding on request."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from robotol.app.cli import main
from robotol.core.allocation.cost import tolerance_cost
from robotol.core.allocation.first_allocation import surrogate_worst_case
from robotol.core.allocation.problem import encoder_resolution
from robotol.core.io.excel import export_workbook, read_solver_workbook, read_workbook
from robotol.core.io.excel.solver_sheet import (
    OBJECTIVE_FILL,
    ROW_COST,
    ROW_JACOBIAN_HEADER,
    ROW_LOWER,
    ROW_PARAMETER,
    ROW_UPPER,
    ROW_VARIABLE,
    VARIABLE_FILL,
)
from robotol.core.io.project import load_project, load_sample
from robotol.core.model import Project, Tolerance
from robotol.core.serial.kinematics import parameter_jacobian
from robotol.core.serial.linear_bounds import linear_bounds

openpyxl = pytest.importorskip("openpyxl")


@pytest.fixture(scope="module")
def robot_a() -> Project:
    return load_sample("robot-a")


@pytest.fixture(scope="module")
def book(tmp_path_factory: pytest.TempPathFactory, robot_a: Project) -> Path:
    path = tmp_path_factory.mktemp("solver") / "solver.xlsx"
    export_workbook(robot_a, path, combinations=False)
    return path


def cells_of(ws: object, ref: str) -> list[str]:
    """The coordinates of ``Solver!$C$14:$N$14`` (sheet name checked)."""
    from openpyxl.utils.cell import range_boundaries

    sheet, _, area = ref.rpartition("!")
    assert sheet.strip("'") == "Solver"
    c0, r0, c1, r1 = range_boundaries(area.replace("$", ""))
    from openpyxl.utils import get_column_letter

    return [f"{get_column_letter(c)}{r}" for r in range(r0, r1 + 1) for c in range(c0, c1 + 1)]


def test_solver_names_point_at_objective_variables_and_constraints(book: Path, robot_a: Project) -> None:
    wb = openpyxl.load_workbook(book)
    ws = wb["Solver"]
    names = {k: v for k, v in ws.defined_names.items()}
    assert all(n.hidden for n in names.values())
    assert not [k for k in wb.defined_names if k.startswith("solver_")]  # Excel keeps them per sheet
    value = {k: n.attr_text for k, n in names.items()}
    assert value["solver_typ"] == "2"
    assert value["solver_eng"] == "1"
    assert value["solver_ver"] == "3"
    assert value["solver_neg"] == "1"
    objective = cells_of(ws, value["solver_opt"])
    assert objective == [f"B{ROW_COST}"]
    assert ws[f"A{ROW_COST}"].value == "cost (objective)"
    variables = cells_of(ws, value["solver_adj"])
    pids = [ws[c.replace(str(ROW_VARIABLE), str(ROW_PARAMETER))].value for c in variables]
    assert pids == list(robot_a.main.robot.tolerances())
    assert all(c.endswith(str(ROW_VARIABLE)) for c in variables)
    count = int(value["solver_num"])
    constraints = [(cells_of(ws, value[f"solver_lhs{k}"]), value[f"solver_rel{k}"],
                    cells_of(ws, value[f"solver_rhs{k}"])) for k in range(1, count + 1)]
    assert count == 4
    lower, upper, links, joints = constraints
    assert lower[0] == variables
    assert lower[1] == "3"
    assert all(c.endswith(str(ROW_LOWER)) for c in lower[2])
    assert upper[0] == variables
    assert upper[1] == "1"
    assert all(c.endswith(str(ROW_UPPER)) for c in upper[2])
    m = len(robot_a.main.poses)
    norm_header = ROW_JACOBIAN_HEADER + 3 * m + 2
    for (lhs, rel, rhs), label in ((links, "link"), (joints, "joint")):
        assert rel == "1"
        assert len(lhs) == len(rhs) == m
        column = lhs[0].rstrip("0123456789")
        assert ws[f"{column}{norm_header}"].value == f"{label} error norm [mm]"
        assert ws[f"{rhs[0].rstrip('0123456789')}{norm_header}"].value == f"{label} limit [mm]"
        assert int(lhs[0][len(column):]) == norm_header + 1
    # Styled as such: the variables yellow, the objective green; readable steps, not one note.
    assert ws[variables[0]].fill.fgColor.rgb.endswith(VARIABLE_FILL)
    assert ws[objective[0]].fill.fgColor.rgb.endswith(OBJECTIVE_FILL)
    assert ws[objective[0]].font.name == "Calibri"


def test_formula_cached_values_equal_robotols_numbers(book: Path, robot_a: Project) -> None:
    """data_only readers (previewers, pandas) see the numbers: the cost (tolerance_cost), the
    per-axis errors (linear_bounds) and the constraint norms (surrogate_worst_case)."""
    formulas = openpyxl.load_workbook(book)["Solver"]
    ws = openpyxl.load_workbook(book, data_only=True)["Solver"]
    for row in formulas.iter_rows():
        for cell in row:
            if cell.data_type == "f":
                assert isinstance(ws[cell.coordinate].value, float), cell.coordinate
    robot = robot_a.main.robot
    assert ws[f"B{ROW_COST}"].value == pytest.approx(tolerance_cost(robot, robot_a.allocation), rel=1e-13)
    pids = list(robot.tolerances())
    n, m = len(pids), len(robot_a.main.poses)
    total_column = 3 + n + 2
    for p, q in enumerate(robot_a.main.poses):
        bound = linear_bounds(robot, q).per_axis
        for axis in range(3):
            value = ws.cell(ROW_JACOBIAN_HEADER + 1 + 3 * p + axis, total_column).value
            assert value == pytest.approx(bound[axis], rel=1e-12)
    jac = parameter_jacobian(robot, np.array(robot_a.main.poses), pids)
    half = np.array([robot.tolerance(p).half_width for p in pids])
    is_joint = np.array([p.startswith("q") for p in pids])
    links = surrogate_worst_case(jac, np.where(is_joint, 0.0, half))
    first_norm = ROW_JACOBIAN_HEADER + 3 * m + 3
    for p in range(m):
        assert ws.cell(first_norm + p, 2).value == pytest.approx(links[p], rel=1e-12)


def _solved(book: Path, tmp_path: Path, values: dict[str, float]) -> Path:
    wb = openpyxl.load_workbook(book)
    ws = wb["Solver"]
    column = {ws.cell(ROW_PARAMETER, c).value: c for c in range(3, ws.max_column + 1)}
    for pid, value in values.items():
        ws.cell(ROW_VARIABLE, column[pid]).value = value
    out = tmp_path / "solved.xlsx"
    wb.save(out)
    return out


def test_import_solver_keeps_asymmetric_tolerances_and_reports(tmp_path: Path, robot_a: Project) -> None:
    robot = robot_a.main.robot.with_tolerances({"d1": Tolerance(-0.05, 0.15)})
    project = robot_a.replace_study(0, robot_a.main.with_robot(robot))
    path = tmp_path / "asym.xlsx"
    export_workbook(project, path, combinations=False)
    same = read_solver_workbook(path)
    assert same.changes == ()
    assert same.project.main.robot.tolerance("d1") == Tolerance(-0.05, 0.15)
    solved = read_solver_workbook(_solved(path, tmp_path, {"d1": 0.05, "a1": 0.05}))
    d1 = solved.project.main.robot.tolerance("d1")
    assert (d1.lower, d1.upper) == pytest.approx((-0.025, 0.075), rel=1e-15)
    assert solved.project.main.robot.tolerance("a1") == Tolerance(-0.05, 0.05)
    assert solved.changes == ("d1: -0.05/+0.15 mm -> -0.025/+0.075 mm (asymmetry kept)",
                              "a1: ±0.1 mm -> ±0.05 mm")
    assert read_workbook(tmp_path / "solved.xlsx", solver=True) == solved.project


def test_import_solver_round_to_encoders_and_grid(tmp_path: Path, robot_a: Project,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    from dataclasses import replace

    project = replace(robot_a, allocation=replace(robot_a.allocation, link_grid=0.01))
    path = tmp_path / "grid.xlsx"
    export_workbook(project, path, combinations=False)
    solved_book = _solved(path, tmp_path, {"d1": 0.0567, "q2": 0.0123})
    result = read_solver_workbook(solved_book, round_values=True)
    robot = result.project.main.robot
    assert robot.tolerance("d1").upper == pytest.approx(0.05, rel=1e-12)
    loosest = max(r for r in (encoder_resolution(n) for n in project.allocation.encoder_counts)
                  if r <= math.radians(0.0123))
    assert robot.tolerance("q2").upper == loosest
    assert any(c.startswith("d1:") and "grid 0.01 mm" in c for c in result.changes)
    assert any(c.startswith("q2:") and "encoder 2pi/" in c for c in result.changes)
    out = tmp_path / "rounded.robotol.json"
    assert main(["import", str(solved_book), "--solver", "--round", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"Solver sheet: {len(result.changes)} tolerance(s) changed" in printed
    line = "q2: ±0.0225172° -> ±0.00274658° (encoder 2pi/131072, from Solver's ±0.0123°)"
    assert f"\n  {line}\n" in printed
    assert load_project(out).main.robot.tolerance("q2").upper == loosest
    assert main(["import", str(solved_book), "--round", "-o", str(out)]) == 2
