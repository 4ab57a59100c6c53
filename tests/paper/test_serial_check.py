"""Serial paper §VI.I: robot A (Tables 1-2) passes the combined check of 531,441 cases per pose."""

import numpy as np
import pytest

from robotol.core.io.project import load_sample
from robotol.core.serial.check import check_study
from robotol.core.serial.monte_carlo import monte_carlo


def test_robot_a_table_2_has_no_point_outside_r_1mm_at_531441_cases():
    study = load_sample("robot-a").main
    result = check_study(study, levels=3)
    assert all(p.combinations == 531_441 for p in result.poses)
    assert result.passed
    assert result.max_distance < 1.0
    # The corners carry the worst case: 2 levels find the same maximum as 3.
    corners = check_study(study, levels=2)
    assert corners.max_distance == pytest.approx(result.max_distance, abs=1e-9)


def test_exact_maximum_bounds_a_large_monte_carlo():
    study = load_sample("robot-a").main
    exact = check_study(study, levels=2)
    for k in (0, 8):
        mc = monte_carlo(study.robot, study.poses[k], study.radius, samples=50_000, seed=k)
        assert mc.outside == 0
        assert mc.max_distance <= exact.poses[k].max_distance + 1e-9
        assert mc.max_distance > 0.6 * exact.poses[k].max_distance
    assert np.isfinite(exact.max_distance)
