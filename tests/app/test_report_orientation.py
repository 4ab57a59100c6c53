"""The report with an orientation limit: the requirement, verdict and per-pose table show the
angle and the limit in the project's angle unit; the ISO 9283 paragraph names orientation."""

from __future__ import annotations

import math
import re
from dataclasses import replace

import pytest

from robotol.app.report import ReportOptions, build_report, render_html
from robotol.core.io.project import load_sample
from robotol.core.model import DisplaySettings
from robotol.core.serial.check import check_study

LEVELS = 2
TABLES = ReportOptions(levels=LEVELS, plots=False, source="sample:robot-a", scope="survey")
LIMIT = math.radians(0.08)


def limited(unit: str = "deg"):
    project = load_sample("robot-a")
    project = project.replace_study(0, replace(project.main, max_angle=LIMIT))
    return replace(project, display=DisplaySettings(unit))


@pytest.mark.parametrize("unit", ["deg", "rad"])
def test_verdict_and_pose_table_show_the_angle_and_the_limit(unit: str) -> None:
    project = limited(unit)
    expected = check_study(project.main, levels=LEVELS)
    assert not expected.passed
    assert expected.outside_angle > 0
    assert expected.max_distance < project.main.radius  # ... while its position passes
    report = build_report(project, TABLES)
    assert report.passed is False
    text = render_html(report)
    shown = math.degrees if unit == "deg" else float
    symbol = "°" if unit == "deg" else " rad"
    largest = f"{shown(expected.max_angle):.4g}{symbol}"
    limit = f"{shown(LIMIT):.4g}{symbol}"
    assert f"turns by up to {largest} &gt; the orientation limit {limit} at pose " \
           f"{expected.worst_angle_pose + 1}" in text
    assert f"{expected.outside:,} of {expected.combinations:,} combinations" in text
    assert f"must also keep its nominal orientation within {limit}" in text
    header = f"max angle [{symbol.strip()}]"
    assert f"<th>{header}</th><th>beyond angle limit</th>" in text
    for k, pose in enumerate(expected.poses, start=1):
        row = re.search(rf"<tr><td class=\"l\">{k}</td><td class=\"r\">{pose.combinations:,}</td>"
                        rf"<td class=\"r\">{pose.max_distance:.6f}</td>(.*?)</tr>", text)
        assert row, f"no row of pose {k}"
        cells = re.findall(r"<td[^>]*>(.*?)</td>", row.group(1))
        assert float(cells[0]) == pytest.approx(shown(pose.max_angle), rel=1e-3)
        assert cells[1] == f"{pose.outside_angle:,}"
    record = report.summary["robots"][0]
    assert record["orientation_limit"] == LIMIT
    assert record["max_angle"] == expected.max_angle
    assert record["requirement"] == f"r = {project.main.radius:g} mm; angle ≤ {limit}"
    assert "the position and the orientation parts of what ISO 9283 calls pose accuracy" in text


def test_without_a_limit_the_report_has_no_angle_column() -> None:
    text = render_html(build_report(load_sample("robot-a"), TABLES))
    assert "max angle" not in text
    assert "orientation limit " not in text.replace("no orientation limit is set", "")
    assert "The orientation part is not assessed here" in text
