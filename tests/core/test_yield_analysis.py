"""Yield analysis (issue 28): laws, exact kinematics of many robots, closed-form tail oracles."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from robotol.core.distributions import StatisticalSettings, ToleranceDistribution
from robotol.core.io.project import load_project, project_from_dict, project_to_dict
from robotol.core.model import DHJoint, SerialRobot, Tolerance
from robotol.core.serial.kinematics import forward
from robotol.core.serial.yield_analysis import (
    PoseKinematics,
    clopper_pearson,
    draw_standard,
    fast_outside,
    from_standard_normal,
    log_density,
    pose_yield,
    toleranced,
)

ROBOT_A = load_project("sample:robot-a").main
NORMAL = StatisticalSettings()
UNIFORM = StatisticalSettings().with_everywhere(ToleranceDistribution("uniform"))


def _planar(h: float) -> SerialRobot:
    """One joint whose d1 and a1 deviations move the tool along z and x: e = (δa, 0, δd) exactly."""
    tol = {"d": Tolerance.symmetric(h), "a": Tolerance.symmetric(h)}
    return SerialRobot("planar", (DHJoint(d=100.0, a=50.0, tolerances=tol),))


# ---- laws


@pytest.mark.parametrize("law", [ToleranceDistribution(), ToleranceDistribution("normal", 4.0, 0.3),
                                 ToleranceDistribution("uniform"), ToleranceDistribution("triangular")])
def test_law_moments_and_density_against_samples(law):
    u = draw_standard(law, np.random.default_rng(5), 400_000)
    assert np.mean(u) == pytest.approx(law.mean, abs=4e-3)
    assert np.var(u) == pytest.approx(law.variance, rel=1e-2)
    centred = u - np.mean(u)
    k4 = np.mean(centred**4) - 3 * np.var(u) ** 2
    assert k4 == pytest.approx(law.fourth_cumulant, abs=4e-3)
    # the density integrates to one (trapezoid over a wide grid)
    grid = np.linspace(-3, 3, 200_001)
    assert np.trapezoid(np.exp(log_density(law, grid)), grid) == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize("shape", ["normal", "uniform", "triangular"])
def test_gaussian_copula_gives_the_law(shape):
    from scipy import stats

    law = ToleranceDistribution(shape)
    z = np.linspace(-8, 8, 2001)
    u = from_standard_normal(law, z)
    # F(u) = Φ(z): the law's own CDF, written here in closed form
    cdf = {"normal": lambda v: stats.norm.cdf(v, 0, 1 / 3), "uniform": lambda v: (v + 1) / 2,
           "triangular": lambda v: np.where(v < 0, (v + 1) ** 2 / 2, 1 - (1 - v) ** 2 / 2)}[shape]
    assert np.max(np.abs(cdf(u) - stats.norm.cdf(z))) < 1e-9
    assert np.all(np.diff(u) >= 0)


def test_capability_cp_cpk():
    law = ToleranceDistribution.from_capability(1.33, 1.0)
    assert law.sigmas == pytest.approx(3.99)
    assert law.cpk == pytest.approx(1.0)
    # Cpk = distance from the mean to the nearer limit / 3σ, computed from the law's own numbers
    sigma = 1 / law.sigmas
    assert min(1 - law.shift, 1 + law.shift) / (3 * sigma) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="normal law only"):
        ToleranceDistribution("uniform", sigmas=4.0)
    with pytest.raises(ValueError, match="between 0.5 and 12"):
        ToleranceDistribution("normal", sigmas=0.1)


def test_statistics_in_the_project_file_round_trip_and_old_files_load():
    project = load_project("sample:robot-a")
    doc = project_to_dict(project)
    assert "statistics" not in doc  # defaults: older files stay byte-identical
    stats = StatisticalSettings(joint=ToleranceDistribution("uniform"),
                                parameters={"d1": ToleranceDistribution("triangular")}, target=0.9973)
    changed = dataclasses.replace(project, statistics=stats)
    again = project_from_dict(project_to_dict(changed))
    assert again == changed
    assert again.statistics.of("d1").shape == "triangular"
    assert again.statistics.of("q2").shape == "uniform"
    assert again.statistics.of("a2").shape == "normal"
    bad = project_to_dict(changed)
    bad["statistics"]["link"] = {"shape": "cauchy"}
    with pytest.raises(ValueError, match=r"statistics.*link.*cauchy"):
        project_from_dict(bad)


# ---- exact kinematics of many robots


def test_pose_kinematics_matches_forward_exactly():
    robot = ROBOT_A.robot
    ids = list(toleranced(robot))
    rng = np.random.default_rng(3)
    for q in ROBOT_A.poses[:3]:
        kin = PoseKinematics(robot, q, ids)
        dev = rng.normal(0, 0.05, (40, len(ids)))
        points, rotations = kin.evaluate(dev, rotations=True)
        ref = forward(robot, np.broadcast_to(np.array(q), (40, 6)), {p: dev[:, k] for k, p in enumerate(ids)})
        assert np.max(np.abs(points - ref[:, :3, 3])) < 1e-9
        assert np.max(np.abs(rotations - ref[:, :3, :3])) < 1e-12


# ---- the estimators against closed forms


def test_clopper_pearson_against_the_binomial():
    from scipy import stats

    low, high = clopper_pearson(7, 1000)
    assert stats.binom.sf(6, 1000, low) == pytest.approx(0.025, rel=1e-6)
    assert stats.binom.cdf(7, 1000, high) == pytest.approx(0.025, rel=1e-6)
    assert clopper_pearson(0, 1000)[0] == 0.0


def test_normal_tail_closed_form_monte_carlo_and_importance_sampling():
    # |e|²/σ² is χ² with 2 degrees of freedom: P(|e| > r) = exp(−r²/2σ²)
    h = 0.3
    sigma = h / 3
    robot = _planar(h)
    for radius in (2.5 * sigma, 4.6 * sigma):
        exact = math.exp(-radius**2 / (2 * sigma**2))
        assert fast_outside(robot, (0.0,), radius, NORMAL) == pytest.approx(exact, rel=1e-9)
        result = pose_yield(robot, (0.0,), radius, NORMAL, samples=60_000, seed=11)
        low, high = result.outside_interval
        assert low <= exact <= high
        assert result.method == ("monte carlo" if exact > 1e-2 else "importance sampling")
    # at 2.5e-5 the importance-sampling interval is tight: ±15 % at 60,000 robots
    assert (high - low) / exact < 0.3


def test_uniform_tail_closed_form_importance_sampling():
    # square [-h, h]² outside the circle of radius r, h < r < h√2 (quarter-disc area in the square)
    h = 0.3
    robot = _planar(h)
    radius = 1.40 * h
    quarter = h * math.sqrt(radius**2 - h**2) + radius**2 / 2 * (math.pi / 2 - 2 * math.acos(h / radius))
    inside = quarter / h**2
    exact = 1 - inside
    assert 1e-5 < exact < 1e-3
    result = pose_yield(robot, (0.0,), radius, UNIFORM, samples=60_000, seed=4, method="importance sampling")
    low, high = result.outside_interval
    assert low <= exact <= high
    assert (high - low) / exact < 0.4
    plain = pose_yield(robot, (0.0,), radius, UNIFORM, samples=60_000, seed=4, method="monte carlo")
    assert plain.outside_interval[1] - plain.outside_interval[0] > high - low  # the variance reduction


def test_yield_is_deterministic_given_the_seed_and_refuses_bad_input():
    robot = _planar(0.3)
    one = pose_yield(robot, (0.0,), 0.4, NORMAL, samples=5_000, seed=9)
    assert one == pose_yield(robot, (0.0,), 0.4, NORMAL, samples=5_000, seed=9)
    assert one != pose_yield(robot, (0.0,), 0.4, NORMAL, samples=5_000, seed=10)
    with pytest.raises(ValueError, match="samples per pose"):
        pose_yield(robot, (0.0,), 0.4, NORMAL, samples=10)
    with pytest.raises(ValueError, match="no toleranced parameter"):
        pose_yield(robot.with_tolerances({}, clear=True), (0.0,), 0.4, NORMAL)


@pytest.mark.parametrize("stats", [NORMAL, UNIFORM], ids=["normal", "uniform"])
def test_importance_sampling_agrees_with_plain_monte_carlo_on_robot_a(stats):
    # Table 2 tripled (the example): 12 parameters, about 0.1-0.3 % outside at pose 9
    robot = ROBOT_A.robot.with_tolerances({p: t.scaled(3.0) for p, t in ROBOT_A.robot.tolerances().items()})
    q = ROBOT_A.poses[8]
    plain = pose_yield(robot, q, 1.0, stats, samples=100_000, seed=1, method="monte carlo")
    weighted = pose_yield(robot, q, 1.0, stats, samples=30_000, seed=2, method="importance sampling")
    assert plain.failing > 50
    assert weighted.outside_interval[0] <= plain.outside_interval[1]
    assert plain.outside_interval[0] <= weighted.outside_interval[1]
