"""The workbook with real result objects: allocation, auto-fix, transfer, delta design."""

from __future__ import annotations

import math
from pathlib import Path

import openpyxl
import pytest

from robotol.core.allocation.first_allocation import allocate, autofix
from robotol.core.delta.design import design_tolerances
from robotol.core.io.excel import export_workbook, read_workbook
from robotol.core.io.project import load_sample
from robotol.core.serial.check import check_study
from robotol.core.similarity.transfer import transfer


def sheet_rows(path: Path, name: str) -> list[list[object]]:
    wb = openpyxl.load_workbook(path, read_only=True)
    try:
        return [list(r) for r in wb[name].iter_rows(values_only=True)]
    finally:
        wb.close()


def test_allocation_autofix_and_solver_sheets(tmp_path: Path) -> None:
    project = load_sample("robot-a")
    study = project.main
    allocation = allocate(study, project.allocation, levels=2)
    fixed = autofix(study, project.allocation, levels=2)
    path = tmp_path / "a.xlsx"
    export_workbook(project, path, check=check_study(study, levels=2), allocation=allocation,
                    autofix=fixed, combinations=False)
    rows = sheet_rows(path, "Allocation")
    assert rows[1] == ["parameter", "lower [°|mm]", "upper [°|mm]", "width [°|mm]"]
    table = {r[0]: r for r in rows[2:2 + len(allocation.tolerances)]}
    for pid, tol in allocation.tolerances.items():
        scale = 180 / math.pi if pid.startswith("q") else 1.0
        assert table[pid][1] == pytest.approx(tol.lower * scale, rel=1e-15)
        assert table[pid][2] == pytest.approx(tol.upper * scale, rel=1e-15)
    keys = {r[0]: r[1] for r in rows if len(r) > 1 and isinstance(r[0], str)}
    assert keys["cost"] == allocation.cost
    steps = sheet_rows(path, "Autofix")
    header = steps[1]
    assert header[:6] == ["step", "action", "changed", "max distance [mm]", "outside", "passed"]
    body = [r for r in steps[2:2 + len(fixed.steps)]]
    assert [r[1] for r in body] == [s.action for s in fixed.steps]
    assert [r[3] for r in body] == [s.max_distance for s in fixed.steps]
    # The Solver sheet starts from the allocation's half-widths and imports back to them.
    solved = read_workbook(path, solver=True).main.robot
    for pid, tol in allocation.tolerances.items():
        assert solved.tolerance(pid).half_width == pytest.approx(tol.half_width, rel=1e-15)


def test_transfer_sheet(tmp_path: Path) -> None:
    sample = load_sample("robot-a")
    family = load_sample("robot-family")
    result = transfer(sample.main, family.studies[0], sample.allocation, levels=2)
    path = tmp_path / "t.xlsx"
    export_workbook(family, path, transfer=result, combinations=False, solver=False)
    rows = sheet_rows(path, "Transfer")
    table = {r[0]: r for r in rows[2:] if r and r[0] in result.to_dict()["tolerances"]}
    for pid, (lower, upper) in result.to_dict()["tolerances"].items():
        scale = 180 / math.pi if pid.startswith("q") else 1.0
        assert table[pid][1] == pytest.approx(lower * scale, rel=1e-15)
        assert table[pid][2] == pytest.approx(upper * scale, rel=1e-15)
    keys = {r[0]: r[1] for r in rows if len(r) > 1 and isinstance(r[0], str)}
    assert keys["working.k"] == result.to_dict()["working"]["k"]
    assert read_workbook(path) == family


def test_delta_robot_round_trip_and_design_sheet(tmp_path: Path) -> None:
    project = load_sample("delta")
    design = design_tolerances(project.delta)
    path = tmp_path / "d.xlsx"
    export_workbook(project, path, delta_design=design)
    assert read_workbook(path) == project
    rows = sheet_rows(path, "Delta design")
    keys = {r[0]: r[1] for r in rows[2:] if len(r) > 1}
    doc = design.to_dict()
    assert keys["cost"] == doc["cost"]
