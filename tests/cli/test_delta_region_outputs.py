"""Issue 24 item 7: the report and the workbook show the delta's work region and its verdict."""

from __future__ import annotations

import dataclasses

import openpyxl
import pytest

from robotol.app.cli import main
from robotol.app.report.blocks import Paragraph
from robotol.app.report.delta_section import region_blocks
from robotol.core.delta import DeltaWorkRegion, design_tolerances
from robotol.core.delta.region_certificate import certify_region
from robotol.core.io.excel.delta_sheets import delta_design_table
from robotol.core.io.project import load_project, save_project


@pytest.fixture(scope="module")
def region_project(tmp_path_factory):
    project = load_project("sample:delta")
    cylinder = DeltaWorkRegion(radius=100.0, z_range=(-820.0, -760.0))
    path = tmp_path_factory.mktemp("delta") / "region.robotol.json"
    save_project(dataclasses.replace(project, delta=dataclasses.replace(project.delta, work_region=cylinder)),
                 path)
    return path


def test_report_states_the_region_and_its_certificate(region_project, tmp_path, capsys):
    out = tmp_path / "r.html"
    assert main(["report", str(region_project), "-o", str(out), "--no-plots", "--allocate"]) == 0
    html = out.read_text(encoding="utf-8")
    assert "Verification over the work region" in html
    assert "CERTIFIED over the work region" in html
    assert "radius R" in html
    assert "100 mm" in html


def test_a_not_proven_region_is_a_note_never_a_failure():
    delta = design_tolerances(load_project("sample:delta").delta).robot
    region = dataclasses.replace(delta, work_region=DeltaWorkRegion(radius=40.0, z_range=(-800.0, -770.0)))
    cert = certify_region(region, widths=region.widths * 1.95, budget=1)  # the first cells only: unproven
    assert cert.verdict == "undecided"
    verdicts = [b for b in region_blocks(cert) if isinstance(b, Paragraph) and "NOT PROVEN" in b.text]
    assert len(verdicts) == 1
    assert verdicts[0].kind == "note"
    rows = delta_design_table({"tolerances": {}, "check": {}, "workspace": cert.to_dict()}).rows
    assert ["work region verdict", "NOT PROVEN"] in rows


def test_workbook_design_sheet_carries_the_region_verdict(region_project, tmp_path, capsys):
    book = tmp_path / "d.xlsx"
    assert main(["export", str(region_project), str(book), "--allocate"]) == 0
    sheet = openpyxl.load_workbook(book)["Delta design"]
    values = {row[0]: row[1] for row in sheet.iter_rows(values_only=True) if row and row[0]}
    assert values["work region verdict"] == "CERTIFIED"
    assert values["work region radius"] == 100.0
    assert values["proven bound on f"] <= 0.05
    assert "Work region: CERTIFIED" in str(next(sheet.iter_rows(values_only=True))[0])
