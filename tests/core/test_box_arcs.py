"""Each step of the arc-polygon box bound (core/workspace/box_arcs.py) against an independent oracle.

The oracles: the parameter Jacobian of core/serial/kinematics.py at real poses (the bound's
nodes come from chain_bounds' frames), point-in-polygon tests for the arcs' polygons, brute-force
enumeration of the tolerance box's corners, and dense sampling of boxes on random standard,
modified, prismatic and chain robots. Weakening any step (the apex radius, the barycentric
weights, the meet-in-the-middle cross term, the second-order remainder ρ₂) fails one of them.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from robotol.core.io.project import load_project
from robotol.core.serial.kinematics import parameter_jacobian
from robotol.core.workspace.bounds import corner_max_bound
from robotol.core.workspace.box_arcs import (
    NODE_ANGLES,
    ArcBoxBounder,
    arc_pieces,
    arc_vertices,
    barycentric_weights,
)
from tests.core.random_robots import random_robot
from tests.core.test_certify_terms import _chain_robot, _lever_robot, _prismatic_robot

NAMES = ("theta", "d", "a", "alpha", "q")


def _robots(rng, count, dof=3):
    out = []
    for k in range(count):
        convention = ("standard", "modified")[k % 2]
        robot = random_robot(rng, dof, convention, tolerance_names=NAMES, prismatic=True, beta=k % 3 == 0)
        if robot.tolerances():
            out.append(robot)
    return out + [_prismatic_robot(), _lever_robot(30.0), _chain_robot()]


def _merged_jacobian(bounder: ArcBoxBounder, q: np.ndarray) -> np.ndarray:
    """The merged columns from the kinematics module's parameter Jacobian (the oracle), (B, 3, G)."""
    b, mc = bounder.bounds, bounder.merged
    jac = parameter_jacobian(bounder.robot, q, list(b.parameters))
    out = np.zeros(jac.shape[:-1] + (len(mc.column),))
    for c, g in enumerate(mc.group):
        out[..., g] = jac[..., c]  # merged columns are equal: any member represents its group
    return out


def test_node_columns_are_the_parameter_jacobian():
    rng = np.random.default_rng(31)
    for robot in _robots(rng, 6):
        bounder = ArcBoxBounder(robot, list(range(robot.dof)))
        q = rng.uniform(-2, 2, (5, robot.dof))
        assert np.allclose(bounder.columns(q), _merged_jacobian(bounder, q), atol=1e-9)


def test_barycentric_weights_reproduce_affine_functions_and_the_jacobian_is_multi_affine():
    # The step the bound rests on: J δ at any real pose of a box is the barycentric combination
    # of its values at the 3^f node poses (joint by joint), i.e. J is affine in (cos q_j, sin q_j).
    rng = np.random.default_rng(32)
    points = rng.normal(size=(7, 2))
    weights = barycentric_weights(points)
    nodes = np.stack([np.cos(NODE_ANGLES), np.sin(NODE_ANGLES)], axis=1)
    assert np.allclose(weights.sum(axis=1), 1.0)
    assert np.allclose(weights @ nodes, points)
    for robot in _robots(rng, 6):
        revolute = [j for j in range(robot.dof) if robot.joints[j].joint_type == "revolute"][:3]
        bounder = ArcBoxBounder(robot, revolute)
        centre = rng.uniform(-2, 2, robot.dof)
        f = len(revolute)
        grid = np.repeat(centre[None], 3 ** f, axis=0)
        index = np.indices((3,) * f).reshape(f, -1)
        for a, j in enumerate(revolute):
            grid[:, j] += NODE_ANGLES[index[a]]
        node_cols = bounder.columns(grid).reshape((3,) * f + (3, -1))
        for _ in range(4):
            t = rng.uniform(-math.pi, math.pi, f)
            value = node_cols
            for a in range(f):
                w = barycentric_weights(np.array([[math.cos(t[a]), math.sin(t[a])]]))[0]
                value = np.tensordot(w, value, axes=([0], [0]))
            q = centre.copy()
            q[revolute] += t
            assert np.allclose(value, _merged_jacobian(bounder, q[None])[0], atol=1e-9)


