"""``robotol export`` with computed results (``--allocate``, ``--autofix``, ``--transfer``), every
``--table``, and ``.xlsx`` projects for the commands that take a project."""

from __future__ import annotations

import csv
from pathlib import Path

import openpyxl
import pytest

from robotol.app.cli import main
from robotol.core.io.csv_export import CSV_TABLES
from robotol.core.io.excel import export_workbook
from robotol.core.io.project import load_sample, save_project
from robotol.core.serial.chain import dh_to_chain


def _rows(path: Path) -> list[list[str]]:
    with path.open(encoding="utf-8-sig", newline="") as handle:
        return list(csv.reader(handle))


@pytest.mark.parametrize("table", CSV_TABLES)
def test_every_listed_table_works(tmp_path: Path, capsys: pytest.CaptureFixture[str], table: str) -> None:
    project = {"delta-design": "sample:delta", "transfer": "sample:robot-family"}.get(table, "sample:robot-a")
    if table == "chain-robot":  # robot A in chain form
        base = load_sample("robot-a")
        project = str(tmp_path / "chain.robotol.json")
        save_project(base.replace_study(0, base.main.with_robot(dh_to_chain(base.main.robot))), project)
    out = tmp_path / f"{table}.csv"
    # the family's sample robot has no tolerances: allocate it first; its check has nothing to verify
    extra = ["--allocate", "--no-results"] if table == "transfer" else []
    assert main(["export", "--scope", "survey", project, str(out), "--table", table, "--levels", "2",
                 *extra]) == 0, capsys.readouterr().err
    assert f"wrote {out} ({table}:" in capsys.readouterr().out
    assert len(_rows(out)) > 1


def test_result_table_without_its_robot_is_an_error_in_good_grammar(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["export", "sample:robot-a", str(tmp_path / "x.csv"), "--table", "delta-design"]) == 2
    assert "needs a delta robot" in capsys.readouterr().err
    assert main(["export", "sample:robot-a", str(tmp_path / "x.csv"), "--table", "transfer"]) == 2
    assert "--transfer" in capsys.readouterr().err


def test_csv_export_grammar() -> None:
    from robotol.core.io.csv_export import csv_table

    with pytest.raises(ValueError, match="needs an allocation result"):
        csv_table(load_sample("robot-a"), "allocation")
    with pytest.raises(ValueError, match="needs a transfer result"):
        csv_table(load_sample("robot-a"), "transfer")


def test_workbook_with_allocation_autofix_and_transfer(tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "family.xlsx"
    assert main(["export", "--scope", "survey", "sample:robot-family", str(out), "--levels", "2",
                 "--allocate", "--autofix", "--transfer", "--no-results"]) == 0, capsys.readouterr().err
    wb = openpyxl.load_workbook(out, read_only=True)
    assert {"Allocation", "Autofix", "Transfer", "Solver"} <= set(wb.sheetnames)
    assert wb["Solver"]["A1"].value is not None
    readme = {r[0]: r[1] for r in wb["Read me"].iter_rows(values_only=True) if r and r[0]}
    wb.close()
    assert "sheet Allocation" in readme
    assert "sheet Transfer" in readme


def test_transfer_to_another_project(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "t.xlsx"
    assert main(["export", "--scope", "survey", "sample:robot-b", str(out), "--levels", "2", "--no-results",
                 "--allocate", "--transfer", "sample:robot-family"]) == 0, capsys.readouterr().err
    wb = openpyxl.load_workbook(out, read_only=True)
    assert "Transfer" in wb.sheetnames
    wb.close()


def test_delta_allocate_writes_the_design(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "d.xlsx"
    assert main(["export", "sample:delta", str(out), "--allocate"]) == 0, capsys.readouterr().err
    wb = openpyxl.load_workbook(out, read_only=True)
    assert "Delta design" in wb.sheetnames
    wb.close()
    assert main(["export", "sample:delta", str(out), "--autofix"]) == 2
    assert "--autofix needs a serial robot" in capsys.readouterr().err


@pytest.fixture
def book(tmp_path: Path) -> Path:
    path = tmp_path / "b.xlsx"
    export_workbook(load_sample("robot-a"), path, combinations=False, solver=False)
    return path


def test_check_report_and_export_read_a_workbook(book: Path, tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "--scope", "survey", str(book), "--levels", "2"]) in (0, 1)
    out = capsys.readouterr()
    assert "robot-a" in out.out
    assert "UnicodeDecodeError" not in out.err
    report = tmp_path / "b.html"
    assert main(["report", "--scope", "survey", str(book), "-o", str(report), "--levels", "2",
                 "--no-plots"]) == 0
    assert report.exists()
    csv_out = tmp_path / "robot.csv"
    assert main(["export", str(book), str(csv_out), "--table", "robot"]) == 0
    capsys.readouterr()
    assert main(["allocate", "--scope", "survey", str(book), "--levels", "2", "--json"]) in (0, 1)


def test_a_bad_workbook_is_a_command_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.xlsx"
    bad.write_bytes(b"not a zip")
    assert main(["check", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad.xlsx" in err
    assert "UnicodeDecodeError" not in err
    assert "Traceback" not in err
    assert main(["check", str(tmp_path / "missing.xlsx")]) == 2


def test_re_export_keeps_the_users_sheet_and_refuses_losses(tmp_path: Path,
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    book = tmp_path / "a.xlsx"
    assert main(["export", "sample:robot-a", str(book), "--no-results"]) == 0
    wb = openpyxl.load_workbook(book)
    wb.create_sheet("My calc")["A1"] = "mine"
    robot = wb["Robot"]
    robot.cell(1, robot.max_column + 1, "comment")
    robot.cell(2, robot.max_column, "joint 1 note")
    wb.save(book)
    capsys.readouterr()
    assert main(["export", str(book), str(book), "--no-results"]) == 0  # the workbook updates itself
    out = capsys.readouterr().out
    assert "kept your sheet 'My calc'; column 'comment' of Robot" in out
    assert main(["export", "sample:robot-b", str(book), "--no-results"]) == 2
    err = capsys.readouterr().err
    assert "would lose 1 thing(s)" in err
    assert "Robot!W2 ('joint 1 note')" in err
    assert "--force" in err
    assert main(["export", "sample:robot-b", str(book), "--no-results", "--force"]) == 0
    assert "My calc" in openpyxl.load_workbook(book, read_only=True).sheetnames
