"""Tests for :mod:`transfer.similarity`: classification (Eqs. 8–9), m/i1/i2 (Eq. 13), scaling rules,
transfer checks, auto-fix path and families.

The paper's worked numbers (Tables 4–9) and the ``robotol transfer`` CLI are in
``tests/paper/test_serial_similarity.py``.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from fractions import Fraction

import numpy as np
import pytest

from robotol.core.io.project import load_sample
from robotol.core.model import DHJoint, RobotStudy, SerialRobot, Tolerance
from robotol.core.progress import Cancelled
from robotol.core.serial.check import check_study
from robotol.core.serial.kinematics import tool_position
from robotol.core.similarity.transfer import (
    StructureMismatch,
    accuracy_ratio,
    accuracy_scaled,
    classify,
    divisor_steps,
    round_up,
    size_scaled,
    structure_differences,
    transfer,
    transfer_family,
)
from robotol.core.similarity.working import AutofixRecord

TABLE_1 = {"d1": 335.0, "a1": 75.0, "a2": 270.0, "a3": 90.0, "d4": 295.0, "d6": 80.0}
TABLE_8 = {"d1": 250.0, "a1": 65.0, "a2": 220.0, "a3": 80.0, "d4": 200.0, "d6": 60.0}


@pytest.fixture(scope="module")
def robot_a() -> RobotStudy:
    return load_sample("robot-a").main


def _scaled_robot(robot: SerialRobot, factor: float, name: str) -> SerialRobot:
    values = {f"{p}{i}": getattr(j, p) * factor
              for i, j in enumerate(robot.joints, start=1) for p in ("d", "a")}
    return replace(robot.with_nominal(values), name=name).with_tolerances({}, clear=True)


# ---- classify


def test_classify_similar_robot_gives_one_ratio(robot_a):
    half = _scaled_robot(robot_a.robot, 0.5, "half")
    result = classify(robot_a.robot, half)
    assert result.similar
    assert result.k == pytest.approx(2.0, rel=1e-15)
    assert set(result.ratios) == set(TABLE_1)
    assert all(r == pytest.approx(2.0, rel=1e-15) for r in result.ratios.values())
    assert result.differences == ()


def test_classify_not_similar_lists_every_ratio(robot_a):
    robot_d = load_sample("robot-d").main.robot
    result = classify(robot_a.robot, robot_d)
    assert not result.similar
    for pid, value in TABLE_8.items():
        assert result.ratios[pid] == pytest.approx(TABLE_1[pid] / value, rel=1e-15)
    # k is the geometric mean of the six ratios (Eq. 8 gives one k only for similar robots)
    expected_k = math.prod(TABLE_1[p] / TABLE_8[p] for p in TABLE_1) ** (1 / 6)
    assert result.k == pytest.approx(expected_k, rel=1e-12)
    assert "a3" in result.differences[0]
    assert "d4" in result.differences[0]
    assert result.spread == pytest.approx((295 / 200) / (90 / 80) - 1, rel=1e-12)


@pytest.mark.parametrize(("relative_change", "similar"), [(4e-4, True), (2e-3, False)])
def test_classify_ratio_tolerance(robot_a, relative_change, similar):
    target = _scaled_robot(robot_a.robot, 0.5, "b").with_nominal({"a2": 135.0 * (1 + relative_change)})
    assert classify(robot_a.robot, target, rtol=1e-3).similar is similar


def test_accuracy_ratio_is_eq_9():
    assert accuracy_ratio(1.0, 0.5) == 2.0
    assert accuracy_ratio(0.5, 0.7) == pytest.approx(5 / 7)
    with pytest.raises(ValueError, match="radii must be > 0"):
        accuracy_ratio(1.0, 0.0)


def _with_joint(robot: SerialRobot, number: int, **changes: object) -> SerialRobot:
    joints = list(robot.joints)
    joints[number - 1] = replace(joints[number - 1], **changes)
    return replace(robot, joints=tuple(joints))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda r: replace(r, joints=r.joints[:5]), r"joint count 6 vs 5"),
        (lambda r: _with_joint(r, 3, alpha=0.0), r"joint 3: alpha -90° vs 0°"),
        (lambda r: _with_joint(r, 2, theta=math.pi / 2), r"joint 2: theta 0° vs 90°"),
        (lambda r: _with_joint(r, 4, joint_type="prismatic", qlim=(0.0, 100.0)),
         r"joint 4: type revolute vs prismatic"),
        (lambda r: replace(r, convention="modified"), r"convention standard vs modified"),
        (lambda r: r.with_nominal({"d2": 10.0}), r"joint 2: d 0 vs 10 mm \(zero in one robot only\)"),
        (lambda r: r.with_nominal({"a2": -135.0}), r"joint 2: a 270 vs -135 mm \(opposite signs\)"),
        (lambda r: replace(r, tool=(0.0, 0.0, 50.0)), r"tool z 0 vs 50 mm"),
    ],
)
def test_mismatched_structures_are_refused_saying_what_differs(robot_a, change, message):
    target = change(_scaled_robot(robot_a.robot, 0.5, "target"))
    with pytest.raises(StructureMismatch, match=message):
        classify(robot_a.robot, target)
    with pytest.raises(ValueError, match=message):  # StructureMismatch is a ValueError
        transfer(robot_a, RobotStudy(target, 0.5, robot_a.poses[:1] if target.dof == 6 else ()))


def test_every_structure_difference_is_listed(robot_a):
    target = _with_joint(_with_joint(robot_a.robot, 3, alpha=0.0), 5, alpha=0.0).with_nominal({"d2": 5.0})
    differences = structure_differences(robot_a.robot, target)
    assert differences == ["joint 2: d 0 vs 5 mm (zero in one robot only)",
                           "joint 3: alpha -90° vs 0°", "joint 5: alpha -90° vs 0°"]


def test_angles_equal_modulo_full_turn(robot_a):
    target = _with_joint(robot_a.robot, 3, alpha=-math.pi / 2 + 2 * math.pi)
    assert structure_differences(robot_a.robot, target) == []


# ---- m, i1, i2 (Eqs. 13, 18) and rounding of r_C


@pytest.mark.parametrize(("r1", "r2", "m", "i1", "i2"), [
    (0.5, 0.3, 0.1, 5, 3), (0.5, 0.7, 0.1, 5, 7), (0.7, 0.5, 0.1, 7, 5),
    (0.5, 0.25, 0.25, 2, 1), (1.0, 0.35, 0.05, 20, 7), (0.1 + 0.2, 0.5, 0.1, 3, 5),
])
def test_divisor_steps_greatest_common_divisor(r1, r2, m, i1, i2):
    steps = divisor_steps(r1, r2)
    assert (steps.m, steps.i1, steps.i2) == (pytest.approx(m, rel=1e-15), i1, i2)
    assert steps.factor == pytest.approx(r2 / r1, rel=1e-12)


def test_divisor_steps_brute_force_over_micrometre_radii():
    """Oracle: the largest μm step dividing both radii, found by trying every step."""
    rng = np.random.default_rng(7)
    for a_um, b_um in rng.integers(1, 2000, size=(25, 2)):
        best = max(s for s in range(1, min(a_um, b_um) + 1) if a_um % s == 0 and b_um % s == 0)
        steps = divisor_steps(a_um / 1000, b_um / 1000)
        assert steps.m == pytest.approx(best / 1000, rel=1e-12)
        assert (steps.i1, steps.i2) == (a_um // best, b_um // best)


def test_divisor_steps_with_given_m():
    assert (divisor_steps(0.5, 0.3, m=0.05).i1, divisor_steps(0.5, 0.3, m=0.05).i2) == (10, 6)
    with pytest.raises(ValueError, match="does not divide both radii"):
        divisor_steps(0.5, 0.3, m=0.2)


@pytest.mark.parametrize(("value", "step", "expected"), [
    (0.674754, 0.1, 0.7), (0.7, 0.1, 0.7), (0.7000001, 0.1, 0.8), (0.61, 0.05, 0.65),
    (0.0001, 0.1, 0.1),
])
def test_round_up(value, step, expected):
    assert round_up(value, step) == pytest.approx(expected, rel=1e-15)
    assert Fraction(round_up(value, step)) >= Fraction(value)   # never below the value
    assert round_up(value, step) - value < step                  # and less than a step above


# ---- scaling rules


def test_size_scaled_keeps_the_split_and_the_angles():
    robot = SerialRobot("r", (
        DHJoint(d=100.0, a=50.0, tolerances={"d": (-0.2, 0.1), "q": (-1e-3, 1e-3), "alpha": (0, 2e-3)}),
        DHJoint(a=80.0, joint_type="prismatic", qlim=(0.0, 200.0), tolerances={"q": (-0.04, 0.02)}),
    ))
    target = _scaled_robot(robot, 0.25, "small")
    tolerances, rows = size_scaled(robot, target, 4.0)
    assert tolerances["d1"] == Tolerance(-0.05, 0.025)             # length / k (Eq. 11)
    assert tolerances["q1"] == Tolerance(-1e-3, 1e-3)              # revolute joint: an angle, kept
    assert tolerances["alpha1"] == Tolerance(0.0, 2e-3)            # angle kept
    assert tolerances["q2"] == Tolerance(-0.01, 0.005)             # prismatic joint: a length
    assert [r.parameter for r in rows] == list(robot.tolerances())


def test_size_scaled_per_parameter_is_eq_17(robot_a):
    robot_d = load_sample("robot-d").main.robot
    ratios = classify(robot_a.robot, robot_d).ratios
    tolerances, _ = size_scaled(robot_a.robot, robot_d, 1.27, ratios)
    for pid, length in TABLE_8.items():
        assert tolerances[pid].upper / length == pytest.approx(
            robot_a.robot.tolerance(pid).upper / TABLE_1[pid], rel=1e-14)


@pytest.mark.parametrize(("factor", "loosen_joints", "joint_factor", "rule"), [
    (0.6, False, 0.6, "scaled"), (1.4, False, 1.0, "kept"), (1.4, True, 1.4, "scaled"),
])
def test_accuracy_scaled_joint_rule(factor, loosen_joints, joint_factor, rule):
    tolerances = {"a1": Tolerance(-0.1, 0.05), "q1": Tolerance(-4e-4, 4e-4), "theta2": Tolerance(-1e-3, 0)}
    out, rows, joint_rule = accuracy_scaled(tolerances, factor, loosen_joints=loosen_joints)
    assert out["a1"] == Tolerance(-0.1 * factor, 0.05 * factor)
    assert out["theta2"] == Tolerance(-1e-3 * factor, 0.0)         # geometry follows Eq. 15
    assert out["q1"].upper == pytest.approx(4e-4 * joint_factor, rel=1e-15)
    assert joint_rule == rule
    assert {r.parameter: r.factor for r in rows}["q1"] == joint_factor


# ---- transfer: the exact check as the verdict


def test_problem_1_error_scales_exactly_with_size(robot_a):
    """Oracle: geometric similarity — with lengths and length tolerances / k and angles kept, every
    combination's tool point is the sample's / k, so the maximum distance is exactly A's / k."""
    target = RobotStudy(_scaled_robot(robot_a.robot, 1 / 3, "third"), 1 / 3, robot_a.poses)
    result = transfer(robot_a, target, levels=2)
    sample_check = check_study(robot_a, levels=2)
    assert result.problem == 1
    for ours, theirs in zip(result.check.poses, sample_check.poses, strict=True):
        assert ours.max_distance == pytest.approx(theirs.max_distance / 3, rel=1e-9)