@pytest.mark.parametrize("half_width", [0.01, 0.1, 0.2, 0.35, 0.8, 1.5, 2.5, math.pi])
def test_each_arc_lies_in_its_polygon_and_the_polygon_hugs_it(half_width):
    pieces = arc_pieces(half_width)
    assert half_width / pieces < 0.5 * math.pi
    vertices = arc_vertices(half_width, pieces)
    assert len(vertices) == pieces + 2
    # the polygon in angular order: one end, the apexes, the other end; closed by the chord
    angles = np.arctan2(vertices[:, 1], vertices[:, 0])
    ring = vertices[np.argsort(angles)] if half_width < math.pi else vertices[[0, *range(2, pieces + 2)]]
    t = np.linspace(-half_width, half_width, 2001)
    arc = np.stack([np.cos(t), np.sin(t)], axis=1)
    edges = np.roll(ring, -1, axis=0) - ring
    for point in arc:
        cross = edges[:, 0] * (point[1] - ring[:, 1]) - edges[:, 1] * (point[0] - ring[:, 0])
        assert np.all(cross >= -1e-12), "an arc point lies outside its polygon"
    # the apexes sit exactly where the tangents meet: no farther out than needed
    radius = np.linalg.norm(vertices, axis=1).max()
    assert radius == pytest.approx(1.0 / math.cos(half_width / pieces), rel=1e-12)


def test_meet_in_the_middle_corner_maximum_is_the_brute_force_one():
    rng = np.random.default_rng(33)
    for robot in _robots(rng, 6):
        bounder = ArcBoxBounder(robot, list(range(robot.dof)))
        mc = bounder.merged
        verts = rng.normal(size=(9, 3, len(mc.column)))
        corners = np.array(list(itertools.product((-1.0, 1.0), repeat=len(mc.column)))).T
        deltas = mc.centre[:, None] + mc.half[:, None] * corners
        brute = np.linalg.norm(verts @ deltas, axis=1).max()
        assert bounder._corners_max(verts)[0] == pytest.approx(brute, rel=1e-12)
        # a known lower value prunes vertices but never changes the maximum
        assert bounder._corners_max(verts, 0.5 * brute)[0] == pytest.approx(brute, rel=1e-12)


def _sampled_maximum(bounder, centre, half, rng, count=400):
    """The linear model's corner maximum at sampled poses of the box, incl. its corners (mm)."""
    dof = len(centre)
    q = centre + rng.uniform(-1, 1, (count, dof)) * half
    signs = np.array(list(itertools.product((-1, 1), repeat=dof)))
    q[:len(signs)] = centre + signs * half
    b = bounder.bounds
    jac = parameter_jacobian(bounder.robot, q, list(b.parameters))
    return corner_max_bound(jac, b.centre, b.half).max()


def test_arc_bound_holds_on_dense_samples_of_wide_and_narrow_boxes():
    rng = np.random.default_rng(34)
    for robot in _robots(rng, 8):
        lower = np.array([j.qrange[0] for j in robot.joints])
        upper = np.array([j.qrange[1] for j in robot.joints])
        revolute = np.array([j.joint_type == "revolute" for j in robot.joints])
        bounder = ArcBoxBounder(robot, list(range(robot.dof)))
        for span in (0.1, 0.6, 1.6):
            centre = rng.uniform(np.where(revolute, np.maximum(lower, -3), lower),
                                 np.where(revolute, np.minimum(upper, 3), upper))
            half = np.where(revolute, span, 40.0 * span) * rng.uniform(0.3, 1.0, robot.dof)
            res = bounder.evaluate(centre[None], half[None])
            sampled = _sampled_maximum(bounder, centre, half, rng)
            assert sampled <= res.upper[0] - bounder.bounds.rho2 + 1e-12
            assert res.linear[0] <= sampled * (1 + 1e-9) + 1e-12 or res.linear[0] <= res.upper[0]


