"""The robot sheets' ``laws`` column (issue 28): per-parameter laws round-trip; bad cells are named."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import openpyxl
import pytest

from robotol.core.distributions import StatisticalSettings, ToleranceDistribution
from robotol.core.io.excel import WorkbookError, export_workbook, read_workbook
from robotol.core.io.project import load_sample
from robotol.core.serial.chain import dh_to_chain

LAWS = {"d1": ToleranceDistribution("normal", 4.0, 0.25), "q1": ToleranceDistribution("triangular"),
        "a3": ToleranceDistribution("uniform")}


def _with_laws(project, laws=LAWS):
    stats = StatisticalSettings(link=ToleranceDistribution("uniform"), parameters=laws, target=0.99)
    return dataclasses.replace(project, statistics=stats)


def _export(project, path: Path) -> None:
    """The workbook without its Combinations and Solver sheets: the laws live on the robot sheets."""
    export_workbook(project, path, combinations=False, solver=False)


@pytest.fixture(scope="module")
def laws_book(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("laws") / "laws.xlsx"
    _export(_with_laws(load_sample("robot-a")), path)
    return path


def _column(sheet, header: str, row: int = 1) -> int:
    return [c.value for c in sheet[row]].index(header) + 1


def test_per_parameter_laws_round_trip_through_the_robot_sheet(tmp_path: Path) -> None:
    project = _with_laws(load_sample("robot-a"))
    path = tmp_path / "laws.xlsx"
    _export(project, path)
    sheet = openpyxl.load_workbook(path)["Robot"]
    column = _column(sheet, "laws")
    cells = [sheet.cell(row, column).value for row in range(2, 8)]
    assert cells[0] == "d1: normal k=4.0 shift=0.25; q1: triangular"
    assert cells[2] == "a3: uniform"
    assert cells[1] is None
    assert read_workbook(path).statistics == project.statistics


def test_no_laws_column_without_overrides_and_a_bare_name_is_the_rows_joint(tmp_path: Path) -> None:
    path = tmp_path / "plain.xlsx"
    _export(load_sample("robot-a"), path)
    wb = openpyxl.load_workbook(path)
    sheet = wb["Robot"]
    assert "laws" not in [c.value for c in sheet[1]]
    column = sheet.max_column + 1
    sheet.cell(1, column, "laws")
    sheet.cell(4, column, "d: uniform;  q3 : normal k=5")  # joint 3
    wb.save(path)
    assert dict(read_workbook(path).statistics.parameters) == {
        "d3": ToleranceDistribution("uniform"), "q3": ToleranceDistribution("normal", 5.0)}


@pytest.mark.parametrize(("text", "words"), [
    ("x1: uniform", "'x1' is not a parameter of this joint"),
    ("d2: uniform", "'d2' is not a parameter of this joint"),
    ("d1 uniform", "expected 'parameter: law'"),
    ("d1: gaussian", "d1: expected a law such as"),
    ("d1: uniform; d1: triangular", "d1 is given twice"),
])
def test_bad_laws_cells_are_named(tmp_path: Path, laws_book: Path, text: str, words: str) -> None:
    path = tmp_path / "bad.xlsx"
    shutil.copyfile(laws_book, path)
    wb = openpyxl.load_workbook(path)
    sheet = wb["Robot"]
    column = _column(sheet, "laws")
    sheet.cell(2, column, text)
    wb.save(path)
    with pytest.raises(WorkbookError) as info:
        read_workbook(path)
    where = f"Robot!{openpyxl.utils.get_column_letter(column)}2"
    assert where in str(info.value)
    assert words in str(info.value)


def test_two_robots_with_different_laws_for_one_id_are_refused_naming_both_cells(tmp_path: Path) -> None:
    project = _with_laws(load_sample("robot-a"))
    other = project.main.with_robot(dataclasses.replace(project.main.robot, name="robot-a2"))
    project = dataclasses.replace(project, studies=(*project.studies, other))
    path = tmp_path / "two.xlsx"
    _export(project, path)
    assert read_workbook(path).statistics == project.statistics  # repeated on both robots: accepted
    wb = openpyxl.load_workbook(path)
    sheet = wb["Robot"]
    column = _column(sheet, "laws")
    letter = openpyxl.utils.get_column_letter(column)
    sheet.cell(8, column, "d1: uniform")  # robot-a2's joint 1
    wb.save(path)
    with pytest.raises(WorkbookError) as info:
        read_workbook(path)
    assert f"Robot!{letter}8" in str(info.value)
    assert f"Robot!{letter}2" in str(info.value)


def test_joint_variable_laws_round_trip_through_the_chain_robot_sheet(tmp_path: Path) -> None:
    dh = load_sample("robot-a")
    chain = dh.main.with_robot(dh_to_chain(dh.main.robot))
    project = _with_laws(dataclasses.replace(dh, studies=(chain,)), {"q2": ToleranceDistribution("uniform")})
    path = tmp_path / "chain.xlsx"
    _export(project, path)
    sheet = openpyxl.load_workbook(path)["Chain robot"]  # row 1: the sheet's note, row 2: headers
    assert sheet.cell(4, _column(sheet, "laws", 2)).value == "q2: uniform"
    assert read_workbook(path).statistics == project.statistics
