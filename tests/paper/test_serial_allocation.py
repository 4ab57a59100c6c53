"""Serial paper §III.II (Eqs. 3–7, Fig. 2), §VI.I (Table 2) and §VI.IV (Table 11): allocation and auto-fix.

The paper's combined check of §VI.IV ran at one survey position with 91,800
points (its own resolution per variable); here every check is the exact 3^12 =
531,441-combination scan at each of the ten bundled survey poses (Table 10), so
the narrowing stops at a different place than the paper's Table 11, and the
Table 11 set itself does not quite pass at these poses.
"""

from __future__ import annotations

import numpy as np
import pytest

from robotol.core.allocation.cost import tolerance_cost
from robotol.core.allocation.first_allocation import allocate, autofix
from robotol.core.io.project import load_project
from robotol.core.model import AllocationSettings, Tolerance
from robotol.core.serial.check import check_study
from robotol.core.serial.kinematics import tool_position
from tests.core.random_robots import naive_tool_point

ROBOT_A = load_project("sample:robot-a").main
R = 1.0
#: §VI.IV: the link tolerances Excel's GRG gave (joints as Table 2).
EXCEL_GRG = {"d1": 0.167, "a1": 0.100, "a2": 0.160, "a3": 0.174, "d4": 0.100, "d6": 0.500}
#: Table 11: the link tolerances after the paper's calibration and auto-fix.
TABLE_11 = {"d1": 0.100, "a1": 0.100, "a2": 0.096, "a3": 0.104, "d4": 0.100, "d6": 0.382}
#: Table 2's joint tolerances are encoder resolutions 2π/16000 and 2π/20000.
TABLE_2_ENCODERS = AllocationSettings(encoder_counts=(16000, 20000))


def with_links(values):
    robot = ROBOT_A.robot.with_tolerances({p: Tolerance.symmetric(h) for p, h in values.items()})
    return ROBOT_A.with_robot(robot)


@pytest.fixture(scope="module")
def excel_fix():
    study = with_links(EXCEL_GRG)
    return {loosen: autofix(study, TABLE_2_ENCODERS, loosen=loosen) for loosen in (False, True)}


@pytest.mark.parametrize("settings", [
    AllocationSettings(),
    AllocationSettings(encoder_counts=(16000, 20000, 2**17)),
], ids=["free-joints", "encoders"])
def test_robot_a_allocate_then_autofix_is_all_inside_and_cheaper_than_table_2(settings):
    table2_cost = tolerance_cost(ROBOT_A.robot, settings)    # the sample's own set (Table 2)
    first = allocate(ROBOT_A, settings)
    fixed = autofix(ROBOT_A.with_robot(first.robot), settings)
    assert fixed.passed
    assert set(fixed.tolerances) == set(ROBOT_A.robot.tolerances())     # the same 12 parameters
    for pose in fixed.check.poses:
        assert pose.combinations == 3**12
        assert pose.outside == 0
    assert len(fixed.check.poses) == 10
    assert 0.995 * R <= fixed.check.max_distance <= R
    # measured: 182.2 (free joints) and 188.6 (encoders) against 230.3 for Table 2
    assert fixed.cost_after <= 0.85 * table2_cost
    if settings.encoder_counts:
        for i in range(1, 7):
            assert fixed.tolerances[f"q{i}"] == first.tolerances[f"q{i}"]   # encoders stay put