def test_arc_bound_is_tight_on_robot_a_and_its_excess_shrinks_quadratically():
    # One free joint, sampled densely: the sampled maximum is then exact to 1e-7 mm, and halving
    # the box must cut the bound's excess by about 4 (a first-order bound would only halve it).
    robot = load_project("sample:robot-a").main.robot
    bounder = ArcBoxBounder(robot, [2])
    rho2 = bounder.bounds.rho2
    b = bounder.bounds
    q0 = np.array([0.0, -0.3, 0.4, 1.0, -0.8, 0.0])
    scan = np.repeat(q0[None], 721, axis=0)
    scan[:, 2] = np.linspace(-math.pi, math.pi, 721)
    values = corner_max_bound(parameter_jacobian(robot, scan, list(b.parameters)), b.centre, b.half)
    q0[2] = scan[np.argmax(values), 2]  # the box is centred on a maximum: the excess is the relaxation's
    excess = []
    for width in (0.2, 0.1):  # one arc piece each: the apex lies 1/cos(w) − 1 out
        half = np.zeros(6)
        half[2] = width
        res = bounder.evaluate(q0[None], half[None])
        t = np.linspace(-width, width, 4001)
        q = np.repeat(q0[None], len(t), axis=0)
        q[:, 2] += t
        sampled = corner_max_bound(parameter_jacobian(robot, q, list(b.parameters)), b.centre, b.half).max()
        excess.append(res.upper[0] - rho2 - sampled)
        assert 0.0 <= excess[-1] < 0.02 * sampled
    assert excess[1] < excess[0] / 3.0


def test_a_box_of_zero_width_is_bounded_by_its_linear_worst_case_plus_rho2():
    robot = load_project("sample:robot-a").main.robot
    bounder = ArcBoxBounder(robot, [1, 2, 3, 4])
    q = np.array([[0.1, -0.3, 0.4, 1.0, -0.8, 0.0]])
    res = bounder.evaluate(q, np.zeros_like(q))
    b = bounder.bounds
    linear = corner_max_bound(parameter_jacobian(robot, q, list(b.parameters)), b.centre, b.half)[0]
    assert res.linear[0] == pytest.approx(linear, rel=1e-12)
    assert res.upper[0] == pytest.approx(linear + b.rho2, rel=1e-9)
    assert res.upper[0] >= linear + b.rho2


def test_a_threshold_only_loosens_boxes_that_cannot_settle():
    robot = load_project("sample:robot-a").main.robot
    bounder = ArcBoxBounder(robot, [1, 2, 3, 4])
    rng = np.random.default_rng(35)
    centre = rng.uniform(-2, 2, (12, 6))
    half = np.zeros_like(centre)
    half[:, 1:5] = rng.uniform(0.05, 0.5, (12, 4))
    full = bounder.evaluate(centre, half)
    cut = bounder.evaluate(centre, half, threshold=0.8)
    assert np.all(cut.upper >= full.upper * (1 - 1e-12))
    settles = full.upper <= 0.8
    assert 0 < np.count_nonzero(settles) < len(settles)
    assert np.array_equal(cut.upper <= 0.8, settles)  # the same boxes settle, bounded by 0.8
    assert np.all(cut.upper[~settles] > 0.8)


