"""Serial paper §VI.II–§VI.III: the similarity transfer's worked numbers, from the paper's inputs.

Inputs: robot A (Tables 1–2, sample ``robot-a``), robot B (Table 3, sample ``robot-b``), robot D
(Table 8, sample ``robot-d``), the ten survey poses of Table 10. Every expected number below is
the paper's printed value (Tables 4–7, the Eq. 15/16 values before Table 5, the Eq. 17 values
before Fig. 10 and the Eq. 20/21 values at the end of §VI.III), never one computed by the code.

Widths and half-widths: the paper writes widths in its equations (robot A's "δd1 = 0.3" is
±0.15) and deviations in its tables; the code stores deviations, so a printed width w is compared
with ``upper - lower`` and a printed "±h" with ``(-h, +h)``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from robotol.core.io.project import load_sample
from robotol.core.model import RobotStudy, Tolerance
from robotol.core.serial.kinematics import tool_position
from robotol.core.similarity.transfer import round_up, transfer

#: Table 2 (deviations): q1–q3, q4–q6 in rad, links in mm.
TABLE_2 = {"q1": 0.000393, "q2": 0.000393, "q3": 0.000393, "q4": 0.000314, "q5": 0.000314,
           "q6": 0.000314, "d1": 0.150, "a1": 0.100, "a2": 0.150, "a3": 0.100, "d4": 0.100,
           "d6": 0.100}
LINKS = ("d1", "a1", "a2", "a3", "d4", "d6")
JOINTS = ("q1", "q2", "q3", "q4", "q5", "q6")


@pytest.fixture(scope="module")
def robot_a() -> RobotStudy:
    return load_sample("robot-a").main


@pytest.fixture(scope="module")
def robot_b() -> RobotStudy:
    return load_sample("robot-b").main


@pytest.fixture(scope="module")
def robot_d_result(robot_a):
    return transfer(robot_a, load_sample("robot-d").main)


def _symmetric(result, pid: str) -> float:
    tol = result.tolerances[pid]
    assert tol.lower == pytest.approx(-tol.upper, rel=1e-12), f"{pid} is not symmetric"
    return tol.upper


def test_inputs_are_table_2(robot_a):
    assert {p: t.upper for p, t in robot_a.robot.tolerances().items()} == TABLE_2
    assert all(t.lower == -t.upper for t in robot_a.robot.tolerances().values())


# ---- §VI.II.I: k = k_r = 2 (Problem 1), Table 4


def test_table_4_robot_b(robot_a, robot_b):
    result = transfer(robot_a, robot_b)
    assert result.problem == 1
    assert result.working.k == pytest.approx(2.0, rel=1e-15)
    assert result.working.kr == 2.0
    table_4 = {"d1": 0.075, "a1": 0.050, "a2": 0.075, "a3": 0.050, "d4": 0.050, "d6": 0.050}
    for pid, half in table_4.items():
        assert _symmetric(result, pid) == pytest.approx(half, abs=5e-7), pid
    # the equations before Table 4 are widths: 0.3 / 2 = 0.15 for d1, 0.2 / 2 = 0.1 for a1
    assert result.tolerances["d1"].width == pytest.approx(0.15, abs=1e-12)
    assert result.tolerances["a1"].width == pytest.approx(0.10, abs=1e-12)
    for pid in JOINTS:  # Problem 1 keeps the joint tolerances
        assert _symmetric(result, pid) == TABLE_2[pid]
    # §VI.II.I: every combination inside r_B = 0.5 mm (3^12 = 531,441 per pose)
    assert result.check.passed
    assert result.check.poses[0].combinations == 3 ** 12
    assert result.check.max_distance < 0.5


# ---- §VI.II.II case 1: r_B' = 0.3 mm (Problem 2, tighter), Table 5


def test_table_5_robot_b_prime_tighter(robot_a, robot_b):
    result = transfer(robot_a, replace(robot_b, radius=0.3))
    w = result.working
    assert result.problem == 2
    assert w.intermediate.name == "B"
    assert w.intermediate.radius == pytest.approx(0.5, rel=1e-15)   # r_B = r_A / k
    assert w.intermediate.check.passed
    # Eq. 15 widths 0.15/10·6 = 0.09 and 0.1/10·6 = 0.06, i.e. Table 5's ±0.045 and ±0.030
    widths = {"d1": 0.09, "a1": 0.06, "a2": 0.09, "a3": 0.06, "d4": 0.06, "d6": 0.06}
    for pid, width in widths.items():
        assert result.tolerances[pid].width == pytest.approx(width, abs=1e-12), pid
        assert _symmetric(result, pid) == pytest.approx(width / 2, abs=1e-12), pid
    assert result.check.passed   # the paper: all 531,441 combinations inside the sphere
    assert result.check.max_distance < 0.3


def test_table_5_m_reading_gives_the_same_tolerances(robot_a, robot_b):
    """The paper takes m = 0.05 (i1 = 10, i2 = 6); the code's default is the greatest common
    divisor 0.1 (i1 = 5, i2 = 3). Only i2/i1 = 0.6 enters Eqs. 15–16, so both agree."""
    target = replace(robot_b, radius=0.3)
    default = transfer(robot_a, target, levels=2)
    papers = transfer(robot_a, target, levels=2, m=0.05)
    assert (default.working.m, default.working.i1, default.working.i2) == (0.1, 5, 3)
    assert (papers.working.m, papers.working.i1, papers.working.i2) == (0.05, 10, 6)
    for pid in TABLE_2:
        assert default.tolerances[pid].upper == pytest.approx(papers.tolerances[pid].upper, rel=1e-15)


def test_table_5_joint_tolerances_follow_eq_16_as_deviations(robot_a, robot_b):
    """Which reading of the joint values the code follows, and why.

    Eq. 16 before Table 5 gives 0.000393/10·6 = 0.000236 and 0.000314/10·6 = 0.000188. Table 2
    states ±0.000393 and ±0.000314 (deviations: encoder steps 2π/16000, 2π/20000), so Eq. 16
    scales those deviations: the code gives ±0.000236 and ±0.000188. Table 5 prints ±0.000118 and
    ±0.000094 — it takes 0.000236 for a width and halves it, halving the joint tolerance a second
    time (the link values 0.09 → ±0.045 are halved once, correctly, because 0.15 was a width).
    The code does not reproduce Table 5's joint column; it follows Table 2 and Eq. 16, the same
    reading §VI.III uses (there 0.000786 = 2 × 0.000393 is a width).
    """
    result = transfer(robot_a, replace(robot_b, radius=0.3), levels=2)
    table_5_printed = {"q1": 0.000118, "q4": 0.000094}
    for pid, eq_16 in (("q1", 0.000236), ("q2", 0.000236), ("q3", 0.000236),
                       ("q4", 0.000188), ("q5", 0.000188), ("q6", 0.000188)):
        assert _symmetric(result, pid) == pytest.approx(eq_16, abs=5e-7), pid
    for pid, printed in table_5_printed.items():
        assert _symmetric(result, pid) == pytest.approx(2 * printed, abs=1e-6)  # the double halving
        assert _symmetric(result, pid) != pytest.approx(printed, abs=1e-5)
    assert result.working.joint_rule == "scaled"


# ---- §VI.II.II case 2: r_B' = 0.7 mm (Problem 2, looser), Tables 6–7


def test_tables_6_7_robot_b_prime_looser(robot_a, robot_b):
    result = transfer(robot_a, replace(robot_b, radius=0.7))
    w = result.working
    assert result.problem == 2
    assert (w.m, w.i1, w.i2) == (0.1, 5, 7)
    table_6 = {"d1": 0.105, "a1": 0.070, "a2": 0.105, "a3": 0.070, "d4": 0.070, "d6": 0.070}
    for pid, half in table_6.items():
        assert _symmetric(result, pid) == pytest.approx(half, abs=1e-12), pid
        # and the widths of the equations before Table 6: 0.15/5·7 = 0.21, 0.1/5·7 = 0.14
        assert result.tolerances[pid].width == pytest.approx(2 * half, abs=1e-12)
    table_7 = {"q1": 0.000393, "q2": 0.000393, "q3": 0.000393,
               "q4": 0.000314, "q5": 0.000314, "q6": 0.000314}
    for pid, half in table_7.items():  # joints kept (§VI.II.II case 2)
        assert _symmetric(result, pid) == half
    assert w.joint_rule == "kept"
    assert result.check.passed
    assert result.check.max_distance < 0.7


# ---- §VI.III: robot D, same structure, not similar (Problem 3)


def test_eq_17_robot_c_tolerances(robot_d_result):
    """The Eq. 17 values before Fig. 10: widths 0.224, 0.173, 0.244, 0.178, 0.136, 0.150 and
    the printed deviations ±0.112, ±0.087, ±0.122, ±0.089, ±0.068, ±0.075 (rounded to 1 μm)."""
    inter = robot_d_result.working.intermediate
    assert inter.name == "C"
    widths = {"d1": 0.224, "a1": 0.173, "a2": 0.244, "a3": 0.178, "d4": 0.136, "d6": 0.150}
    halves = {"d1": 0.112, "a1": 0.087, "a2": 0.122, "a3": 0.089, "d4": 0.068, "d6": 0.075}
    for pid in LINKS:
        lower, upper = inter.tolerances[pid].lower, inter.tolerances[pid].upper
        assert lower == pytest.approx(-upper, rel=1e-12)
        assert upper - lower == pytest.approx(widths[pid], abs=5e-4), pid
        assert upper == pytest.approx(halves[pid], abs=5e-4), pid
    for pid in JOINTS:  # C keeps A's joint tolerances
        assert inter.tolerances[pid] == Tolerance(-TABLE_2[pid], TABLE_2[pid])


def test_fig_10_corners_of_q5_q6(robot_d_result):
    """Fig. 10 lists q5 = 0.179686 / 0.180314 and q6 = 2.149686 / 2.150314 at survey pose 1
    (q5 = 0.18, q6 = 2.15): A's ±0.000314 kept on C, at 2 levels (2^12 = 4,096 corners)."""
    inter = robot_d_result.working.intermediate
    q5_lo, q5_hi = (0.18 + v for v in (inter.tolerances["q5"].lower, inter.tolerances["q5"].upper))
    q6_lo, q6_hi = (2.15 + v for v in (inter.tolerances["q6"].lower, inter.tolerances["q6"].upper))
    assert (round(q5_lo, 6), round(q5_hi, 6)) == (0.179686, 0.180314)
    assert (round(q6_lo, 6), round(q6_hi, 6)) == (2.149686, 2.150314)
    assert inter.radius_search.levels == 2
    assert all(p.combinations == 4096 for p in inter.check.poses)


