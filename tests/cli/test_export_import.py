"""``robotol export`` and ``robotol import`` in-process, and the CSV export."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import openpyxl
import pytest

from robotol.app.cli import main
from robotol.core.io.csv_export import csv_text, export_csv
from robotol.core.io.project import load_project, load_sample
from robotol.core.serial.check import check_study


def read_csv(path: Path) -> list[list[str]]:
    with path.open(encoding="utf-8-sig", newline="") as handle:
        return list(csv.reader(handle))


def test_export_then_import_via_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    book = tmp_path / "a.xlsx"
    assert main(["export", "--scope", "survey", "sample:robot-a", str(book), "--levels", "2",
                 "--combinations", "all"]) == 0
    assert "check robot-a PASS" in capsys.readouterr().out
    wb = openpyxl.load_workbook(book, read_only=True)
    assert {"Results", "Combinations", "Solver", "Robot"} <= set(wb.sheetnames)
    assert wb["Combinations"].max_row == 2 + 4096
    wb.close()
    out = tmp_path / "back.robotol.json"
    assert main(["import", str(book), "-o", str(out)]) == 0
    assert load_project(out) == load_sample("robot-a")
    capsys.readouterr()
    assert main(["import", str(book), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["format"] == "robotol-project"


def test_export_no_results(tmp_path: Path) -> None:
    book = tmp_path / "n.xlsx"
    assert main(["export", "--scope", "survey",
                 "sample:puma560", str(book), "--no-results", "--no-solver"]) == 0
    wb = openpyxl.load_workbook(book, read_only=True)
    assert "Results" not in wb.sheetnames
    assert "Solver" not in wb.sheetnames
    wb.close()


def test_import_error_names_the_cell(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    book = tmp_path / "a.xlsx"
    assert main(["export", "--scope", "survey", "sample:robot-a", str(book), "--no-results"]) == 0
    wb = openpyxl.load_workbook(book)
    wb["Robot"]["E4"] = "=E3*2"
    wb.save(book)
    out = tmp_path / "x.robotol.json"
    assert main(["import", str(book), "-o", str(out)]) == 2
    assert "Robot!E4: holds a formula (=E3*2)" in capsys.readouterr().err
    assert not out.exists()


def test_cli_refuses_bad_outputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["export", "--scope", "survey", "sample:robot-a", str(tmp_path / "a.ods")]) == 2
    assert ".xlsx" in capsys.readouterr().err
    assert main(["export", "--scope", "survey",
                 "sample:robot-a", str(tmp_path / "a.xlsx"), "--table", "poses"]) == 2
    assert main(["import", str(tmp_path / "none.xlsx")]) == 2
    assert "-o OUT.robotol.json" in capsys.readouterr().err


def test_csv_tables(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "c.csv"
    assert main(["export", "--scope", "survey",
                 "sample:robot-a", str(out), "--table", "combinations", "--levels", "2"]) == 0
    rows = read_csv(out)
    assert rows[0][0] == "#"
    assert rows[0][-2:] == ["distance [mm]", "outside"]
    assert len(rows) == 1 + 4096
    project = load_sample("robot-a")
    check = check_study(project.main, levels=2)
    worst = check.poses[check.worst_pose]
    assert max(float(r[-2]) for r in rows[1:]) == pytest.approx(worst.max_distance, rel=1e-12)
    assert main(["export", "--scope", "survey",
                 "sample:robot-a", str(out), "--table", "results", "--levels", "2"]) == 0
    rows = read_csv(out)
    dist = rows[0].index("max distance [mm]")
    assert [float(r[dist]) for r in rows[1:]] == [p.max_distance for p in check.poses]


def test_csv_formula_like_text_is_inert(tmp_path: Path) -> None:
    assert csv_text("=1+1") == "'=1+1"
    assert csv_text("@SUM(A1)") == "'@SUM(A1)"
    assert csv_text(-0.15) == "-0.15"
    assert csv_text(0.1 + 0.2) == "0.30000000000000004"
    project = load_sample("robot-a")
    robot = project.main.robot.__class__("=HYPERLINK(1)", project.main.robot.joints)
    project = project.replace_study(0, project.main.with_robot(robot))
    out = tmp_path / "r.csv"
    export_csv(project, out, "requirement")
    assert read_csv(out)[1][0] == "'=HYPERLINK(1)"


def test_export_combinations_option(tmp_path: Path) -> None:
    """--combinations worst (default) keeps robot A's workbook small; none leaves the sheet out."""
    book = tmp_path / "w.xlsx"
    # The survey scope: this is about the Combinations sheet, not the workspace certificate.
    assert main(["export", "sample:robot-a", str(book), "--scope", "survey"]) == 0
    assert book.stat().st_size < 1_000_000
    wb = openpyxl.load_workbook(book, read_only=True)
    assert wb["Combinations"].max_row == 2 + 1000
    assert "1,000 WORST of 531,441" in wb["Combinations"]["A1"].value
    wb.close()
    assert main(["export", "sample:robot-a", str(book), "--scope", "survey", "--combinations", "none"]) == 0
    assert "Combinations" not in openpyxl.load_workbook(book, read_only=True).sheetnames
    assert main(["export", "sample:robot-a", str(book), "--no-combinations", "--combinations", "all"]) == 2
