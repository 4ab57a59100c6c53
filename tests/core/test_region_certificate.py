"""The delta work region's certificate (issue 24 item 7) against independent oracles.

Oracles: ``check_design`` (the survey check through ``deviation_jacobians``) for the formula,
dense sampling of cells and of the region (its boundary included) for the bounds, finite
differences for the gradient enclosures.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from robotol.core.delta import DeltaWorkRegion, check_design, design_tolerances
from robotol.core.delta import region_certificate as rc
from robotol.core.delta.kinematics import sample_workspace
from robotol.core.delta.region_intervals import mean_value_upper
from robotol.core.delta.work_region import design_over_region
from robotol.core.io.project import load_project


@pytest.fixture(scope="module")
def designed():
    return design_tolerances(load_project("sample:delta").delta).robot


def _grid(radius, zlo, zhi, nr=21, nphi=121, nz=11):
    r, p, z = np.meshgrid(np.linspace(0, radius, nr), np.linspace(-np.pi, np.pi, nphi),
                          np.linspace(zlo, zhi, nz), indexing="ij")
    return np.stack([r * np.cos(p), r * np.sin(p), z], -1).reshape(-1, 3)


def test_f_is_invariant_under_the_120_degree_turn_the_certificate_relies_on(designed):
    rng = np.random.default_rng(5)
    pts = np.column_stack([rng.uniform(-300, 300, 30), rng.uniform(-300, 300, 30),
                           rng.uniform(-850, -550, 30)])
    c, s = math.cos(2 * math.pi / 3), math.sin(2 * math.pi / 3)
    turned = pts @ np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    for model in ("closed_loop", "centroid"):
        assert np.allclose(rc.region_f(designed, turned, model=model),
                           rc.region_f(designed, pts, model=model), rtol=1e-13, atol=0)


@pytest.mark.parametrize("model", ["closed_loop", "centroid"])
def test_region_f_is_the_survey_checks_f(designed, model):
    pts = sample_workspace(designed.geometry, 40, seed=3, theta_limits=designed.theta_limits,
                           radius=450.0, z_range=(-900.0, -500.0))
    ref = check_design(dataclasses.replace(designed, poses=tuple(map(tuple, pts))), model=model).f
    assert np.allclose(rc.region_f(designed, pts, model=model), ref, rtol=1e-12, atol=0)


@pytest.mark.parametrize("model", ["closed_loop", "centroid"])
def test_cell_bounds_contain_dense_samples_and_finite_difference_gradients(designed, model):
    tables, sig2 = rc._tables(designed), rc._sig2(designed, None)
    rng = np.random.default_rng(7)
    centres = np.column_stack([rng.uniform(20, 440, 12), rng.uniform(-np.pi, np.pi, 12),
                               rng.uniform(-840, -560, 12)])
    half = np.column_stack([rng.uniform(0.2, 6, 12), rng.uniform(0.001, 0.02, 12), rng.uniform(0.2, 6, 12)])
    lo, hi = centres - half, centres + half
    box, _ = rc._f2_interval(designed, tables, sig2, lo, hi, model)
    bound = mean_value_upper(box)
    at_centre = rc._f2_points(designed, tables, sig2, centres, model)
    assert np.all(box.clo <= at_centre)
    assert np.all(at_centre <= box.chi)
    for i in range(12):
        pts = lo[i] + rng.random((400, 3)) * (hi[i] - lo[i])
        f2 = rc._f2_points(designed, tables, sig2, pts, model)
        assert f2.max() <= bound[i]
        assert f2.min() >= box.lo[i]
        # the mean-value bound is not far above the sampled maximum on a small cell
        assert bound[i] <= f2.max() * 1.5
        for j, step in enumerate((1e-4, 1e-7, 1e-4)):
            e = np.zeros(3)
            e[j] = step
            fd = (rc._f2_points(designed, tables, sig2, pts[:20] + e, model)
                  - rc._f2_points(designed, tables, sig2, pts[:20] - e, model)) / (2 * step)
            tol = 1e-6 * np.abs(fd).max() + 1e-12
            assert np.all(fd >= box.glo[i, j] - tol)
            assert np.all(fd <= box.ghi[i, j] + tol)


def _scaled(robot, radius, zlo, zhi, fraction):
    """The robot on a small region, widths scaled so the dense maximum is ``fraction`` f_max."""
    region = dataclasses.replace(robot, work_region=DeltaWorkRegion(radius=radius, z_range=(zlo, zhi)))
    dense = rc.region_f(region, _grid(radius, zlo, zhi)).max()
    return region, region.widths * fraction * region.f_max / dense


def test_certified_region_holds_at_every_dense_pose_and_the_bound_is_above_them(designed):
    region, widths = _scaled(designed, 40.0, -800.0, -770.0, 0.9)
    cert = rc.certify_region(region, widths=widths, budget=3000)
    assert cert.verdict == "certified", cert.headline()
    dense = rc.region_f(region, _grid(40.0, -800.0, -770.0, 31, 181, 16), widths=widths)
    assert dense.max() <= cert.upper_bound <= region.f_max * (1 + 1e-9)
    assert cert.worst_f >= dense.max() * (1 - 1e-9)         # the search finds the maximum
    again = rc.certify_region(region, widths=widths, budget=3000)
    assert (again.cells, again.upper_bound, again.worst_xyz) == (cert.cells, cert.upper_bound, cert.worst_xyz)


def test_a_region_above_f_max_fails_with_a_pose_the_survey_check_fails(designed):
    region, widths = _scaled(designed, 40.0, -800.0, -770.0, 1.003)
    cert = rc.certify_region(region, widths=widths, budget=3000)
    assert cert.verdict == "fails"
    assert cert.upper_bound is None
    probe = dataclasses.replace(region.with_tolerances(widths), poses=(cert.worst_xyz,))
    assert check_design(probe).passed is False
    x, y, z = cert.worst_xyz
    assert math.hypot(x, y) <= 40.0 + 1e-9
    assert -800.0 <= z <= -770.0


def test_a_spent_budget_is_not_proven_with_its_bound_never_a_failure(designed):
    region, widths = _scaled(designed, 40.0, -800.0, -770.0, 0.999)
    cert = rc.certify_region(region, widths=widths, budget=1)   # the 32 first cells only
    assert cert.verdict == "undecided"
    assert cert.upper_bound > region.f_max
    assert cert.gap > 0
    assert cert.headline().startswith("NOT PROVEN")
    assert "FAIL" not in cert.headline()
    assert cert.to_dict()["verdict"] == "undecided"


def test_issue_24_rim_poses_hold_after_the_region_design():
    """Issue 24 item 7: radius 450 mm, z in [-850, -550] mm; the bottom rim at 119.5°, 239.5°, 359.5°."""
    delta = load_project("sample:delta").delta
    region = dataclasses.replace(delta, work_region=DeltaWorkRegion(radius=450.0, z_range=(-850.0, -550.0)))
    result = design_over_region(region, samples=300, budget=40)
    rim = tuple((450.0 * math.cos(math.radians(a)), 450.0 * math.sin(math.radians(a)), -850.0)
                for a in (119.5, 239.5, 359.5))
    check = check_design(dataclasses.replace(result.robot, poses=rim))
    assert check.passed or result.verdict == "fails"
    assert check.passed
    assert result.verdict in ("certified", "undecided", "fails")
    assert result.reason
    assert result.robot.poses == delta.poses