def test_r_c_found_below_0_7_and_rounded_to_0_7(robot_a, robot_d_result):
    """Table 10's max{dist} = r_C = 0.674742 mm, rounded to 0.7 mm; the transfer's corner check at
    Table 10's poses finds it at pose 9 (q = 0), which rounds up to 0.7 mm. The value is checked
    against brute force below and against Table 10 pose by pose in test_table_10.py."""
    search = robot_d_result.working.intermediate.radius_search
    found = search.found
    assert 0.6 < found < 0.7
    assert search.chosen == 0.7 == round_up(found, 0.1)
    assert int(np.argmax(search.per_pose)) == 8      # Table 10 row 9
    # Oracle independent of the meet-in-the-middle scan: brute-force batched FK over the
    # 4,096 corners of C at every pose of Table 10.
    c_tolerances = robot_d_result.working.intermediate.tolerances
    c_robot = load_sample("robot-d").main.robot.with_tolerances(c_tolerances, clear=True)
    ids = list(c_tolerances)
    bits = ((np.arange(1 << len(ids))[:, None] >> np.arange(len(ids))) & 1).astype(bool)
    deviations = {pid: np.where(bits[:, k], c_tolerances[pid].upper, c_tolerances[pid].lower)
                  for k, pid in enumerate(ids)}
    brute = []
    for q in robot_a.poses:
        qs = np.broadcast_to(np.array(q), (len(bits), 6))
        points = tool_position(c_robot, qs, deviations)
        brute.append(np.linalg.norm(points - tool_position(c_robot, np.array(q)), axis=-1).max())
    np.testing.assert_allclose(search.per_pose, brute, rtol=0, atol=1e-9)
    assert found == pytest.approx(max(brute), abs=1e-9)


