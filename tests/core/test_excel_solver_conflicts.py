"""``import --solver``: conflicts with the tolerance sheets named cell by cell; ``--round`` touches only
what Solver changed (issue 26)."""

from __future__ import annotations

from pathlib import Path

import openpyxl
import pytest

from robotol.app.cli import main
from robotol.core.io.excel import WorkbookError, export_workbook, read_solver_workbook
from robotol.core.io.excel.solver_sheet import ROW_PARAMETER, ROW_VARIABLE
from robotol.core.io.project import load_project, load_sample
from robotol.core.model import Project, Tolerance


@pytest.fixture(scope="module")
def robot_a() -> Project:
    return load_sample("robot-a")


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory, robot_a: Project) -> Path:
    path = tmp_path_factory.mktemp("solver") / "a.xlsx"
    export_workbook(robot_a, path, combinations=False)
    return path


def _edit(book: Path, out: Path, robot: dict[str, tuple[float, float]], solver: dict[str, float]) -> Path:
    """Set Robot-sheet deviations (joint 1's ``d``/``a``: (lower, upper)) and Solver half-widths."""
    wb = openpyxl.load_workbook(book)
    ws = wb["Robot"]
    header = {c.value: c.column for c in ws[1]}
    for pid, (lower, upper) in robot.items():
        name, joint = pid[:-1], int(pid[-1])
        ws.cell(joint + 1, header[f"{name} lower [mm]"]).value = lower
        ws.cell(joint + 1, header[f"{name} upper [mm]"]).value = upper
    sheet = wb["Solver"]
    column = {sheet.cell(ROW_PARAMETER, c).value: c for c in range(3, sheet.max_column + 1)}
    for pid, h in solver.items():
        sheet.cell(ROW_VARIABLE, column[pid]).value = h
    wb.save(out)
    return out


def test_an_edited_sheet_that_disagrees_with_solver_is_a_named_conflict(
        tmp_path: Path, exported: Path, robot_a: Project, capsys: pytest.CaptureFixture[str]) -> None:
    book = _edit(exported, tmp_path / "edited.xlsx", {"d1": (-0.12, 0.12)}, {})
    with pytest.raises(WorkbookError) as caught:
        read_solver_workbook(book)
    message = str(caught.value)
    assert "d1: Robot!M2:N2 says ±0.12 mm, Solver!C14 says ±0.15 mm" in message
    assert "--prefer" in message
    assert "a1" not in message                                     # only the conflicting parameter
    out = tmp_path / "p.robotol.json"
    assert main(["import", str(book), "--solver", "-o", str(out)]) == 2
    assert "Robot!M2:N2" in capsys.readouterr().err
    assert not out.exists()
    sheet = read_solver_workbook(book, prefer="sheet")
    assert sheet.project.main.robot.tolerance("d1") == Tolerance(-0.12, 0.12)
    assert sheet.changes == ()
    solver = read_solver_workbook(book, prefer="solver")
    assert solver.project.main.robot.tolerance("d1") == Tolerance(-0.15, 0.15)
    assert solver.changes == ("d1: ±0.12 mm -> ±0.15 mm (the Solver sheet wins over Robot!M2:N2)",)
    assert main(["import", str(book), "--solver", "--prefer", "sheet", "-o", str(out)]) == 0
    assert load_project(out).main.robot.tolerance("d1") == Tolerance(-0.12, 0.12)


def test_solvers_own_answer_on_an_untouched_sheet_is_no_conflict(tmp_path: Path, exported: Path) -> None:
    book = _edit(exported, tmp_path / "solved.xlsx", {}, {"d1": 0.11})
    result = read_solver_workbook(book)
    assert result.project.main.robot.tolerance("d1") == Tolerance(-0.11, 0.11)
    assert result.changes == ("d1: ±0.15 mm -> ±0.11 mm",)


def test_round_touches_only_what_solver_changed(tmp_path: Path, exported: Path, robot_a: Project) -> None:
    book = _edit(exported, tmp_path / "solved.xlsx", {}, {"d1": 0.1234})
    result = read_solver_workbook(book, round_values=True)
    before, after = robot_a.main.robot.tolerances(), result.project.main.robot.tolerances()
    for pid, tol in before.items():
        if pid != "d1":   # bit-identical: q4-q6 stay 0.000314 rad, not 2π/131072; q1, q3 unmoved
            assert (after[pid].lower, after[pid].upper) == (tol.lower, tol.upper), pid
    assert after["q4"] == Tolerance(-0.000314, 0.000314)
    assert [c.split(":")[0] for c in result.changes] == ["d1"]
