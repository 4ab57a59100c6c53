"""The yield auto-fix's variance contributions against an independent Monte Carlo (issue 28)."""

from __future__ import annotations

import numpy as np
import pytest

from robotol.core.allocation.yield_autofix import autofix_for_yield, contributions
from robotol.core.distributions import StatisticalSettings
from robotol.core.io.project import load_sample
from tests.cli.test_allocate_yield import _oracle_distances


def test_contributions_sum_to_the_mean_squared_error_of_an_independent_monte_carlo():
    study = load_sample("robot-a").main
    stats = StatisticalSettings()
    q = study.poses[3]
    contrib = contributions(study, stats, q)
    rng = np.random.default_rng(5150)
    n = 40_000
    draws = {pid: rng.normal(t.center, t.half_width / 3.0, n) for pid, t in study.robot.tolerances().items()}
    mean_square = float(np.mean(_oracle_distances(study.robot, q, draws) ** 2))
    assert sum(contrib.values()) * study.radius**2 == pytest.approx(mean_square, rel=0.03)
    # one parameter alone: its own contribution
    pid = max(contrib, key=contrib.__getitem__)
    alone = {pid: draws[pid]}
    single = float(np.mean(_oracle_distances(study.robot, q, alone) ** 2))
    assert contrib[pid] * study.radius**2 == pytest.approx(single, rel=0.03)


def test_autofix_for_yield_refuses_bad_settings():
    study = load_sample("robot-a").main
    project = load_sample("robot-a")
    for kwargs, word in (({"factor": 1.0}, "factor"), ({"share": 0.0}, "share")):
        with pytest.raises(ValueError, match=word):
            autofix_for_yield(study, project.allocation, StatisticalSettings(), 0.99, **kwargs)
    with pytest.raises(ValueError, match="yield target"):
        autofix_for_yield(study, project.allocation, StatisticalSettings(), 1.0)
