"""First allocation and auto-fix: oracles for the constraint, the optimum, the roundings and Eq. 7."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from robotol.core import Cancelled
from robotol.core.allocation.cost import cost_coefficients, reference_length, tolerance_cost
from robotol.core.allocation.first_allocation import (
    DEFAULT_ANGLE_BOUNDS,
    DEFAULT_LENGTH_BOUNDS,
    AllocationError,
    allocate,
    autofix,
    encoder_resolution,
    optimise_group,
    parameter_groups,
    surrogate_worst_case,
)
from robotol.core.allocation.iso286 import it_value_um
from robotol.core.allocation.problem import fit_factor as _fit_factor
from robotol.core.io.project import load_project, load_sample
from robotol.core.model import AllocationSettings, RobotStudy, Tolerance
from robotol.core.serial.check import check_study
from robotol.core.serial.kinematics import parameter_jacobian
from tests.core.random_robots import naive_tool_point, random_robot

ROBOT_A = load_project("sample:robot-a").main
TABLE2 = ROBOT_A.robot.tolerances()
ENCODERS = (16000, 20000, 2**17)


def fd_jacobian(robot, q, ids, step=1e-6):
    """Central finite differences of the naive FK (independent of robotol.core.serial.kinematics)."""
    cols = []
    for pid in ids:
        plus = naive_tool_point(robot, q, {pid: step})
        minus = naive_tool_point(robot, q, {pid: -step})
        cols.append((plus - minus) / (2 * step))
    return np.stack(cols, axis=-1)


def corner_max(jac, half):
    """max over the 2^n corners of ‖J δ‖ (brute force)."""
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=len(half))))
    return float(np.linalg.norm((signs * half) @ jac.T, axis=1).max())


@pytest.fixture(scope="module")
def robot_a_allocation():
    return allocate(ROBOT_A)


# ---- groups and the constraint


def test_groups_of_robot_a():
    links, joints = parameter_groups(ROBOT_A.robot)
    assert links == ("d1", "a1", "a2", "a3", "d4", "d6")
    assert joints == tuple(f"q{i}" for i in range(1, 7))
    with_alpha = ROBOT_A.robot.with_tolerances({"alpha2": Tolerance.symmetric(1e-4)})
    assert "alpha2" in parameter_groups(with_alpha)[0]


@pytest.mark.parametrize("seed", range(4))
def test_surrogate_bounds_the_linear_corner_maximum_and_the_exact_check(seed):
    rng = np.random.default_rng(seed)
    robot = random_robot(rng, 4, prismatic=False, tolerance_names=())
    ids = ["d1", "a2", "q1", "q3", "a4", "q4"]
    q = rng.uniform(-1, 1, 4)
    jac = fd_jacobian(robot, q, ids)
    np.testing.assert_allclose(parameter_jacobian(robot, q, ids), jac, atol=1e-5)
    half = np.array([0.01, 0.02, 1e-5, 2e-5, 0.015, 1e-5])
    surrogate = float(surrogate_worst_case(jac[None], half)[0])
    linear = corner_max(jac, half)
    triangle = float(np.linalg.norm(jac, axis=0) @ half)
    assert linear <= surrogate * (1 + 1e-12)
    assert surrogate <= triangle * (1 + 1e-12)
    assert surrogate <= math.sqrt(3) * linear
    # the exact corner check of the same box agrees with the linear corner max to first order
    toleranced = robot.with_tolerances(
        {pid: Tolerance.symmetric(h) for pid, h in zip(ids, half, strict=True)}, clear=True)
    exact = check_study(RobotStudy(toleranced, 1.0, (tuple(q),)), levels=2).max_distance
    assert exact == pytest.approx(linear, rel=1e-3)


def test_robot_a_group_constraint_values_against_brute_force(robot_a_allocation):
    group = robot_a_allocation.link_group
    ids = list(group.parameters)
    h = np.array([group.half_widths[p] for p in ids])
    jac = parameter_jacobian(ROBOT_A.robot, np.array(ROBOT_A.poses), ids)
    values = surrogate_worst_case(jac, h)
    linear = [corner_max(j, h) for j in jac]
    assert np.all(np.array(linear) <= values + 1e-12)
    assert float(values.max()) <= group.share * (1 + 1e-7)      # GRG's constraint holds
    # and the exact check of the group alone (3 levels) stays within the share
    assert group.max_distance <= group.share
    assert group.max_distance == pytest.approx(max(linear), rel=2e-3)


# ---- the optimum against closed forms and SLSQP


@pytest.mark.parametrize("method", ["grg", "slsqp"])
def test_single_pose_linear_constraint_matches_the_kkt_closed_form(method):
    # J has one non-zero row: the constraint is Σ w_i h_i <= s, the cost Σ b_i/(2 h_i).
    # KKT: b_i/(2 h_i²) = λ w_i  →  h_i = s √(b_i/w_i) / Σ_j √(b_j w_j).
    w = np.array([1.0, 0.5, 300.0, 120.0])
    b = np.array([7.0, 4.0, 0.02, 0.05])
    jac = np.zeros((1, 3, 4))
    jac[0, 1] = w
    share = 0.5
    opt = optimise_group(jac, b, [(1e-7, 10.0)] * 4, share, method=method)
    expected = share * np.sqrt(b / w) / np.sum(np.sqrt(b * w))
    np.testing.assert_allclose(opt.half_widths, expected, rtol=1e-6)
    assert opt.cost == pytest.approx(np.sum(b / (2 * expected)), rel=1e-9)


def test_orthogonal_axes_and_an_active_bound_closed_form():
    # Each parameter on its own axis: ‖(w1 h1, w2 h2, w3 h3)‖ <= s.
    # KKT: b_i/(2h_i²) = λ w_i² h_i / s  →  h_i = t (b_i/w_i²)^(1/3), t from the norm.
    w = np.array([2.0, 1.0, 50.0])
    b = np.array([1.0, 3.0, 0.5])
    jac = np.zeros((1, 3, 3))
    jac[0, [0, 1, 2], [0, 1, 2]] = w
    shape = (b / w**2) ** (1 / 3)
    t = 0.8 / np.linalg.norm(w * shape)
    opt = optimise_group(jac, b, [(1e-6, 5.0)] * 3, 0.8)
    np.testing.assert_allclose(opt.half_widths, t * shape, rtol=1e-6)
    # cap the second parameter below its free optimum: it sits on its bound and the
    # others share what is left, ‖(w1 h1, w3 h3)‖ <= sqrt(s² − (w2 cap)²)
    cap = 0.5 * t * shape[1]
    capped = optimise_group(jac, b, [(1e-6, 5.0), (1e-6, cap), (1e-6, 5.0)], 0.8)
    rest = math.sqrt(0.8**2 - (w[1] * cap) ** 2)
    t2 = rest / np.linalg.norm(w[[0, 2]] * shape[[0, 2]])
    np.testing.assert_allclose(capped.half_widths, [t2 * shape[0], cap, t2 * shape[2]], rtol=1e-6)


@pytest.mark.parametrize("group", ["link", "joint"])
def test_grg_and_slsqp_agree_on_robot_a(group):
    links, joints = parameter_groups(ROBOT_A.robot)
    ids = list(links if group == "link" else joints)
    settings = AllocationSettings()
    jac = parameter_jacobian(ROBOT_A.robot, np.array(ROBOT_A.poses), ids)
    b = cost_coefficients(ROBOT_A.robot, ids, settings)
    bounds = [DEFAULT_LENGTH_BOUNDS if group == "link" else DEFAULT_ANGLE_BOUNDS] * len(ids)
    grg = optimise_group(jac, b, bounds, 0.5, method="grg")
    slsqp = optimise_group(jac, b, bounds, 0.5, method="slsqp")
    assert grg.result.success
    assert slsqp.result.success
    np.testing.assert_allclose(grg.half_widths, slsqp.half_widths, rtol=1e-5)
    assert grg.cost == pytest.approx(slsqp.cost, rel=1e-8)
    assert grg.constraint.max() == pytest.approx(0.5, rel=1e-7)
    # no cheaper feasible point nearby: random feasible perturbations cost more
    rng = np.random.default_rng(1)
    for _ in range(20):
        trial = grg.half_widths * np.exp(rng.normal(0, 0.05, len(ids)))
        trial = np.clip(trial, [b_[0] for b_ in bounds], [b_[1] for b_ in bounds])
        trial *= min(1.0, 0.5 / surrogate_worst_case(jac, trial).max())
        assert np.sum(b / (2 * trial)) >= grg.cost * (1 - 1e-9)


def test_infeasible_bounds_are_refused_with_the_pose():
    jac = np.zeros((2, 3, 1))
    jac[1, 0, 0] = 1.0
    with pytest.raises(AllocationError, match="survey pose 2"):
        optimise_group(jac, np.ones(1), [(0.6, 1.0)], 0.5)
    settings = AllocationSettings(bounds={"d1": (0.6, 1.0)})
    with pytest.raises(AllocationError, match="link group"):
        allocate(ROBOT_A, settings)


# ---- the allocation of robot A


def test_robot_a_allocation_groups_fit_their_shares(robot_a_allocation):
    result = robot_a_allocation
    assert result.link.success
    assert result.joint.success
    for group in (result.link_group, result.joint_group):
        assert group.share == pytest.approx(0.5)
        assert group.max_distance <= group.share
        assert set(group.check.parameters) == set(group.parameters)   # the group alone
    assert set(result.tolerances) == set(TABLE2)
    # q6 moves nothing (the tool lies on axis 6): it gets its loosest bound
    assert result.tolerances["q6"].half_width == pytest.approx(DEFAULT_ANGLE_BOUNDS[1])
    assert result.check.combinations == 3**12 * 10
    assert result.cost == pytest.approx(tolerance_cost(result.robot, AllocationSettings()))
    doc = result.to_dict()
    json.dumps(doc, allow_nan=False)
    assert doc["tolerances"]["d1"] == [result.tolerances["d1"].lower, result.tolerances["d1"].upper]
    assert doc["check"]["poses"][0]["combinations"] == 3**12


def test_encoder_rounding_is_on_the_grid_and_locally_the_loosest():
    settings = AllocationSettings(encoder_counts=ENCODERS)
    result = allocate(ROBOT_A, settings)
    group = result.joint_group
    resolutions = sorted(encoder_resolution(n) for n in ENCODERS)
    for pid, h in group.half_widths.items():
        assert any(h == pytest.approx(r, rel=1e-15) for r in resolutions), pid
    assert group.max_distance <= group.share
    # each joint one resolution looser (where there is one) breaks the share: exact check oracle
    for pid, h in group.half_widths.items():
        looser = [r for r in resolutions if r > h * 1.001]
        if not looser:
            continue
        trial = dict(group.half_widths, **{pid: min(looser)})
        robot = ROBOT_A.robot.with_tolerances(
            {p: Tolerance.symmetric(v) for p, v in trial.items()}, clear=True)
        assert check_study(ROBOT_A.with_robot(robot)).max_distance > group.share, pid


def test_iso_and_grid_rounding_go_toward_tighter():
    iso = allocate(ROBOT_A, AllocationSettings(iso_grades=True)).link_group
    for pid, h in iso.half_widths.items():
        grade = int(iso.rounding[pid][2:])
        assert h == pytest.approx(0.5e-3 * it_value_um(grade, ROBOT_A.robot.nominal(pid)))
        assert h <= iso.optimum.half_widths[iso.parameters.index(pid)] * iso.factor + 1e-15
    assert iso.max_distance <= iso.share
    grid = allocate(ROBOT_A, AllocationSettings(link_grid=0.01)).link_group
    for pid, h in grid.half_widths.items():
        assert round(h / 0.01) * 0.01 == pytest.approx(h, abs=1e-12)
        assert h <= grid.optimum.half_widths[grid.parameters.index(pid)] + 1e-12


def test_fit_factor_lands_just_below_the_target():
    # worst case with a part that does not scale: v(f) = 0.3 + 0.5 f^1.1; root of v = 1
    root = (0.7 / 0.5) ** (1 / 1.1)
    calls = []

    def evaluate(f):
        calls.append(f)
        value = 0.3 + 0.5 * f**1.1
        return value, value <= 1.0, f

    f, value, payload = _fit_factor(evaluate, 1.0, 1.0, 0.8, None, rel=0.005)
    assert value <= 1.0
    assert value >= 0.995
    assert payload == f
    assert f <= root
    assert len(calls) < 10

    def evaluate_half(f):
        value = 0.3 + 0.5 * f**1.1
        return value, value <= 0.5, f

    f2, value2, _ = _fit_factor(evaluate_half, 0.5, 0.0, 0.0, None, hi=1.0, value_hi=0.8, rel=0.002)
    assert 0.498 <= value2 <= 0.5


def test_fit_factor_takes_the_checks_verdict_not_the_rounded_distance():
    # A failing check whose largest distance rounds to exactly r (sqrt of r² + 1 ulp) must
    # never be taken as passing: every factor beyond the root reports r but fails.
    root = (0.7 / 0.5) ** (1 / 1.1)

    def evaluate(f):
        value = 0.3 + 0.5 * f**1.1
        return min(value, 1.0), value <= 1.0, f

    f, value, payload = _fit_factor(evaluate, 1.0, 1.0, 0.8, None, rel=1e-9, maxiter=60)
    assert payload == f
    assert f <= root
    assert value == pytest.approx(1.0, abs=1e-6)


def test_cost_model_by_hand():
    k = 0.34
    length = 335 + 75 + 270 + 90 + 295 + 80
    assert reference_length(ROBOT_A.robot) == length
    sizes = {"d1": 335, "a1": 75, "a2": 270, "a3": 90, "d4": 295, "d6": 80}
    expected = sum(sizes[p] ** k / (2 * TABLE2[p].upper) for p in sizes)
    expected += sum(length ** k / (length * 2 * TABLE2[f"q{i}"].upper) for i in range(1, 7))
    assert tolerance_cost(ROBOT_A.robot, AllocationSettings()) == pytest.approx(expected, rel=1e-12)
    weighted = AllocationSettings(weights={"d6": 3.0})
    extra = 2.0 * 80**k / (2 * 0.1)
    assert tolerance_cost(ROBOT_A.robot, weighted) == pytest.approx(expected + extra, rel=1e-12)


# ---- auto-fix


def _failing_study():
    robot = ROBOT_A.robot.with_tolerances({"d6": Tolerance(-0.3, 0.5), "a2": Tolerance.symmetric(0.2)})
    return ROBOT_A.with_robot(robot)


def test_autofix_narrows_by_eq7_steps_and_loosens_to_just_inside_r():
    study = _failing_study()
    settings = AllocationSettings(encoder_counts=(16000, 20000), divisions=10)
    result = autofix(study, settings)
    assert result.steps[0].action == "start"
    assert not result.steps[0].passed
    narrow = [s for s in result.steps if s.action == "narrow"]
    assert narrow
    assert narrow[-1].passed
    assert not any(s.passed for s in narrow[:-1])
    # Eq. 7: after j narrowings of d6, [lower + j w/m, upper − j w/m] with w = 0.8, m = 10
    j = sum("d6" in s.changed for s in narrow)
    last = narrow[-1].tolerances["d6"]
    assert last.lower == pytest.approx(-0.3 + j * 0.08)
    assert last.upper == pytest.approx(0.5 - j * 0.08)
    assert narrow[0].changed == ("d6",)    # the loosest first
    # joints stay on their encoder resolutions through everything
    for step in result.steps:
        assert step.tolerances["q1"] == TABLE2["q1"]
    assert result.passed
    assert 0.995 * study.radius <= result.check.max_distance <= study.radius
    # independent re-check of the final set
    again = check_study(study.with_robot(result.robot))
    assert again.passed
    assert again.max_distance == pytest.approx(result.check.max_distance)
    assert result.cost_before == pytest.approx(tolerance_cost(study.robot, settings))
    assert result.cost_after == pytest.approx(tolerance_cost(result.robot, settings))
    json.dumps(result.to_dict(), allow_nan=False)


def test_autofix_reports_failure_at_the_bounds():
    study = _failing_study()
    tight = {pid: (tol.half_width * 0.95, 1.0) for pid, tol in study.robot.tolerances().items()
             if not pid.startswith("q")}
    tight.update({f"q{i}": (1e-4, 0.01) for i in range(1, 7)})
    result = autofix(study, AllocationSettings(bounds=tight, encoder_counts=(16000, 20000)))
    assert not result.passed
    assert "tightest bounds" in result.message
    assert all(not s.passed for s in result.steps)


def test_autofix_narrows_joints_only_when_links_cannot():
    robot = ROBOT_A.robot.with_tolerances({f"q{i}": Tolerance.symmetric(0.0012) for i in range(1, 4)})
    study = ROBOT_A.with_robot(robot)
    bounds = {pid: (TABLE2[pid].half_width, 1.0) for pid in TABLE2 if not pid.startswith("q")}
    result = autofix(study, AllocationSettings(bounds=bounds, encoder_counts=(5000, 16000, 20000)),
                     loosen=False)
    changed = [pid for s in result.steps for pid in s.changed]
    assert changed
    assert all(pid.startswith("q") for pid in changed)
    assert result.passed
    for pid in ("q1", "q2", "q3"):
        h = result.tolerances[pid].half_width
        assert any(h == pytest.approx(encoder_resolution(n)) for n in (5000, 16000, 20000)) or \
            h == pytest.approx(0.0012)


def test_progress_runs_to_the_end_and_cancel_raises():
    seen = []
    allocate(ROBOT_A, progress=lambda d, t: seen.append((d, t)) or True)
    assert seen[-1] == (1000, 1000)
    assert all(0 <= d <= t for d, t in seen)
    for job in (lambda cb: allocate(ROBOT_A, progress=cb),
                lambda cb: autofix(_failing_study(), progress=cb)):
        calls = {"n": 0}

        def cancel_after_some(done, total, calls=calls):
            calls["n"] += 1
            return calls["n"] < 8

        with pytest.raises(Cancelled):
            job(cancel_after_some)
        assert calls["n"] == 8


# ---- CLI




def test_autofix_keeps_a_margin_of_r_when_asked():
    """Loosening stops just inside (1 - margin)·r; narrow-only (loosen=False) never loosens."""
    study = load_sample("robot-a").main  # Table 2 passes at 0.869 mm: room to loosen
    full = autofix(study, loosen=True)
    kept = autofix(study, loosen=True, margin=0.1)
    narrow_only = autofix(study, loosen=False)
    assert kept.passed
    assert kept.check.max_distance <= 0.9 * study.radius
    assert kept.check.max_distance < full.check.max_distance <= study.radius
    assert not any(s.action == "loosen" for s in narrow_only.steps)
    assert "kept 10 % of r in reserve" in kept.message
    with pytest.raises(AllocationError, match="between 0 and 0.5"):
        autofix(study, margin=0.7)