def test_transfer_with_asymmetric_tolerances_keeps_the_split(robot_a):
    sample = robot_a.with_robot(robot_a.robot.with_tolerances({"d1": (-0.2, 0.1), "a2": (-0.05, 0.15)}))
    target = RobotStudy(_scaled_robot(robot_a.robot, 0.5, "b"), 0.3, robot_a.poses[:3])
    result = transfer(sample, target, levels=2)
    assert result.problem == 2
    assert result.tolerances["d1"].lower == pytest.approx(-0.2 / 2 * 0.6, rel=1e-12)
    assert result.tolerances["d1"].upper == pytest.approx(0.1 / 2 * 0.6, rel=1e-12)
    assert result.tolerances["a2"].lower == pytest.approx(-0.05 / 2 * 0.6, rel=1e-12)


def test_target_tolerances_are_replaced_and_the_check_is_real(robot_a):
    robot_b = load_sample("robot-b").main
    stale = robot_b.with_robot(robot_b.robot.with_tolerances({"d2": (-5.0, 5.0), "q1": (-1.0, 1.0)}))
    result = transfer(robot_a, stale)
    assert "d2" not in result.tolerances
    assert result.tolerances["q1"] == Tolerance(-0.000393, 0.000393)
    # Independent oracle: brute-force batched FK over the 2^12 corners at one pose.
    q = np.array(stale.poses[5])
    tolerances = result.tolerances
    ids = list(tolerances)
    corners = ((np.arange(1 << len(ids))[:, None] >> np.arange(len(ids))) & 1).astype(bool)
    deviations = {pid: np.where(corners[:, k], tolerances[pid].upper, tolerances[pid].lower)
                  for k, pid in enumerate(ids)}
    points = tool_position(result.robot, np.broadcast_to(q, (len(corners), 6)), deviations)
    brute = np.linalg.norm(points - tool_position(result.robot, q), axis=-1).max()
    corner_check = check_study(result.study, levels=2)
    assert corner_check.poses[5].max_distance == pytest.approx(brute, abs=1e-9)
    assert result.check.poses[5].max_distance >= brute - 1e-12  # 3 levels include the corners