def test_eq_20_21_robot_d(robot_d_result):
    """End of §VI.III: m = 0.1, i1 = 7, i2 = 5; link widths 0.160, 0.124, 0.175, 0.127, 0.097,
    0.107; joint widths 0.000561 (from 0.000786 = 2 × 0.000393) and 0.000448 (from 0.000628).
    The paper rounds C's widths to 1 μm before scaling (0.244/7·5 printed as 0.175), hence 5e-4."""
    w = robot_d_result.working
    assert robot_d_result.problem == 3
    assert (w.m, w.i1, w.i2) == (0.1, 7, 5)
    widths = {"d1": 0.160, "a1": 0.124, "a2": 0.175, "a3": 0.127, "d4": 0.097, "d6": 0.107}
    for pid, width in widths.items():
        assert robot_d_result.tolerances[pid].width == pytest.approx(width, abs=5e-4), pid
        _symmetric(robot_d_result, pid)
    for pid in ("q1", "q2", "q3"):
        assert robot_d_result.tolerances[pid].width == pytest.approx(0.000561, abs=1e-6)
    for pid in ("q4", "q5", "q6"):
        assert robot_d_result.tolerances[pid].width == pytest.approx(0.000448, abs=1e-6)
    # §VI.III: 100 % of the combinations inside r_D = 0.5 mm, here at 3 levels (531,441 per pose)
    assert robot_d_result.check.passed
    assert robot_d_result.check.levels == 3
    assert robot_d_result.check.max_distance < 0.5
    assert robot_d_result.autofix is None


# ---- CLI: the family of §VI.II–§VI.III, -o, errors


# ---- the CLI replays §VI.III


