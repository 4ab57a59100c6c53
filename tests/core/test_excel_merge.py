"""Exporting onto an existing workbook keeps the user's own sheets and columns (issue 18, two-way)."""

from __future__ import annotations

from pathlib import Path

import openpyxl
import pytest

from robotol.core.io.excel import export_workbook, read_workbook
from robotol.core.io.excel.merge import COLUMNS_PROPERTY, WorkbookMergeError, read_user_content
from robotol.core.io.project import load_sample
from robotol.core.model import Project
from robotol.core.serial.check import check_study


@pytest.fixture(scope="module")
def robot_a() -> Project:
    return load_sample("robot-a")


def _add_user_content(path: Path) -> None:
    wb = openpyxl.load_workbook(path)
    ws = wb.create_sheet("My calc")
    ws["A1"], ws["B1"], ws["B2"] = "margin", 0.125, "=B1*2"
    ws["B1"].number_format = "0.000"
    robot = wb["Robot"]
    column = robot.max_column + 1
    robot.cell(1, column, "comment")
    robot.cell(3, column, "check a2 with the supplier")
    robot.cell(4, column, "=E4+1")
    poses = wb["Poses"]
    poses.cell(1, poses.max_column + 1, "who")
    poses.cell(2, poses.max_column, "me")
    wb.save(path)


def test_user_sheet_and_column_survive_a_re_export(tmp_path: Path, robot_a: Project) -> None:
    book = tmp_path / "a.xlsx"
    export_workbook(robot_a, book, combinations=False)
    _add_user_content(book)
    assert read_user_content(book).describe() == \
        "sheet 'My calc'; column 'comment' of Robot; column 'who' of Poses"
    changed = robot_a.replace_study(0, robot_a.main.__class__(robot_a.main.robot, 0.8, robot_a.main.poses))
    export_workbook(changed, book, check=check_study(changed.main, levels=2), combination_levels=2)
    wb = openpyxl.load_workbook(book)
    assert "My calc" in wb.sheetnames
    assert "Results" in wb.sheetnames
    calc = wb["My calc"]
    assert calc["A1"].value == "margin"
    assert calc["B1"].value == 0.125
    assert calc["B2"].value == "=B1*2"
    assert calc["B1"].number_format == "0.000"
    robot = wb["Robot"]
    headers = [c.value for c in robot[1]]
    assert headers[-1] == "comment"
    column = len(headers)
    assert robot.cell(3, column).value == "check a2 with the supplier"  # joint 2's row
    assert robot.cell(4, column).value == "=E4+1"  # a formula stays a formula
    assert robot.cell(2, column).value is None
    poses = wb["Poses"]
    assert [c.value for c in poses[1]][-1] == "who"
    assert poses.cell(2, poses.max_column).value == "me"
    assert wb["Requirement"]["C2"].value == 0.8  # RoboTol's sheets are updated
    assert any(p.name == COLUMNS_PROPERTY for p in wb.custom_doc_props)
    wb.close()
    assert read_workbook(book) == changed  # the user's columns and sheet are ignored on import
    export_workbook(changed, book, combinations=False)  # and they survive a second re-export
    assert read_user_content(book).describe() == \
        "sheet 'My calc'; column 'comment' of Robot; column 'who' of Poses"


def test_cells_without_a_row_are_refused_unless_forced(tmp_path: Path, robot_a: Project) -> None:
    book = tmp_path / "a.xlsx"
    export_workbook(robot_a, book, combinations=False)
    _add_user_content(book)
    before = book.read_bytes()
    other = load_sample("robot-b")  # other robot names: the user's rows have no place
    with pytest.raises(WorkbookMergeError, match=r"would lose 3 thing\(s\).*Robot!W3 \('check a2"):
        export_workbook(other, book, combinations=False)
    assert book.read_bytes() == before  # nothing was written
    export_workbook(other, book, combinations=False, force=True)
    wb = openpyxl.load_workbook(book, read_only=True)
    assert "My calc" in wb.sheetnames  # the user's sheet is still kept
    wb.close()


def test_dropped_robotol_columns_are_not_taken_for_the_users(tmp_path: Path, robot_a: Project) -> None:
    """A 6-joint robot's q4..q6 pose columns are RoboTol's: re-exporting a 3-joint one drops them."""
    book = tmp_path / "a.xlsx"
    export_workbook(robot_a, book, combinations=False)
    assert read_user_content(book).describe() == ""
    export_workbook(load_sample("robot-b"), book, combinations=False)
    assert read_workbook(book) == load_sample("robot-b")


def test_not_a_workbook_is_refused_unless_forced(tmp_path: Path, robot_a: Project) -> None:
    book = tmp_path / "a.xlsx"
    book.write_text("my notes", encoding="utf-8")
    with pytest.raises(WorkbookMergeError, match="not a workbook RoboTol can read"):
        export_workbook(robot_a, book, combinations=False)
    assert book.read_text(encoding="utf-8") == "my notes"
    export_workbook(robot_a, book, combinations=False, force=True)
    assert read_workbook(book) == robot_a


def test_keep_user_content_false_replaces(tmp_path: Path, robot_a: Project) -> None:
    book = tmp_path / "a.xlsx"
    export_workbook(robot_a, book, combinations=False)
    _add_user_content(book)
    export_workbook(robot_a, book, combinations=False, keep_user_content=False)
    assert read_user_content(book).describe() == ""
