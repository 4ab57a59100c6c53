"""Re-export onto a workbook the designer kept working in: nothing of theirs lost silently (issue 26).

Each loss case of the issue: the user's thing is kept, or the export refuses naming it (the file
untouched); ``force`` writes and returns exactly what it dropped.
"""

from __future__ import annotations

from pathlib import Path

import openpyxl
import pytest
from openpyxl.chart import BarChart, Reference
from openpyxl.comments import Comment
from openpyxl.workbook.defined_name import DefinedName

from robotol.app.cli import main
from robotol.core.io.excel import export_workbook
from robotol.core.io.excel.merge import WorkbookMergeError, read_user_content
from robotol.core.io.project import load_sample
from robotol.core.model import Project
from robotol.core.serial.check import check_study


@pytest.fixture(scope="module")
def robot_a() -> Project:
    return load_sample("robot-a")


@pytest.fixture(scope="module")
def fresh(tmp_path_factory: pytest.TempPathFactory, robot_a: Project) -> bytes:
    """Robot A's workbook with its Solver sheet and a short Combinations sheet."""
    path = tmp_path_factory.mktemp("fresh") / "a.xlsx"
    export_workbook(robot_a, path, check=check_study(robot_a.main, levels=2), combination_levels=2,
                    max_combination_rows=20)
    return path.read_bytes()


def _book(tmp_path: Path, fresh: bytes) -> Path:
    path = tmp_path / "a.xlsx"
    path.write_bytes(fresh)
    return path


def _refused(robot_a: Project, path: Path, *names: str) -> str:
    before = path.read_bytes()
    with pytest.raises(WorkbookMergeError) as caught:
        export_workbook(robot_a, path, check=check_study(robot_a.main, levels=2), combination_levels=2,
                        max_combination_rows=20)
    assert path.read_bytes() == before                      # the file untouched
    message = str(caught.value)
    for name in names:
        assert name in message, message
    return message


def test_a_re_export_of_an_untouched_workbook_loses_nothing(tmp_path: Path, fresh: bytes,
                                                             robot_a: Project) -> None:
    path = _book(tmp_path, fresh)
    content = read_user_content(path)
    assert content.lost == []
    dropped = export_workbook(robot_a, path, check=check_study(robot_a.main, levels=2),
                              combination_levels=2, max_combination_rows=20)
    assert dropped == ()
    assert read_user_content(path).lost == []                # and again: RoboTol's cells are recorded


def test_notes_with_no_header_above_are_refused(tmp_path: Path, fresh: bytes, robot_a: Project) -> None:
    path = _book(tmp_path, fresh)
    wb = openpyxl.load_workbook(path)
    wb["Robot"]["Y3"] = "ask the supplier"
    wb["Solver"]["S14"] = "tried GRG twice"
    wb["Read me"]["D3"] = "sent to QA"
    wb.save(path)
    _refused(robot_a, path, "cell Robot!Y3 ('ask the supplier')", "cell Solver!S14 ('tried GRG twice')",
             "cell Read me!D3 ('sent to QA')")


def test_a_user_cell_on_combinations_is_refused(tmp_path: Path, fresh: bytes, robot_a: Project) -> None:
    path = _book(tmp_path, fresh)
    wb = openpyxl.load_workbook(path)
    wb["Combinations"]["Z5"] = 42.0
    wb.save(path)
    _refused(robot_a, path, "cell Combinations!Z5 (42")


def test_comment_and_name_kept_chart_and_merged_range_refused(tmp_path: Path, fresh: bytes,
                                                              robot_a: Project) -> None:
    path = _book(tmp_path, fresh)
    wb = openpyxl.load_workbook(path)
    mine = wb.create_sheet("My calc")
    for row in ([1, 2], [3, 4], [5, 6]):
        mine.append(row)
    mine["A1"].comment = Comment("from the supplier", "me")
    wb.defined_names["margin"] = DefinedName("margin", attr_text="'My calc'!$B$1")
    wb.save(path)
    export_workbook(robot_a, path, check=check_study(robot_a.main, levels=2), combination_levels=2,
                    max_combination_rows=20)                # comment and name: kept
    kept = openpyxl.load_workbook(path)
    assert kept["My calc"]["A1"].comment.text == "from the supplier"
    assert kept.defined_names["margin"].attr_text == "'My calc'!$B$1"
    assert kept["My calc"]["B3"].value == 6
    chart = BarChart()
    chart.add_data(Reference(kept["My calc"], min_col=1, min_row=1, max_row=3))
    kept["My calc"].add_chart(chart, "D2")
    kept["My calc"].merge_cells("A5:B5")
    kept.save(path)
    _refused(robot_a, path, "1 chart(s) on sheet 'My calc'", "merged range My calc!A5:B5")


def test_a_comment_on_robotols_own_cell_is_refused(tmp_path: Path, fresh: bytes, robot_a: Project) -> None:
    path = _book(tmp_path, fresh)
    wb = openpyxl.load_workbook(path)
    wb["Robot"]["A1"].comment = Comment("check this table", "me")
    wb.save(path)
    _refused(robot_a, path, "comment on Robot!A1 ('check this table')")


def test_a_foreign_sheet_named_robot_is_refused_not_replaced(tmp_path: Path, robot_a: Project) -> None:
    path = tmp_path / "budget.xlsx"
    wb = openpyxl.Workbook()
    wb.active.title = "Budget"
    wb["Budget"]["A1"] = 1000
    wb.create_sheet("Robot")["B2"] = "our own robot list"
    wb.save(path)
    _refused(robot_a, path, "sheet 'Robot' of a workbook RoboTol did not write")


def test_force_lists_exactly_what_it_dropped(tmp_path: Path, fresh: bytes, robot_a: Project,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    path = _book(tmp_path, fresh)
    wb = openpyxl.load_workbook(path)
    wb["Robot"]["W9"] = "drop me"
    wb["Robot"]["A1"].comment = Comment("and me", "me")
    wb.save(path)
    capsys.readouterr()
    assert main(["export", "sample:robot-a", str(path), "--levels", "2", "--no-combinations",
                 "--scope", "survey"]) == 2
    assert "cell Robot!W9 ('drop me')" in capsys.readouterr().err
    assert main(["export", "sample:robot-a", str(path), "--levels", "2", "--no-combinations",
                 "--scope", "survey", "--force"]) == 0
    err = capsys.readouterr().err
    dropped = [line.strip() for line in err.splitlines() if line.strip().startswith("dropped ")]
    assert dropped == ["dropped cell Robot!W9 ('drop me')", "dropped comment on Robot!A1 ('and me')"]
    assert openpyxl.load_workbook(path)["Robot"]["W9"].value is None
