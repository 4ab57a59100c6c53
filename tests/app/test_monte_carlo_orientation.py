"""The Monte Carlo result text with an orientation limit: the largest sampled angle and the limit."""

from __future__ import annotations

import dataclasses
import math

from robotol.app.gui.monte_carlo import summary_text
from robotol.core.io.project import load_sample
from robotol.core.serial.monte_carlo_study import MonteCarloSettings, monte_carlo_study


def test_summary_shows_the_largest_angle_and_the_limit_in_the_unit() -> None:
    project = load_sample("robot-a")
    study = dataclasses.replace(project.main, max_angle=math.radians(0.05))
    result = monte_carlo_study(study, MonteCarloSettings(samples=3000, seed=1))
    assert result.outside_angle > 0
    text = summary_text(result)
    assert f"r = {study.radius:g} mm, angle ≤ 0.05°" in text
    assert f"Largest sampled angle {math.degrees(result.max_angle):.4g}°" in text
    assert f"({result.outside_angle:,} samples beyond 0.05°)" in text
    assert "outside r or beyond the orientation limit" in text
    first = result.poses[0]
    assert f"max angle {math.degrees(first.max_angle):.4g}°" in text
    radians = summary_text(result, "rad")
    assert f"angle ≤ {math.radians(0.05):.4g} rad" in radians
    plain = summary_text(monte_carlo_study(project.main, MonteCarloSettings(samples=500, seed=1)))
    assert "angle" not in plain
