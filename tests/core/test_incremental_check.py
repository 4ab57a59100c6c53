"""The incremental exact check (issue 27 item 1) against the full check_study, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robotol.core.model import RobotStudy, Tolerance
from robotol.core.serial.check import check_study
from robotol.core.serial.incremental_check import check_study_incremental
from tests.core.random_robots import random_robot


def _same(a, b):
    """Every field of two checks equal, the kept distances and angles too (bit for bit)."""
    assert a == b  # dataclass equality: every PoseCheck field but the kept arrays
    for pa, pb in zip(a.poses, b.poses, strict=True):
        for name in ("distances", "angles"):
            x, y = getattr(pa, name), getattr(pb, name)
            assert (x is None) == (y is None)
            if x is not None:
                assert np.array_equal(x, y)


def _study(rng, convention, max_angle):
    robot = random_robot(rng, int(rng.integers(3, 6)), convention, ("d", "a", "q", "alpha"))
    while len(robot.tolerances()) < 3:
        robot = random_robot(rng, int(rng.integers(3, 6)), convention, ("d", "a", "q", "alpha"))
    poses = tuple(tuple(float(v) for v in rng.uniform(-2, 2, robot.dof)) for _ in range(3))
    return RobotStudy(robot, 0.5, poses, max_angle=max_angle)


def _edit(rng, study):
    """One parameter changed: a tolerance widened, or a nominal value moved."""
    robot = study.robot
    pid = sorted(robot.tolerances())[int(rng.integers(len(robot.tolerances())))]
    if rng.random() < 0.5 or pid.startswith("q"):
        tol = robot.tolerances()[pid]
        wider = Tolerance(tol.lower * 1.5, tol.upper * 2.0)
        return study.with_robot(robot.with_tolerances({pid: wider})), pid
    name, index = robot._locate(pid)
    value = getattr(robot.joints[index], name) + float(rng.uniform(-5, 5))
    return study.with_robot(robot.with_nominal({pid: value})), pid


@pytest.mark.parametrize("seed", range(12))
def test_an_edit_rechecked_incrementally_equals_the_full_check(seed):
    rng = np.random.default_rng(seed)
    convention = ("standard", "modified")[seed % 2]
    study = _study(rng, convention, 0.01 if seed % 3 == 0 else None)
    keep = seed % 4 == 1
    first, cache = check_study_incremental(study, levels=3, keep_distances=keep)
    _same(first, check_study(study, levels=3, keep_distances=keep))
    assert cache.built == (len(study.poses), len(study.poses))
    for _ in range(3):
        edited, _pid = _edit(rng, study)
        again, cache = check_study_incremental(edited, levels=3, keep_distances=keep, cache=cache)
        _same(again, check_study(edited, levels=3, keep_distances=keep))
        study = edited


def test_an_edit_rebuilds_only_the_side_that_holds_the_parameter():
    rng = np.random.default_rng(7)
    study = _study(rng, "standard", None)
    _, cache = check_study_incremental(study)
    robot = study.robot
    first, last = sorted(robot.tolerances(), key=lambda p: int(p[-1]))[0], \
        sorted(robot.tolerances(), key=lambda p: int(p[-1]))[-1]
    n = len(study.poses)
    for pid, side in ((first, 0), (last, 1)):
        tol = robot.tolerances()[pid]
        # the same number of levels (so the same split), other values
        edited = study.with_robot(robot.with_tolerances({pid: Tolerance(tol.lower * 0.5, tol.upper * 0.5)}))
        result, after = check_study_incremental(edited, cache=cache)
        _same(result, check_study(edited))
        assert after.built[side] == n, (pid, after.built)
        assert after.built[1 - side] == 0, (pid, after.built)
    unchanged, after = check_study_incremental(study, cache=cache)
    assert after.built == (0, 0)
    _same(unchanged, check_study(study))


def test_a_pose_edit_and_a_new_pose_are_rebuilt():
    rng = np.random.default_rng(3)
    study = _study(rng, "modified", None)
    _, cache = check_study_incremental(study)
    poses = (*study.poses[:-1], tuple(v + 0.1 for v in study.poses[-1]), study.poses[0])
    moved = RobotStudy(study.robot, study.radius, poses)
    result, after = check_study_incremental(moved, cache=cache)
    _same(result, check_study(moved))
    assert sum(after.built) >= 1  # the moved pose at least
    assert math.isfinite(result.max_distance)


def test_a_check_makes_the_robots_motions_once_not_per_pose(monkeypatch):
    """The motions, their nominal values and levels are made once per check, then shared by every
    pose and side (they were made four times per pose: a seventh of a live check's time)."""
    import robotol.core.serial.check as check_module
    from robotol.core.io.project import load_project

    study = load_project("sample:robot-a").main
    calls = [0]
    real = check_module.chain_motions

    def counted(robot):
        calls[0] += 1
        return real(robot)

    monkeypatch.setattr(check_module, "chain_motions", counted)
    result, _cache = check_study_incremental(study, levels=2)
    assert len(result.poses) == len(study.poses) == 10
    assert calls[0] <= 2                       # the grid's and the check's, whatever the poses
