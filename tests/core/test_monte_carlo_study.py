"""The Monte Carlo check of a whole study (issue 17 item 7): pooled counts and their Wilson interval."""

from __future__ import annotations

from dataclasses import replace

import pytest

from robotol.core.io.project import load_sample
from robotol.core.serial.monte_carlo import monte_carlo
from robotol.core.serial.monte_carlo_study import MonteCarloSettings, monte_carlo_study, wilson_interval


def test_pools_the_poses_each_with_its_own_seed():
    study = load_sample("robot-a").main
    tight = replace(study, radius=0.5, poses=study.poses[:3])
    result = monte_carlo_study(tight, MonteCarloSettings(samples=2000, seed=5))
    assert len(result.poses) == 3
    for k, (q, pose) in enumerate(zip(tight.poses, result.poses, strict=True)):
        alone = monte_carlo(tight.robot, q, 0.5, samples=2000, seed=5 + k)
        assert pose.outside == alone.outside
        assert pose.max_distance == alone.max_distance
    assert result.samples == 6000
    assert result.outside == sum(p.outside for p in result.poses) > 0
    low, high = result.outside_interval
    assert low < result.outside_fraction < high
    assert result.max_distance == result.poses[result.worst_pose].max_distance


def test_wilson_interval_and_refusals():
    assert wilson_interval(0, 100)[0] == pytest.approx(0.0, abs=1e-15)
    assert wilson_interval(0, 100)[1] == pytest.approx(0.0370, abs=1e-4)  # the rule of three's cousin
    low, high = wilson_interval(50, 100)
    assert low == pytest.approx(0.4038, abs=1e-4)
    assert high == pytest.approx(0.5962, abs=1e-4)
    with pytest.raises(ValueError, match="samples per pose"):
        MonteCarloSettings(samples=0)
    with pytest.raises(ValueError, match="'uniform' or 'normal'"):
        MonteCarloSettings(distribution="beta")  # type: ignore[arg-type]
    study = load_sample("robot-a").main
    with pytest.raises(ValueError, match="no survey pose"):
        monte_carlo_study(replace(study, poses=()))