def test_failing_first_approximation_names_the_poses(robot_a):
    """A 'sample' whose tolerances were never proved (× 1.3) cannot hand on a passing set."""
    loose = {pid: t.scaled(1.3) for pid, t in robot_a.robot.tolerances().items()}
    sample = robot_a.with_robot(robot_a.robot.with_tolerances(loose))
    assert not check_study(sample).passed
    target = load_sample("robot-b").main
    result = transfer(sample, target, autofix=False)
    expected = [k for k, p in enumerate(check_study(result.study).poses, start=1) if not p.passed]
    assert expected
    assert list(result.working.failing_poses) == expected
    assert result.verdict == "FAIL"
    assert not result.passed
    assert result.working.autofix == AutofixRecord(needed=True, applied=False, message="auto-fix disabled")
    assert result.working.autofix.to_dict() == {"needed": True, "applied": False,
                                                "message": "auto-fix disabled"}
    assert result.working.first_approximation.check.failing_poses() == expected


def test_autofix_repairs_a_failing_transfer(robot_a):
    """Where the first approximation fails, first_allocation.autofix narrows it until it passes."""
    loose = {pid: t.scaled(1.3) for pid, t in robot_a.robot.tolerances().items()}
    sample = robot_a.with_robot(robot_a.robot.with_tolerances(loose))
    target = load_sample("robot-b").main
    result = transfer(sample, target)
    fix = result.working.autofix
    assert fix.needed
    assert fix.applied
    assert result.passed
    assert result.verdict == "pass after auto-fix"
    assert result.autofix is not None
    assert result.check.passed
    assert fix.changed, "auto-fix must say what it changed"
    first = result.working.first_approximation.tolerances
    for change in fix.changed:
        assert change.before == first.get(change.parameter)
        after = result.tolerances.get(change.parameter)
        assert change.after == after
    # the verdict is the exact check of the final set, re-run here
    assert check_study(result.study).passed


