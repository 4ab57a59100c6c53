"""Contributions ranked by their share of the worst case (issue 17 item 6), against brute force."""

from __future__ import annotations

import numpy as np
import pytest

from robotol.core.io.project import load_sample
from robotol.core.serial.contributions import contributions_over_poses, error_contributions, one_at_a_time
from robotol.core.serial.kinematics import tool_position


@pytest.fixture(scope="module")
def study():
    return load_sample("robot-a").main


def _brute_force(robot, q):
    """Each parameter alone at each limit, one forward-kinematics call per case."""
    q = np.asarray(q, dtype=float)
    p0 = tool_position(robot, q)
    out = []
    for pid, tol in robot.tolerances().items():
        out.append(max(float(np.linalg.norm(tool_position(robot, q, {pid: np.array(v)}) - p0))
                       for v in (tol.lower, tol.upper)))
    return np.array(out)


def test_one_at_a_time_matches_forward_kinematics_at_each_limit(study):
    robot = study.robot.with_tolerances({"d1": (-0.05, 0.3)})  # an asymmetric one too
    for q in study.poses[:3]:
        contributions = error_contributions(robot, q)
        np.testing.assert_allclose(contributions.one_at_a_time, _brute_force(robot, q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(one_at_a_time(robot, q, contributions.parameters),
                                   contributions.one_at_a_time, rtol=0, atol=0)


def test_shares_rank_and_sum_to_the_whole(study):
    contributions = error_contributions(study.robot, study.poses[0])
    shares = contributions.worst_case_shares()
    assert shares.sum() == pytest.approx(1.0)
    order = contributions.ranking()
    assert sorted(order.tolist()) == list(range(len(contributions.parameters)))
    ranked = contributions.one_at_a_time[order]
    assert np.all(np.diff(ranked) <= 0)
    # For tolerances this small, one at a time agrees with the linear term to first order.
    np.testing.assert_allclose(contributions.one_at_a_time, contributions.values, rtol=1e-3, atol=1e-6)


def test_over_all_poses_takes_each_parameters_largest(study):
    over = contributions_over_poses(study.robot, study.poses)
    per_pose = np.array([_brute_force(study.robot, q) for q in study.poses])
    np.testing.assert_allclose(over.one_at_a_time, per_pose.max(axis=0), rtol=0, atol=1e-12)
    assert over.parameters == tuple(study.robot.tolerances())
    empty = contributions_over_poses(study.robot, [])
    assert not empty.one_at_a_time.any()