def test_beyond_the_corner_limit_the_rest_is_bounded_by_the_triangle_inequality(monkeypatch):
    import robotol.core.workspace.box_arcs as box_arcs

    robot = load_project("sample:robot-a").main.robot
    full = ArcBoxBounder(robot, [1, 2, 3, 4])
    monkeypatch.setattr(box_arcs, "MAX_CORNER_PARAMETERS", 7)
    part = ArcBoxBounder(robot, [1, 2, 3, 4])
    assert len(part.enumerated) == 7
    assert len(part.rest) == len(full.merged.column) - 7
    rng = np.random.default_rng(36)
    verts = rng.normal(size=(6, 3, len(full.merged.column)))
    exact = full._corners_max(verts)[0]
    mc = full.merged
    corners = np.array(list(itertools.product((-1.0, 1.0), repeat=len(mc.column)))).T
    brute = np.linalg.norm(verts @ (mc.half[:, None] * corners), axis=1).max()
    assert exact == pytest.approx(brute, rel=1e-12)
    relaxed = part._corners_max(verts)[0]
    slack = (np.linalg.norm(verts[:, :, part.rest], axis=1) @ mc.half[part.rest]).max()
    assert exact <= relaxed <= exact + 2 * slack
    # and the certificate's boxes stay sound with the relaxed corners
    centre = np.array([[0.1, -0.3, 0.4, 1.0, -0.8, 0.0]])
    half = np.zeros_like(centre)
    half[0, 1:5] = 0.3
    assert part.evaluate(centre, half).upper[0] >= full.evaluate(centre, half).upper[0] * (1 - 1e-12)
    assert _sampled_maximum(full, centre[0], half[0], rng) <= part.evaluate(centre, half).upper[0]


def test_the_rest_beyond_the_corner_limit_is_bounded_to_second_order(monkeypatch):
    """The rest's bound lies between the exact corner maximum and the triangle inequality, and
    its excess shrinks with the square of the rest's size (the triangle's only linearly)."""
    import robotol.core.workspace.box_arcs as box_arcs

    robot = load_project("sample:robot-a").main.robot
    full = ArcBoxBounder(robot, [1, 2, 3, 4])
    monkeypatch.setattr(box_arcs, "MAX_CORNER_PARAMETERS", 7)
    part = ArcBoxBounder(robot, [1, 2, 3, 4])
    mc = full.merged
    corners = np.array(list(itertools.product((-1.0, 1.0), repeat=len(mc.column)))).T
    rng = np.random.default_rng(37)
    base = rng.normal(size=(6, 3, len(mc.column)))
    excess, triangle_excess = [], []
    for size in (0.1, 0.01):
        verts = base.copy()
        verts[:, :, part.rest] *= size
        brute = np.linalg.norm(verts @ (mc.centre[:, None] + mc.half[:, None] * corners), axis=1).max()
        relaxed = part._corners_max(verts)[0]
        w = verts @ part.deltas
        triangle = (np.linalg.norm(w, axis=1).max(axis=1)
                    + np.linalg.norm(verts[:, :, part.rest], axis=1) @ mc.half[part.rest]).max()
        assert brute * (1 - 1e-12) <= relaxed <= triangle * (1 + 1e-12)
        excess.append(relaxed - brute)
        triangle_excess.append(triangle - brute)
    assert excess[1] < 0.03 * excess[0]                     # about (0.01 / 0.1)² = 0.01
    assert triangle_excess[1] > 0.05 * triangle_excess[0]   # about 0.1
    # the linear model's corner maximum at real poses: the same bound, above the brute force
    q = rng.uniform(-2, 2, size=(8, robot.dof))
    cols = full.columns(q)
    brute = np.linalg.norm(cols @ (mc.centre[:, None] + mc.half[:, None] * corners), axis=1).max(axis=1)
    relaxed = part.corner_maximum(q)
    assert np.all(relaxed >= brute * (1 - 1e-12))
    assert np.all(relaxed <= full.corner_maximum(q) * 1.05)


