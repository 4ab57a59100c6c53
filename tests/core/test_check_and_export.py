"""The shared "check what is missing, then export" pipeline (window and ``robotol export``)."""

from __future__ import annotations

from openpyxl import load_workbook

from robotol.core.io.check_and_export import check_and_export, complete_checks
from robotol.core.io.project import load_sample
from robotol.core.serial.check import check_study


def test_missing_checks_are_run_and_held_ones_reused(tmp_path):
    project = load_sample("robot-family")
    studies = [s for s in project.studies if s.poses]
    first = check_study(studies[0], levels=2)
    checks = complete_checks(project, levels=2, held_checks={studies[0].robot.name: first})
    assert checks[0] is first  # reused, not recomputed
    for study, check in zip(studies[1:], checks[1:], strict=True):
        assert check.to_dict() == check_study(study, levels=2).to_dict()
    assert complete_checks(project, results=False) == ()


def test_check_and_export_writes_the_results_it_checked(tmp_path):
    project = load_sample("robot-a")
    calls = []
    written = check_and_export(project, tmp_path / "a.xlsx", levels=2, combinations=False,
                               progress=lambda done, total: calls.append((done, total)) or True)
    assert written.checked_here == 1
    assert written.summary() == f"robot-a PASS ({written.checks[0].max_distance:.6f} mm)"
    assert calls[-1] == (1000, 1000)
    book = load_workbook(tmp_path / "a.xlsx", read_only=True)
    assert "Results" in book.sheetnames
    book.close()
    bare = check_and_export(project, tmp_path / "b.xlsx", results=False)
    assert bare.checks == ()
    assert bare.checked_here == 0
