"""The yield in the report (section with its assumptions) and in the workbook (Yield sheet)."""

from __future__ import annotations

import dataclasses

import openpyxl
import pytest

from robotol.app.report.blocks import Heading, Paragraph, Table
from robotol.app.report.yield_section import yield_section
from robotol.core.distributions import StatisticalSettings
from robotol.core.io.excel import export_workbook
from robotol.core.io.project import load_project
from robotol.core.serial.yield_analysis import study_yield

PROJECT = load_project("sample:robot-a")
TRIPLED = PROJECT.main.with_robot(PROJECT.main.robot.with_tolerances(
    {p: t.scaled(3.0) for p, t in PROJECT.main.robot.tolerances().items()}))


def test_report_section_only_with_a_target_and_states_its_assumptions():
    assert yield_section(PROJECT, PROJECT.main) == ([], None)
    project = dataclasses.replace(PROJECT, statistics=StatisticalSettings(target=0.99))
    study = dataclasses.replace(TRIPLED, poses=TRIPLED.poses[8:9])
    blocks, record = yield_section(project, study)
    assert isinstance(blocks[0], Heading)
    assert "Statistical yield" in blocks[0].text
    table = next(b for b in blocks if isinstance(b, Table))
    assert len(table.rows) == 1
    text = " ".join(b.text for b in blocks if isinstance(b, Paragraph))
    assert "independently" in text
    assert "not a guarantee" in text
    # the same set, the same pose: the report's yield agrees with a separate run to their intervals
    other = study_yield(study, project.statistics, samples=50_000, seed=12345).poses[0]
    low, high = record["poses"][0]["interval"]
    assert low <= other.interval[1]
    assert other.interval[0] <= high


def test_workbook_yield_sheet(tmp_path):
    doc = {"tolerances": {}, "cost": 100.0, "yield": {
        "target": 0.9973, "distribution": "normal", "verdict": "verified", "worst_case_cost": 250.0,
        "saving_percent": 60.0, "exact_worst_case": {"max_distance": 2.4, "beyond_r": 1.4},
        "poses": [{"predicted": 0.998, "interval": [0.9978, 0.9982], "samples": 200_000, "pilot_samples": 0,
                   "method": "monte carlo", "fast_estimate": 0.9981, "max_distance": 1.7}]}}
    path = tmp_path / "y.xlsx"
    export_workbook(PROJECT, path, allocation=doc, combinations=False, solver=False)
    sheet = openpyxl.load_workbook(path)["Yield"]
    values = [[c.value for c in row] for row in sheet.iter_rows()]
    header = next(n for n, row in enumerate(values) if row[0] == "pose")
    assert values[header][1] == "predicted yield"
    assert values[header + 1][:5] == [1, 0.998, 0.9978, 0.9982, 200_000]
    assert any("independent" in str(v) for row in values[:header] for v in row)


def test_workbook_settings_round_trip_the_laws_and_the_target(tmp_path):
    from robotol.core.distributions import ToleranceDistribution
    from robotol.core.io.excel import read_workbook

    path = tmp_path / "stats.xlsx"
    export_workbook(PROJECT, path, combinations=False, solver=False)
    assert read_workbook(path).statistics == StatisticalSettings()  # defaults: no rows, read as defaults
    stats = StatisticalSettings(link=ToleranceDistribution("normal", 4.0, 0.25),
                                joint=ToleranceDistribution("uniform"), target=0.99994)
    export_workbook(dataclasses.replace(PROJECT, statistics=stats), path, combinations=False, solver=False,
                    keep_user_content=False)
    assert read_workbook(path).statistics == stats
    book = openpyxl.load_workbook(path)
    sheet = book["Settings"]
    row = next(r for r in sheet.iter_rows() if r[0].value == "link law")
    row[1].value = "cauchy"
    book.save(path)
    with pytest.raises(ValueError, match=r"Settings.*link law.*normal k=3"):
        read_workbook(path)