def test_transfer_refuses_an_unsolved_sample_and_falls_back_to_sample_poses(robot_a):
    robot_b = load_sample("robot-b").main
    with pytest.raises(ValueError, match="has no tolerances"):
        transfer(robot_b, robot_a)
    result = transfer(robot_a, RobotStudy(robot_b.robot, 0.5), levels=2)
    assert result.working.poses_from == "sample"
    assert result.study.poses == robot_a.poses


def test_transfer_progress_and_cancel(robot_a):
    seen: list[tuple[int, int]] = []
    target = load_sample("robot-d").main
    transfer(robot_a, target, levels=2, progress=lambda d, t: seen.append((d, t)) or True)
    assert seen[0] == (0, 1000)
    assert seen[-1] == (1000, 1000)
    assert all(b[0] >= a[0] for a, b in zip(seen, seen[1:], strict=False))
    with pytest.raises(Cancelled):
        transfer(robot_a, target, levels=2, progress=lambda d, t: d < 400)


def test_transfer_result_is_json(robot_a):
    result = transfer(robot_a, load_sample("robot-d").main, levels=2)
    doc = json.loads(json.dumps(result.to_dict(), allow_nan=False))
    assert doc["name"] == "robot-d"
    assert doc["working"]["intermediate"]["name"] == "C"
    assert set(doc["tolerances"]) == set(robot_a.robot.tolerances())


# ---- families


def test_transfer_family_summary(robot_a):
    family = load_sample("robot-family")
    result = transfer_family(robot_a, family.studies, levels=2)
    rows = [dict(r) for r in result.summary]
    assert [r["robot"] for r in rows] == ["robot-b", "robot-b-tight", "robot-b-loose", "robot-d"]
    assert [r["problem"] for r in rows] == [1, 2, 2, 3]
    assert [r["radius"] for r in rows] == [0.5, 0.3, 0.7, 0.5]
    for row, single in zip(rows, result.results, strict=True):
        assert row["max_distance"] == single.check.max_distance <= row["radius"]
        assert row["verdict"] == "pass"
        assert math.isfinite(row["cost"])
        assert row["cost"] > 0
    # cost of a tighter set is higher (a reciprocal cost model)
    assert rows[1]["cost"] > rows[0]["cost"] > rows[2]["cost"]
    assert json.dumps(result.to_dict(), allow_nan=False)


def test_transfer_family_refuses_a_mismatched_member_before_any_work(robot_a):
    puma = load_sample("puma560").main
    calls: list[int] = []
    with pytest.raises(StructureMismatch, match="'puma560'.*joint 1: a 75 vs 0 mm"):
        transfer_family(robot_a, [load_sample("robot-b").main, puma],
                        progress=lambda d, t: calls.append(d) or True)
    assert calls == []