def test_the_screen_bound_of_a_box_that_cannot_settle_holds_on_dense_samples():
    """A threshold of 0 gives every box the vertex screen (the triangle bound at every vertex).
    With one toleranced parameter (robot A's δq2) the triangle inequality is exact, so the screen
    of a narrow box lies just above the sampled maximum: no smaller factor of it would hold."""
    base = load_project("sample:robot-a").main.robot
    robot = base.with_tolerances({"q2": base.tolerances()["q2"]}, clear=True)
    bounder = ArcBoxBounder(robot, [1, 2, 3, 4])
    rng = np.random.default_rng(38)
    for span in (0.01, 0.3):
        centre = rng.uniform(-2, 2, (4, 6))
        half = np.zeros_like(centre)
        half[:, 1:5] = span
        screened = bounder.evaluate(centre, half, threshold=0.0).upper
        assert np.all(screened >= bounder.evaluate(centre, half).upper * (1 - 1e-12))
        for b in range(len(centre)):
            sampled = _sampled_maximum(bounder, centre[b], half[b], rng)
            assert sampled <= screened[b]
            if span == 0.01:
                assert screened[b] <= 1.05 * sampled


def test_a_box_that_settles_under_a_threshold_keeps_a_sound_bound():
    """Below the threshold a vertex may be bounded by its perturbation from the box centre
    instead of its corners (module docstring, "Work saved"): the bound returned stays at or
    above the full bound, and a box whose full bound settles still settles."""
    from robotol.core.model import DHJoint, SerialRobot, Tolerance

    # A folded two-link arm with δq1 only: the error is δq1 times the distance from axis 1, and
    # near q2 = π a step of q2 moves the tip almost radially, so a vertex's error grows by nearly
    # all of its perturbation bound (no smaller factor of that bound would hold).
    folded = SerialRobot("folded", (DHJoint(a=500.0, tolerances={"q": Tolerance(-1e-3, 1e-3)}),
                                    DHJoint(a=500.0, qlim=(2.0, 3.1))))
    rng = np.random.default_rng(39)
    boxes = [(folded, [1], np.array([[0.0, q2]]), np.array([[0.0, w]]))
             for q2, w in ((2.9, 0.1), (2.7, 0.2), (2.5, 0.05))]
    robot = load_project("sample:robot-a").main.robot
    for _ in range(8):
        half = np.zeros((1, 6))
        half[0, 1:5] = rng.uniform(0.02, 0.3, 4)
        boxes.append((robot, [1, 2, 3, 4], rng.uniform(-2, 2, (1, 6)), half))
    skipped = 0
    for arm, free, centre, half in boxes:
        bounder = ArcBoxBounder(arm, free)
        full = bounder.evaluate(centre, half).upper[0]
        for factor in (1.0 + 1e-9, 1.003, 1.01, 1.05):
            cut = bounder.evaluate(centre, half, threshold=factor * full).upper[0]
            assert full * (1 - 1e-12) <= cut <= factor * full
            skipped += cut > full * (1 + 1e-12)
    assert skipped  # some vertices were bounded without their corners


def test_the_work_count_is_the_sum_over_boxes_and_grows_with_the_box():
    # The tightening's limit counts this work, so it must depend on the boxes only: a batch's
    # work is the sum of its boxes' (in any order), and a wider box (more arc pieces) costs more.
    robot = load_project("sample:robot-a").main.robot
    bounder = ArcBoxBounder(robot, [1, 2, 3, 4])
    rng = np.random.default_rng(40)
    centre = rng.uniform(-2, 2, (6, robot.dof))
    half = np.zeros((6, robot.dof))
    half[:, 1:5] = rng.uniform(0.05, 0.8, (6, 4))
    whole = bounder.evaluate(centre, half).work
    alone = [bounder.evaluate(centre[i:i + 1], half[i:i + 1]).work for i in range(6)]
    assert whole == sum(alone) > 0
    assert bounder.evaluate(centre[::-1], half[::-1]).work == whole
    narrow = bounder.evaluate(centre[:1], 0.1 * half[:1]).work
    assert narrow < bounder.evaluate(centre[:1], 3.0 * half[:1]).work
