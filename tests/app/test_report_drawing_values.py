"""Values for the drawing (issue 26): every printed value derives from the value it describes.

Oracles: the encoder count is checked against a brute-force search for the fewest counts N with
2π/N ≤ h; "never wider" is checked by comparing every drawing interval and every printed deviation
with the checked tolerance exactly (no slack), over every rounding rule and the bundled samples.
"""

from __future__ import annotations

import html
import math
import re
from dataclasses import replace
from decimal import Decimal

import pytest

from robotol.app.report import ReportOptions, build_report, render_html
from robotol.app.report import drawing as drawing_module
from robotol.app.report.cells import encoder_counts_needed
from robotol.app.report.drawing import drawing_blocks, drawing_values, inward_text
from robotol.core import units
from robotol.core.io.project import load_sample
from robotol.core.model import AllocationSettings, DisplaySettings, SerialRobot, Tolerance
from robotol.core.verification import Verification, verify_study

TABLES = ReportOptions(levels=2, plots=False, source="sample:robot-a", scope="survey")
RULES = (AllocationSettings(), AllocationSettings(iso_grades=True), AllocationSettings(link_grid=0.01),
         AllocationSettings(link_grid=0.003), AllocationSettings(encoder_counts=(16000, 20000, 131072)),
         AllocationSettings(encoder_counts=(4096, 16000, 65536), iso_grades=True, link_grid=0.02))
SAMPLES = ("robot-a", "robot-b", "robot-d", "puma560", "robot-family")


def _fewest_counts(h: float) -> int:
    """Brute force: the smallest N with 2π/N ≤ h, searched from below ⌊2π/h⌋ − 2."""
    n = max(1, int(2 * math.pi / h) - 2)
    while 2 * math.pi / n > h * (1 + 1e-15):
        n += 1
    return n


@pytest.mark.parametrize("counts", [16000, 20000, 62832, 131072, 4096, 1, 7, 99991, 1 << 20])
def test_an_encoder_tolerance_needs_exactly_its_own_counts(counts: int) -> None:
    assert encoder_counts_needed(2 * math.pi / counts) == counts


def test_encoder_counts_are_the_fewest_that_resolve_the_tolerance() -> None:
    for h in (0.000393, 0.000314, 0.0001, 1e-5, 0.0123, 2.5e-4, 3.14159e-4):
        n = encoder_counts_needed(h)
        assert n == _fewest_counts(h), h
        assert 2 * math.pi / n <= h * (1 + 1e-12)
        assert 2 * math.pi / (n - 1) > h


def _robots() -> list[SerialRobot]:
    robots = []
    for name in SAMPLES:
        robots += [s.robot for s in load_sample(name).studies]
    return robots


def test_no_drawing_value_is_wider_than_its_tolerance_over_every_rule_and_sample() -> None:
    seen = 0
    for robot in _robots():
        for settings in RULES:
            for v in drawing_values(robot, settings):
                assert v.checked.lower <= v.drawing.lower <= v.drawing.upper <= v.checked.upper, v
                angular = v.unit == "rad"
                for value, limit in ((v.drawing.lower, v.checked.lower), (v.drawing.upper, v.checked.upper)):
                    for unit in ("rad", "deg"):
                        printed = Decimal(inward_text(value, angular, unit))
                        assert abs(printed) <= abs(Decimal(repr(units.to_shown(limit, angular, unit)))), v
                if v.parameter.startswith("q") and v.drawing.upper > 0:
                    needed = encoder_counts_needed(min(-v.drawing.lower, v.drawing.upper))
                    assert v.meaning == f"encoder ≥ {needed:,} counts/rev"
                seen += 1
    assert seen > 100


def test_robot_a_q4_to_q6_are_not_widened_to_two_pi_over_20000() -> None:
    robot = load_sample("robot-a").main.robot
    settings = AllocationSettings(encoder_counts=(16000, 20000))
    values = {v.parameter: v for v in drawing_values(robot, settings)}
    assert robot.tolerances()["q4"].upper == 0.000314 < 2 * math.pi / 20000
    for q in ("q4", "q5", "q6"):
        assert values[q].drawing == Tolerance(-0.000314, 0.000314)   # 1 µrad, not 2π/20000
        assert values[q].meaning == "encoder ≥ 20,011 counts/rev"
    assert values["q1"].rule == "encoder 2π/16000"
    assert values["q1"].meaning == "encoder ≥ 16,000 counts/rev"


def _drawing_text(project) -> str:
    text = html.unescape(re.sub(r"<[^>]+>", " ", render_html(build_report(project, TABLES))))
    return text.split("Values for the drawing")[1].split("Assumptions and limits")[0]


def test_robot_a_report_prints_no_encoder_below_what_its_tolerance_needs() -> None:
    project = load_sample("robot-a")
    project = replace(project, display=DisplaySettings(angle_unit="rad"))
    part = _drawing_text(project)
    assert "15,984" not in part
    assert "19,980" not in part
    assert "encoder 2π/16000" in part
    assert "encoder ≥ 16,000 counts/rev" in part
    assert "2π/20000" not in part                       # 0.000314 < 2π/20000: not that encoder
    assert "0.000314159" not in part                    # ... so never printed wider than checked
    for n in re.findall(r"2π/(\d+)", part):
        assert f"encoder ≥ {int(n):,} counts/rev" in part  # the tolerance 2π/N is shown with that N
    for n in re.findall(r"encoder ≥ ([\d,]+) counts/rev", part):
        assert int(n.replace(",", "")) >= 16000


def test_drawing_values_are_verified_in_the_projects_scope(monkeypatch: pytest.MonkeyPatch) -> None:
    study = load_sample("robot-a").main
    project = load_sample("robot-a")
    project = replace(project, allocation=AllocationSettings(encoder_counts=(16000, 20000)))
    calls: list[str | None] = []

    def spy(s, **kwargs):  # the workspace certificate is slow: record the scope, verify the survey
        calls.append(kwargs["scope"])
        checked = verify_study(s, **{**kwargs, "scope": "survey"})
        return Verification(kwargs["scope"], checked.check)

    monkeypatch.setattr(drawing_module, "verify_study", spy)
    blocks = drawing_blocks(study, project, 2, scope="workspace")
    assert calls == ["workspace"]
    assert "PASS at the 10 survey poses and over the workspace" in blocks[-1].text
    drawing_blocks(study, project, 2, scope="survey")
    assert calls == ["workspace", "survey"]
