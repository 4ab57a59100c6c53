"""One unit system end to end (issue 26): a degree project's report, charts and workbook show no
angle in rad, mrad or arc-seconds unless it is labelled as a conversion."""

from __future__ import annotations

import html
import re
from dataclasses import replace
from pathlib import Path

import openpyxl
import pytest
from matplotlib.figure import Figure

from robotol.app.report import Plot, ReportOptions, build_report, render_html
from robotol.core.io.excel import export_workbook
from robotol.core.io.project import load_sample
from robotol.core.model import AllocationSettings, Project
from robotol.core.serial.check import check_study

#: rad, mrad, µrad, arc-seconds (″ or the word)
ANGLE_IN_OTHER_UNITS = re.compile(r"\b(?:m|µ)?rad\b|µrad|″|arc-?sec", re.IGNORECASE)
#: How a conversion is labelled: ``(arc-seconds, conversion)``, ``1 µrad (= 5.72958e-05°, a conversion)``.
LABELLED = re.compile(r"″ \(arc-seconds, conversion\)|µrad \(= [^)]*°, a conversion\)")


@pytest.fixture(scope="module")
def degree_project() -> Project:
    project = load_sample("robot-a")
    assert project.display.angle_unit == "deg"
    return replace(project, allocation=AllocationSettings())   # the 1 µrad rounding step shows


def _unlabelled(text: str) -> list[str]:
    cleaned = LABELLED.sub("", text)
    return [cleaned[max(0, m.start() - 40):m.end() + 20] for m in ANGLE_IN_OTHER_UNITS.finditer(cleaned)]


def test_a_degree_projects_report_shows_angles_in_degrees(degree_project: Project) -> None:
    report = build_report(degree_project, ReportOptions(levels=2, plots=False, scope="survey"))
    text = html.unescape(re.sub(r"<[^>]+>", " ", render_html(report)))
    assert _unlabelled(text) == []
    assert "(= 5.72958e-05°, a conversion)" in text or "(= 0.0000572958°, a conversion)" in text
    worst = text.split("Worst combination (deviations):")[1].split(".")[0:3]
    assert "q1 -0.0225172°" in ".".join(worst)           # the worst combination carries its unit
    assert "d1 -0.15 mm" in ".".join(worst)


def test_a_degree_projects_charts_label_angles_in_degrees(degree_project: Project) -> None:
    report = build_report(degree_project, ReportOptions(levels=2, scatter_points=50, scope="survey"))
    texts: list[str] = []
    for block in report.blocks:
        if isinstance(block, Plot):
            fig = Figure()
            block.draw(fig)
            for ax in fig.axes:
                texts += [t.get_text() for t in ax.findobj(match=lambda a: hasattr(a, "get_text"))]
    joined = " | ".join(texts)
    assert "°" in joined
    assert _unlabelled(joined) == []


def test_a_degree_projects_workbook_shows_angles_in_degrees(degree_project: Project, tmp_path: Path) -> None:
    path = tmp_path / "a.xlsx"
    export_workbook(degree_project, path, check=check_study(degree_project.main, levels=2),
                    combination_levels=2, max_combination_rows=20)
    found = []
    for ws in openpyxl.load_workbook(path).worksheets:
        if ws.title in ("_exact", "Read me", "Solver"):   # Read me names import units; Solver's rad per unit
            continue                                       # rows are labelled conversion factors
        for row in ws.iter_rows():
            found += [f"{ws.title}!{c.coordinate}: {c.value}" for c in row
                      if isinstance(c.value, str) and _unlabelled(c.value)]
    assert found == []
    solver = openpyxl.load_workbook(path)["Solver"]
    labels = [str(c.value) for c in solver["A"]
              if isinstance(c.value, str) and ANGLE_IN_OTHER_UNITS.search(c.value)]
    assert labels == ["rad per unit", "arc [mm per rad or mm]"]   # conversions, labelled as such
