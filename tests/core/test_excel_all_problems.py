"""Every problem of a workbook is listed at once, sheet by sheet (issue 26): the reader does not stop
at the first sheet that has one."""

from __future__ import annotations

from pathlib import Path

import openpyxl
import pytest

from robotol.core.io.excel import WorkbookError, export_workbook, read_workbook
from robotol.core.io.project import load_sample


@pytest.fixture(scope="module")
def book(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("problems") / "a.xlsx"
    export_workbook(load_sample("robot-a"), path, combinations=False, solver=False)
    return path


def _broken(book: Path, tmp_path: Path, cells: dict[tuple[str, str], object]) -> str:
    wb = openpyxl.load_workbook(book)
    for (sheet, ref), value in cells.items():
        wb[sheet][ref] = value
    out = tmp_path / "broken.xlsx"
    wb.save(out)
    with pytest.raises(WorkbookError) as caught:
        read_workbook(out)
    return str(caught.value)


def test_bad_cells_on_robot_and_poses_are_both_named(book: Path, tmp_path: Path) -> None:
    message = _broken(book, tmp_path, {("Robot", "E2"): "abc", ("Poses", "C3"): "xyz"})
    assert "(2 problems)" in message
    assert "Robot!E2: d must be a number, got 'abc'" in message
    assert "Poses!C3: q1 must be a number, got 'xyz'" in message
    assert message.index("Robot!E2") < message.index("Poses!C3")     # sheet by sheet


def test_problems_of_three_sheets_with_good_robots_are_all_named(book: Path, tmp_path: Path) -> None:
    wb = openpyxl.load_workbook(book)
    radius = next(c.column_letter for c in wb["Requirement"][1] if str(c.value).startswith("radius r"))
    message = _broken(book, tmp_path, {("Requirement", f"{radius}2"): "wide", ("Poses", "D4"): "?",
                                       ("Robot", "F3"): "long"})
    for where in (f"Requirement!{radius}2", "Poses!D4", "Robot!F3"):
        assert where in message, message
