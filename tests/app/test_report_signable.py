"""A report a reviewer can sign (issue 26): approval block, the author in the PDF's metadata, the
scope in the summary verdict, the workspace verdict in Contents, the base/flange transform values,
and assumption 2 quoting the grid-to-box bound the report computed."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest

from robotol.app.report import Paragraph, ReportOptions, Table, build_report, render_pdf
from robotol.app.report.build import _contents
from robotol.app.report.serial_sections import robot_blocks
from robotol.core.io.project import load_sample
from robotol.core.verification import verify_study

OPTIONS = ReportOptions(levels=2, plots=False, scope="survey", author="J. Doe")


@pytest.fixture(scope="module")
def report():
    return build_report(load_sample("robot-a"), OPTIONS)


def test_the_report_has_an_approval_block_and_its_author_in_the_pdf(report, tmp_path: Path) -> None:
    approval = next(b for b in report.blocks if isinstance(b, Table) and b.columns[0] == "role")
    assert [r[0] for r in approval.rows] == ["prepared", "checked", "approved"]
    assert approval.columns == ("role", "name", "signature", "date")
    assert approval.rows[0][1] == "J. Doe"
    path = tmp_path / "r.pdf"
    render_pdf(report, path)
    assert re.search(rb"/Author\s*\(J\. Doe\)", path.read_bytes())


def test_the_summary_verdict_states_its_scope(report) -> None:
    verdict = next(b.text for b in report.blocks
                   if isinstance(b, Paragraph) and b.text.startswith("Verdict:"))
    assert "(robot-a at the 10 survey poses)" in verdict


def test_contents_name_each_workspace_certificates_verdict() -> None:
    contents = Paragraph("Contents: exact combination check with 3 levels.", "note")
    records = [{"name": "robot-a", "workspace": {"verdict": "certified"}}, {"name": "robot-b"}]
    assert _contents(contents, records).text.endswith(
        "; workspace certificate over the joint ranges: robot-a CERTIFIED.")
    assert _contents(contents, [{"name": "robot-b"}]) is contents


def test_the_flange_transform_values_are_shown() -> None:
    robot = load_sample("robot-a").main.robot
    flange = ((0.0, -1.0, 0.0, 12.5), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0, 80.25), (0.0, 0.0, 0.0, 1.0))
    tables = [b for b in robot_blocks(dataclasses.replace(robot, flange=flange)) if isinstance(b, Table)]
    shown = next(t for t in tables if t.caption.startswith("The flange transform"))
    assert shown.rows[0][1:] == ("0", "-1", "0", "12.5")
    assert shown.rows[2][4] == "80.25"
    assert not any(t.caption.startswith("The flange") for t in tables if t is not shown)


def test_assumption_2_quotes_the_grid_to_box_bound_computed(report) -> None:
    text = next(b.text for b in report.blocks if isinstance(b, Paragraph) and b.text.startswith("2. "))
    gaps = verify_study(load_sample("robot-a").main, scope="survey", levels=2).gaps
    bound = max(g.box_upper_bound for g in gaps)
    assert "not bounded in this report" not in text
    assert f"at most {bound:.6f} mm" in text
