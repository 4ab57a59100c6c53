"""Allocation to a yield target over the workspace (issue 28): a planar 2R arm and a closed-form oracle."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robotol.core.allocation.yield_allocation import allocate_for_yield, allocate_for_yield_over_workspace
from robotol.core.distributions import StatisticalSettings
from robotol.core.model import AllocationSettings, DHJoint, RobotStudy, SerialRobot, Tolerance

ARM = SerialRobot("planar-2r", (
    DHJoint(a=300.0, qlim=(-2.0, 2.0), tolerances={"a": Tolerance.symmetric(0.1)}),
    DHJoint(a=200.0, qlim=(-2.5, 2.5), tolerances={"a": Tolerance.symmetric(0.1)})))
# folded at the survey pose: the stretched poses of the joint ranges are worse
FOLDED = RobotStudy(ARM, 1.0, ((0.0, 2.4),))


def _oracle_outside(tolerances, q, robots=200_000, seed=2468):
    """Wilson 95 % interval of the fraction outside r = 1 mm: the 2R tip in closed form, normal
    deviations with σ = half-width / 3, drawn here."""
    rng = np.random.default_rng(seed)
    draw = {p: rng.normal(0.0, tolerances[p].half_width / 3.0, robots) for p in ("a1", "a2", "q1", "q2")}
    t1 = q[0] + draw["q1"]
    t12 = t1 + q[1] + draw["q2"]
    x = (300.0 + draw["a1"]) * np.cos(t1) + (200.0 + draw["a2"]) * np.cos(t12)
    y = (300.0 + draw["a1"]) * np.sin(t1) + (200.0 + draw["a2"]) * np.sin(t12)
    x0 = 300.0 * math.cos(q[0]) + 200.0 * math.cos(q[0] + q[1])
    y0 = 300.0 * math.sin(q[0]) + 200.0 * math.sin(q[0] + q[1])
    k = int(np.count_nonzero(np.hypot(x - x0, y - y0) > 1.0))
    z = 1.959963984540054
    p = k / robots
    centre = (p + z * z / (2 * robots)) / (1 + z * z / robots)
    half = z * math.sqrt(p * (1 - p) / robots + z * z / (4 * robots * robots)) / (1 + z * z / robots)
    return centre - half, centre + half


def test_workspace_worst_poses_are_added_and_the_result_holds_there():
    result = allocate_for_yield_over_workspace(FOLDED, AllocationSettings(), StatisticalSettings(), 0.99,
                                               samples=20_000, calibration_samples=10_000)
    assert result.added, "the stretched poses of the joint ranges must be added to the folded survey pose"
    assert result.rounds == 2
    assert result.verdict in ("verified", "consistent")
    doc = result.to_dict()
    assert len(doc["poses"]) == 3
    assert doc["added_poses"]
    tolerances = result.allocation.tolerances
    for q in [*result.allocation.study.poses, *(p.q for p in result.workspace.poses)]:
        low, _high = _oracle_outside(tolerances, q)
        assert low <= 0.01
    # the survey-only allocation is cheaper and fails at a workspace pose, by the same oracle
    survey = allocate_for_yield(FOLDED, AllocationSettings(), StatisticalSettings(), 0.99, samples=20_000,
                                calibration_samples=10_000)
    assert survey.cost < result.allocation.cost
    lows = [_oracle_outside(survey.tolerances, q)[0] for q in result.added]
    assert max(lows) > 0.01


def test_refuses_bad_targets():
    from robotol.core.allocation.problem import AllocationError

    with pytest.raises(AllocationError, match="yield target"):
        allocate_for_yield(FOLDED, AllocationSettings(), StatisticalSettings(), 1.0)
