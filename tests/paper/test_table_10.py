"""Serial paper Table 10 (and Fig. 10): robot C's largest corner distance at each survey pose.

Robot C has robot D's nominal links (Table 9 = Table 8) and robot A's tolerances scaled by the
link ratios of Eq. 17, kept unrounded (the paper prints them rounded to 1 μm, ±0.112 …, but its
distances come from the unrounded widths: with the printed ones every pose is 3e-4 mm higher),
and robot A's joint tolerances ±0.000393 / ±0.000314 rad (Table 2). Each of the 2^12 = 4,096
corners is evaluated at the ten survey poses of Table 10 (Fig. 10 shows pose 1's).
"""

from __future__ import annotations

import numpy as np
import pytest

from robotol.core.io.project import load_sample
from robotol.core.model import RobotStudy
from robotol.core.serial.check import check_study
from robotol.core.serial.kinematics import tool_position

#: Table 10, Dist (max) in mm, poses 1–10.
TABLE_10 = (0.508852, 0.616425, 0.647996, 0.606309, 0.633535,
            0.631045, 0.663631, 0.656459, 0.674742, 0.569638)
#: Table 10's poses (q1..q6, rad), as printed.
TABLE_10_POSES = (
    (1.5700, 1.3400, 1.7500, 0.870, 0.18, 2.150), (0.1700, 0.3400, 0.7500, 0.370, 0.20, 0.150),
    (0.1700, 0.1400, 0.2500, 0.370, 0.20, 0.550), (0.34567, 0.1400, 0.6440, 0.370, 0.20, 0.550),
    (0.34567, 0.5434, 0.3440, 0.370, 0.64, 0.074), (0.34567, 0.65434, 0.3444, 1.370, 0.14, 1.074),
    (0.1567, 0.05434, 0.1434, 0.120, 0.14, 0.074), (0.1567, 0.15434, 0.14344, 0.320, 0.14, 0.074),
    (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), (0.0760, 0.0, 1.0000, 0.045, 0.76, 0.0),
)
#: Pose 5 differs by 0.0057 mm in every independent implementation we know of (the other nine
#: agree to 1.5e-5 mm): a probable misprint of that pose's q or of its distance.
MISPRINTED_POSE = 5
LINKS = ("d1", "a1", "a2", "a3", "d4", "d6")


@pytest.fixture(scope="module")
def robot_c():
    a, d = load_sample("robot-a").main.robot, load_sample("robot-d").main.robot
    widths = {p: a.tolerance(p).upper * d.nominal(p) / a.nominal(p) for p in LINKS}  # Eq. 17
    joints = {f"q{i}": 0.000393 if i <= 3 else 0.000314 for i in range(1, 7)}  # Table 2
    return d.with_tolerances({p: (-h, h) for p, h in {**widths, **joints}.items()}, clear=True)


def test_survey_poses_are_table_10s():
    assert load_sample("robot-a").main.poses == TABLE_10_POSES


def test_robot_c_max_distance_per_pose_is_table_10(robot_c):
    result = check_study(RobotStudy(robot_c, 0.7, TABLE_10_POSES), levels=2)
    found = np.array([p.max_distance for p in result.poses])
    assert [p.combinations for p in result.poses] == [4096] * 10  # Fig. 10: 4096 radii r_C
    for number, (ours, paper) in enumerate(zip(found, TABLE_10, strict=True), start=1):
        if number == MISPRINTED_POSE:
            assert ours - paper == pytest.approx(0.0057, abs=2e-4), number
        else:
            assert ours == pytest.approx(paper, abs=1.5e-5), number
    # Max(dist) = r_C = 0.674742 mm at pose 9, rounded up to 0.7 mm by the paper.
    assert int(np.argmax(found)) + 1 == 9
    assert found.max() == pytest.approx(0.674742, abs=1.5e-5)


def test_pose_5_by_brute_force(robot_c):
    """The pose that disagrees, through a second road: every corner through the full FK."""
    ids = list(robot_c.tolerances())
    bits = ((np.arange(1 << len(ids))[:, None] >> np.arange(len(ids))) & 1).astype(bool)
    tolerances = robot_c.tolerances()
    deviations = {pid: np.where(bits[:, k], tolerances[pid].upper, tolerances[pid].lower)
                  for k, pid in enumerate(ids)}
    q = np.array(TABLE_10_POSES[MISPRINTED_POSE - 1])
    points = tool_position(robot_c, np.broadcast_to(q, (len(bits), 6)), deviations)
    brute = np.linalg.norm(points - tool_position(robot_c, q), axis=-1).max()
    assert brute == pytest.approx(0.639249, abs=1e-6)
    assert brute - TABLE_10[MISPRINTED_POSE - 1] > 0.005
