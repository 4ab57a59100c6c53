"""The workspace certificate (core/workspace/certificate.py), its chain bounds and the grid-to-box gap."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from scipy.optimize import minimize

from robotol.core.io.project import load_project
from robotol.core.model import DHJoint, SerialRobot, Tolerance
from robotol.core.progress import Cancelled
from robotol.core.serial.check import scan_pose
from robotol.core.serial.kinematics import parameter_jacobian, tool_position
from robotol.core.workspace.box_gap import grid_gap
from robotol.core.workspace.certificate import ArcBoxBounder, NothingToVerify, certify_workspace
from robotol.core.workspace.chain_bounds import chain_bounds, invariant_joints
from tests.core.random_robots import random_robot

ROBOT_A = load_project("sample:robot-a").main.robot
TABLE_11 = {"d1": 0.100, "a1": 0.100, "a2": 0.096, "a3": 0.104, "d4": 0.100, "d6": 0.382}
NAMES = ("theta", "d", "a", "alpha", "q")


def _small_robot(rng, dof, convention="standard", names=("d", "a", "q")):
    robot = random_robot(rng, dof, convention, tolerance_names=names, prismatic=False)
    if not robot.tolerances():
        robot = robot.with_tolerances({"q1": Tolerance(-0.001, 0.0005)})
    # shorter links keep the bounds' levers (and so the boxes needed) small
    return robot.with_nominal({f"{p}{i}": 0.3 * robot.nominal(f"{p}{i}")
                               for i in range(1, dof + 1) for p in ("d", "a")})


def _errors(robot, q, deviations):
    """Exact distances for poses (N, n) × deviations (K, P) -> (N, K)."""
    ids = list(robot.tolerances())
    n, k = len(q), len(deviations)
    qq = np.repeat(q, k, axis=0)
    dev = {pid: np.tile(deviations[:, c], n) for c, pid in enumerate(ids)}
    nominal = np.repeat(tool_position(robot, q), k, axis=0)
    return np.linalg.norm(tool_position(robot, qq, dev) - nominal, axis=1).reshape(n, k)


def _corners(robot):
    tols = list(robot.tolerances().values())
    return np.array(list(itertools.product(*[(t.lower, t.upper) for t in tols])))


# ---- chain bounds


def test_parameter_remainder_bounds_the_exact_error_minus_its_linearisation():
    rng = np.random.default_rng(2)
    for convention in ("standard", "modified"):
        for _ in range(6):
            robot = random_robot(rng, 3, convention, tolerance_names=NAMES)
            bounds = chain_bounds(robot)
            if not bounds.parameters:
                continue
            tols = robot.tolerances()
            ids = list(tols)
            q = rng.uniform(-3, 3, (20, 3))
            dev = np.array([[rng.uniform(tols[p].lower, tols[p].upper) for p in ids] for _ in range(20)])
            jac = parameter_jacobian(robot, q, ids)
            exact = tool_position(robot, q, dict(zip(ids, dev.T, strict=True))) - tool_position(robot, q)
            linear = np.einsum("nxp,np->nx", jac, dev)
            assert np.linalg.norm(exact - linear, axis=1).max() <= bounds.rho2


# ---- invariances


def _distances(robot, q):
    return scan_pose(robot, q, 1.0, levels=2, keep_distances=True).distances


def test_claimed_invariant_joints_never_change_any_combination_distance():
    rng = np.random.default_rng(3)
    claims = 0
    for convention in ("standard", "modified"):
        for _ in range(25):
            robot = random_robot(rng, 3, convention, tolerance_names=NAMES)
            if rng.random() < 0.3:   # a tool on the last axis, or at the last origin
                last = robot.joints[-1]
                robot = SerialRobot(robot.name, robot.joints[:-1] + (DHJoint(
                    d=last.d, a=0.0, alpha=0.0, tolerances={k: v for k, v in last.tolerances.items()
                                                             if k in ("d", "q", "theta")}),),
                    convention=convention, tool=(0.0, 0.0, float(rng.uniform(-50, 50))))
            if not robot.tolerances():
                continue
            q = rng.uniform(-2, 2, 3)
            for i in invariant_joints(robot):
                claims += 1
                moved = q.copy()
                moved[i] += 1.3 if robot.joints[i].joint_type == "revolute" else 40.0
                assert np.allclose(_distances(robot, q), _distances(robot, moved), atol=1e-9)
    assert claims > 10


def test_joint_one_is_invariant_with_standard_dh_a_base_and_tolerances_on_joint_one():
    base = ((0.0, -1.0, 0.0, 10.0), (1.0, 0.0, 0.0, 20.0), (0.0, 0.0, 1.0, 30.0), (0.0, 0.0, 0.0, 1.0))
    tol = {"theta": (-1e-3, 1e-3), "d": (-0.1, 0.2), "a": (-0.1, 0.1), "alpha": (-1e-3, 0.0),
           "q": (-5e-4, 5e-4)}
    joints = (DHJoint(d=300, a=100, alpha=math.pi / 2, tolerances=tol),
              DHJoint(a=250, tolerances={"q": (-1e-3, 1e-3)}), DHJoint(a=80, d=20))
    robot = SerialRobot("r", joints, tool=(10.0, 0.0, 5.0), base=base)
    assert 0 in invariant_joints(robot)
    q = np.array([0.3, -0.7, 1.1])
    for q1 in (-2.5, 1.0, 3.0):
        assert np.allclose(_distances(robot, q), _distances(robot, [q1, *q[1:]]), atol=1e-9)
    # modified D-H: a tolerance on a1 acts before the joint-1 rotation and breaks it
    modified = SerialRobot("m", joints, convention="modified", tool=(10.0, 0.0, 5.0))
    assert 0 not in invariant_joints(modified)
    assert not np.allclose(_distances(modified, q), _distances(modified, [2.0, *q[1:]]), atol=1e-6)


def test_robot_a_fixes_joint_one_and_the_tool_axis_joint_six():
    assert invariant_joints(ROBOT_A) == {0, 5}


# ---- box bounds


@pytest.mark.parametrize("corners", [True, False], ids=["corners", "triangle"])
def test_box_bound_is_never_below_the_sampled_error_in_the_box(corners, monkeypatch):
    import robotol.core.workspace.box_arcs as box_arcs

    if not corners:  # one column's corners, the triangle inequality for the others
        monkeypatch.setattr(box_arcs, "MAX_CORNER_PARAMETERS", 1)
    rng = np.random.default_rng(4)
    for _ in range(8):
        robot = random_robot(rng, 3, str(rng.choice(["standard", "modified"])), tolerance_names=NAMES)
        if not robot.tolerances():
            continue
        bounder = ArcBoxBounder(robot, [0, 1, 2])
        tols = list(robot.tolerances().values())
        centre = rng.uniform(-2, 2, (6, 3))
        half = rng.uniform(0, 0.4, (6, 3)) * (rng.random((6, 3)) < 0.8)
        result = bounder.evaluate(centre, half)
        corner_dev = _corners(robot)
        inner = np.array([[rng.uniform(t.lower, t.upper) for t in tols] for _ in range(20)])
        for c, w, ub in zip(centre, half, result.upper, strict=True):
            q = c + w * rng.uniform(-1, 1, (40, 3))
            q[:8] = c + w * np.array(list(itertools.product((-1, 1), repeat=3)))
            worst = max(_errors(robot, q, corner_dev).max(), _errors(robot, q, inner).max())
            assert worst <= ub
            # and the bound is not far off: a second-order excess over boxes this wide
            assert ub <= worst + 0.5 * np.abs(w).sum() * ub + 1e3 * bounder.bounds.rho2 + 1.0


# ---- the certificate


def _brute_max(robot, steps):
    lower = np.array([j.qrange[0] for j in robot.joints])
    upper = np.array([j.qrange[1] for j in robot.joints])
    axes = [np.linspace(lo, hi, steps) for lo, hi in zip(lower, upper, strict=True)]
    q = np.array(list(itertools.product(*axes)))
    return _errors(robot, q, _corners(robot)).max()


@pytest.mark.parametrize("seed", range(6))
def test_certificate_against_a_dense_brute_force(seed):
    rng = np.random.default_rng(10 + seed)
    dof = 2 + seed % 2
    robot = _small_robot(rng, dof, "standard" if seed % 3 else "modified")
    brute = _brute_max(robot, 61 if dof == 2 else 15)
    for radius in (1.05 * brute, 0.97 * brute):
        cert = certify_workspace(robot, radius, budget=3000, search_samples=500, refine=60)
        assert cert.verdict in ("certified", "fails", "undecided")
        # the worst pose is real: its distance recomputed by plain FK
        point = tool_position(robot, cert.worst.q, cert.worst.worst)
        assert np.linalg.norm(point - tool_position(robot, cert.worst.q)) == pytest.approx(
            cert.worst.max_distance, abs=1e-9)
        if cert.verdict == "fails":
            assert cert.worst.max_distance > radius
        else:
            assert cert.upper_bound >= brute - 1e-9
            assert cert.upper_bound >= cert.worst.max_distance
            assert cert.gap == pytest.approx(cert.upper_bound - cert.worst.max_distance)
        if cert.verdict == "certified":
            assert brute <= radius
            assert cert.upper_bound <= radius
        if radius < brute:      # a failing grid pose exists: certifying would be a false proof
            assert cert.verdict != "certified"


def test_robot_a_with_table_11_fails_at_the_known_worst_pose():
    robot = ROBOT_A.with_tolerances({p: Tolerance.symmetric(h) for p, h in TABLE_11.items()})
    cert = certify_workspace(robot, 1.0)
    assert cert.verdict == "fails"
    assert cert.worst.max_distance == pytest.approx(1.0986, abs=2e-4)
    assert cert.worst.combinations == 3**12
    assert cert.upper_bound is None


def test_robot_a_with_half_its_tolerances_is_certified():
    halved = {pid: tol.scaled(0.5) for pid, tol in ROBOT_A.tolerances().items()}
    cert = certify_workspace(ROBOT_A.with_tolerances(halved), 1.0, search_samples=2000)
    assert cert.verdict == "certified"
    assert cert.fixed_joints == (1, 6)
    assert 0.45 < cert.worst.max_distance <= cert.upper_bound <= 1.0
    doc = json.loads(json.dumps(cert.to_dict()))
    assert {"verdict", "upper_bound", "worst", "screened", "exceeding"} <= set(doc)
    assert set(doc["worst"]) >= {"q", "distance", "max_distance"}
    assert doc["worst"]["max_distance"] == cert.worst.max_distance
    assert doc["screened"] == doc["boxes"] == cert.boxes_examined > 0


def test_a_small_budget_leaves_the_verdict_undecided_with_a_proven_bound():
    cert = certify_workspace(ROBOT_A, 1.0, budget=3, search_samples=2000)
    assert cert.verdict == "undecided"
    assert cert.upper_bound > 1.0 > cert.worst.max_distance
    assert cert.gap == pytest.approx(cert.upper_bound - cert.worst.max_distance)
    assert cert.boxes_examined == 3
    assert cert.boxes_left > 0


def test_the_verdict_does_not_depend_on_the_clock(monkeypatch):
    import robotol.core.workspace.certificate as certificate

    robot = _small_robot(np.random.default_rng(7), 3)
    radius = 1.02 * _brute_max(robot, 9)
    first = certify_workspace(robot, radius, budget=400, search_samples=300)
    clock = iter(np.arange(0.0, 1e9, 1e4))   # a machine so loaded that every call is hours later
    monkeypatch.setattr(certificate.time, "monotonic", lambda: float(next(clock)))
    second = certify_workspace(robot, radius, budget=400, search_samples=300)
    assert (first.verdict, first.upper_bound, first.boxes_examined, first.worst.q) == \
        (second.verdict, second.upper_bound, second.boxes_examined, second.worst.q)
    stopped = certify_workspace(robot, radius, budget=400, search_samples=300, time_limit=5.0)
    if stopped.verdict != "certified" or stopped.boxes_examined > 1:
        assert stopped.verdict == "undecided"
        assert stopped.reason.startswith("stopped after 5 s")


def test_the_tightening_stops_at_its_work_limit_with_the_same_verdict_and_a_sound_bound(monkeypatch):
    import robotol.core.workspace.certificate as certificate

    robot = _small_robot(np.random.default_rng(7), 3)
    brute = _brute_max(robot, 9)
    radius = 1.5 * brute
    full = certify_workspace(robot, radius, budget=3000, search_samples=300)
    assert full.verdict == "certified"
    assert full.reason.endswith("the bound is within 2% of the worst pose found")
    assert full.upper_bound <= 1.02 * full.worst.max_distance
    monkeypatch.setattr(certificate, "TIGHTENING_WORK", 1)   # one batch after the verdict
    short = certify_workspace(robot, radius, budget=3000, search_samples=300)
    assert short.verdict == "certified"
    assert short.boxes_to_decide == full.boxes_to_decide
    assert short.boxes_to_decide < short.boxes_examined < full.boxes_examined
    assert brute - 1e-9 <= full.upper_bound < short.upper_bound <= radius
    assert "more than 2% above the worst pose found (the tightening stopped after" in short.reason
    assert short.reason.endswith("boxes, at its work limit)")


def test_nothing_to_verify_and_cancel():
    bare = ROBOT_A.with_tolerances({}, clear=True)
    with pytest.raises(NothingToVerify):
        certify_workspace(bare, 1.0)
    with pytest.raises(Cancelled):
        certify_workspace(ROBOT_A, 1.0, search_samples=0, progress=lambda done, total: done == 0)


# ---- grid-to-box gap


def test_grid_gap_brackets_the_continuous_maximum_found_by_an_optimiser():
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(10):
        robot = random_robot(rng, 3, str(rng.choice(["standard", "modified"])), tolerance_names=NAMES)
        tols = robot.tolerances()
        if not tols:
            continue
        ids = list(tols)
        q = rng.uniform(-2, 2, 3)
        gap = grid_gap(robot, q, 1.0, levels=3)
        p0 = tool_position(robot, q)

        def negative(x, ids=ids, robot=robot, q=q, p0=p0):
            return -float(np.linalg.norm(tool_position(robot, q, dict(zip(ids, x, strict=True))) - p0))

        box = [(tols[p].lower, tols[p].upper) for p in ids]
        worst_grid = np.array([scan_pose(robot, q, 1.0, levels=3).worst[p] for p in ids])
        starts = [worst_grid] + [np.array([rng.uniform(lo, hi) for lo, hi in box]) for _ in range(8)]
        best = max(-minimize(negative, x0, method="L-BFGS-B", bounds=box).fun for x0 in starts)
        assert gap.grid_max - 1e-12 <= best <= gap.box_upper_bound
        assert 0.0 <= gap.gap <= 2 * gap.remainder + 1e-12
        checked += 1
    assert checked >= 6


def test_grid_gap_of_robot_a_is_a_few_micrometres():
    gap = grid_gap(ROBOT_A, np.radians([0, 17.55, -112.81, 32.96, 74.19, 0]), 1.0)
    assert gap.linear_max is not None
    assert gap.grid_max <= gap.box_upper_bound <= gap.grid_max + 0.005
    assert json.loads(json.dumps(gap.to_dict()))["box_passed"] is True