def test_excel_grg_set_fails_the_combined_check_like_the_paper():
    # §VI.IV: 510 of 91,800 points (0.56 %) outside at the paper's survey position
    check = check_study(with_links(EXCEL_GRG))
    assert not check.passed
    percents = [p.outside_percent for p in check.poses]
    assert all(p > 0 for p in percents)           # it fails at every one of the ten poses
    assert min(percents) < 0.56 < max(percents)   # measured 0.22 % … 1.24 %
    # the worst distance (1.260 mm when measured) against oracles outside the scan: the worst
    # combination's point by the textbook FK, and a brute force over every corner of that pose
    robot = with_links(EXCEL_GRG).robot
    worst = check.poses[check.worst_pose]
    point = naive_tool_point(robot, worst.q, worst.worst)
    assert np.linalg.norm(point - naive_tool_point(robot, worst.q)) == pytest.approx(
        check.max_distance, rel=1e-9)
    ids = list(robot.tolerances())
    bits = ((np.arange(1 << len(ids))[:, None] >> np.arange(len(ids))) & 1).astype(bool)
    corners = {p: np.where(bits[:, k], robot.tolerance(p).upper, robot.tolerance(p).lower)
               for k, p in enumerate(ids)}
    points = tool_position(robot, np.broadcast_to(worst.q, (len(bits), 6)), corners)
    corner_max = np.linalg.norm(points - tool_position(robot, np.array(worst.q)), axis=-1).max()
    assert corner_max <= check.max_distance + 1e-12
    assert corner_max == pytest.approx(check.max_distance, rel=1e-3)


def test_table_11_set_only_just_misses_at_these_poses():
    # The paper's final set, checked at ten poses instead of one: a near miss.
    check = check_study(with_links(TABLE_11))
    assert 1.0 < check.max_distance < 1.015
    assert max(p.outside_percent for p in check.poses) < 0.01
    assert sum(p.passed for p in check.poses) >= 5


def test_autofix_narrowing_steps_of_the_excel_grg_set(excel_fix):
    result = excel_fix[False]
    assert result.passed
    steps = result.steps
    assert steps[0].action == "start"
    assert not steps[0].passed
    # d6 (±0.5, the loosest by far) loses one division of 0.05 at each end per step, Eq. 7
    # with m = 20, six times on its own: 0.45, 0.40, …, 0.20, and still fails ...
    for j in range(1, 7):
        assert steps[j].changed == ("d6",)
        assert steps[j].tolerances["d6"].upper == pytest.approx(0.5 * (20 - 2 * j) / 20)
        assert not steps[j].passed
    # ... then d1, a2, a3 are within one division of it and are narrowed with it (9/10 of
    # their widths, d6 to 0.15): every combination inside.
    assert steps[7].changed == ("d1", "a2", "a3", "d6")
    assert steps[7].passed
    assert len(steps) == 8
    final = {p: result.tolerances[p].upper for p in EXCEL_GRG}
    assert final == pytest.approx({"d1": 0.1503, "a1": 0.1, "a2": 0.144, "a3": 0.1566,
                                   "d4": 0.1, "d6": 0.15}, abs=1e-12)
    # Against Table 11: a1, d4 agree; d1, a2, a3 stay ~0.05 looser; d6 ends 0.232 tighter.
    for pid in ("a1", "d4"):
        assert final[pid] == pytest.approx(TABLE_11[pid])
    for pid in ("d1", "a2", "a3"):
        assert 0.04 < final[pid] - TABLE_11[pid] < 0.06
    assert TABLE_11["d6"] - final["d6"] == pytest.approx(0.232, abs=1e-9)
    for i in range(1, 7):                        # joints: Table 2's encoder values, untouched
        assert result.tolerances[f"q{i}"] == ROBOT_A.robot.tolerance(f"q{i}")


def test_autofix_then_loosen_the_excel_grg_set(excel_fix):
    result = excel_fix[True]
    assert result.passed
    assert [s.action for s in result.steps[:8]] == ["start"] + ["narrow"] * 7
    loosen = result.steps[8:]
    assert loosen
    assert all(s.action == "loosen" for s in loosen)
    assert 0.995 * R <= result.check.max_distance <= R
    for pose in result.check.poses:
        assert pose.outside == 0
    # the loosened set: the narrowed one times one common factor (joints stay on Table 2)
    narrowed = excel_fix[False].tolerances
    factor = result.tolerances["d6"].upper / narrowed["d6"].upper
    assert factor > 1.0
    for pid in EXCEL_GRG:
        assert result.tolerances[pid].upper == pytest.approx(factor * narrowed[pid].upper, rel=1e-12)
    assert result.cost_after < excel_fix[False].cost_after
