"""A bound of the linearised tool point error over a box of poses by arc polygons (issue 24).

The certificate (:mod:`robotol.core.workspace.certificate`) needs, for a box of poses
``Q = q_c ± w`` (only the free joints vary), an upper bound of

    max_{q ∈ Q} max_{δ ∈ D} ‖e(q, δ)‖,   e(q, δ) = p(q, δ) − p(q, 0),

D the continuous tolerance box. This module's bound needs no derivative and no remainder
constant in the joints; its only relaxation shrinks quadratically with the box.

What it proves
--------------
1. ‖e(q, δ) − J(q) δ‖ ≤ ρ₂ for every pose and δ ∈ D (second order in the deviations,
   :func:`robotol.core.workspace.chain_bounds.chain_bounds`), J the parameter Jacobian (serial
   paper Eq. 2: a rotation column u_k × (p − o_k), a translation column u_k).
2. ‖J(q) δ‖ is convex in δ: its maximum over D is at a corner δ_s (merged columns,
   :func:`merged_columns`, leave the image of D unchanged).
3. **J(q) δ is multi-affine in (cos q_j, sin q_j).** Fix every joint but a revolute joint j.
   Everything after joint j's rotation is turned rigidly by R_j = R(q_j) about its axis, and a
   cross product commutes with a rotation (R a × R b = R (a × b)); so a column whose motion comes
   after joint j is R_j times a vector that does not depend on q_j, and a column at or before it
   is a constant vector crossed with (or plus) a point p = o + R_j x of the same kind. R_j's
   entries are 1, cos q_j and sin q_j, hence v(q) = A + B cos q_j + C sin q_j. A prismatic
   joint shifts p affinely and turns nothing: v is affine in q_j. A function on the torus with
   this property for every j lies in the span of products of {1, cos q_j, sin q_j}: it is the
   restriction of the unique polynomial V(x_1, …, x_f), x_j = (c_j, s_j) ∈ ℝ², that is affine
   in each x_j separately.
4. **V by barycentric interpolation.** For a revolute joint the three node angles
   q_c + a_n, a_n ∈ {0, 2π/3, −2π/3}, are the corners N_n of an equilateral triangle; a point x
   of the plane (in the box's local frame) has barycentric coordinates
   λ_n(x) = (1 + 2 x·N_n) / 3, and an affine function equals Σ_n λ_n(x) times its values at the
   nodes. So V at any point of ℝ^{2f} is a fixed linear combination of J δ at the 3^f node
   poses (real poses, computed by forward kinematics). For a prismatic joint the nodes are
   q_c and q_c ± w and only the two ends are used.
5. **Polygons around the arcs.** Over the box, x_j runs on the arc of angles [−w_j, w_j]. Split
   it into k pieces; the tangents at the k + 1 points −w_j + 2 i w_j / k meet at the k
   apexes at radius 1 / cos(w_j / k) (w_j / k < π/2) between them, so the arc lies in the
   convex hull P_j of its two ends and the k apexes (each piece lies in the triangle of its
   ends and its apex).
6. For fixed corner δ_s and fixed x_i (i ≠ j), ‖V(x) δ_s‖ is an affine map followed by a
   norm: convex in x_j. A function convex in each block separately attains its maximum over a
   product of polytopes at a product of vertices. Hence

       max_{q ∈ Q} ‖J(q) δ_s‖ ≤ max_{vertices x ∈ P_1 × … × P_f} ‖V(x) δ_s‖.

   The excess is at most (1/cos(w_j/k) − 1) × the part of the error that turns with joint j,
   summed over the joints: quadratic in w_j / k.

Hence the box's bound  U(Q) = max_s max_x ‖V(x) δ_s‖ + ρ₂ + E  (E the rounding bound below).

Many parameters
---------------
Beyond :data:`robotol.core.workspace.bounds.MAX_CORNER_PARAMETERS` merged columns only the
largest ones (by (|c_g| + h_g) Λ_g) get their corners; the rest R are bounded to second order.
With w = V_E δ_E + V c (the enumerated corner and every centre) and r = Σ_{g∈R} s_g h_g V_g,
‖w + r‖² = ‖w‖² + 2 w·r + ‖r‖² ≤ ‖w‖² + 2 Σ_{g∈R} h_g |w·V_g| + Σ_{g,g'∈R} h_g h_g' |V_g·V_g'|
for every sign s_R (each term bounded on its own; the linear term is the exact maximum over the
signs). Step 6 still applies: for one δ, ‖V(x) δ‖ is convex in x and peaks at a vertex, and at
every vertex this value bounds ‖V δ‖ for every δ with that enumerated corner. It never exceeds the
triangle inequality's ‖w‖ + Σ_R h_g ‖V_g‖, and its excess over the true maximum is of second
order in the rest's tolerances: Panda's 19 columns (16 enumerated) at one small box get the
bound of all 19 enumerated (0.4544 mm, 0.1 % above the exact check), where the triangle
inequality gave 0.4726 mm. The corner maximum at one
vertex uses the meet-in-the-middle split (the enumerated columns in two halves: 3 products per
corner, and 1 more per rest column, instead of 3 G).

Work saved
----------
The triangle bound max_x (‖V(x) c‖ + Σ_g h_g ‖V_g(x)‖) is a valid, cheaper bound of every box. A
vertex whose own triangle-type reach cannot exceed a value already reached (the centre's, then
the farthest-reaching vertices') is skipped: it cannot hold the maximum. When a threshold is
given and a box's centre already exceeds it (the box will be split), the triangle bound is
kept: valid, only looser. Below the threshold a vertex v also has the perturbation bound
M_c + Σ_g (|c_g| + h_g) ‖V_g(v) − J_g(q_c)‖ (M_c the centre's corner maximum, which the
vertex's ‖V(v) δ‖ exceeds by at most ‖(V(v) − J(q_c)) δ‖); a vertex whose cheaper bound lies
below the threshold is not enumerated and counts with that bound. A box that settles is
therefore bounded by the threshold or better, and only the vertices near it are enumerated. Once
one vertex exceeds the threshold the box is split whatever the others give, so they too keep
their cheaper bounds.

Floating point
--------------
Every computed vertex value is a sum of at most 3^f · 3 · G rounded products of the node
Jacobians (each computed by forward kinematics of at most 10² orthonormal 4 × 4 products:
relative error below 1e-12 of the column's magnitude bound Λ) with the barycentric weights and
the corner's deviations. Its error is therefore below :data:`ROUNDING_RELATIVE` × W × L with
W = max_x Π_j Σ_n |λ_n(x_j)| and L = Σ_g (|c_g| + h_g) Λ_g (pose-independent bounds of the
weights and of ‖J δ‖; Λ_g the lever bound of a rotation column, 1 for a translation), which
is added to every bound. A squared value (‖X_a‖² + ‖Y_b‖² + 2 X_a·Y_b and the rest's 1 + R
terms, each at most 4 (W L)², from sums of at most 3 G products) carries a rounding error below
(3 G + 4 + R) · 4 u (W L)² < :data:`SQUARE_RELATIVE` · (W L)² for G, R < 1,000 (u = 2⁻⁵³), added
under the root; the last addition and the root are covered by :data:`ROUND_UP`.

Units: mm and rad (prismatic joints mm).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robotol.core.model import SerialRobot
from robotol.core.serial.kinematics import chain_motions
from robotol.core.workspace.bounds import MAX_CORNER_PARAMETERS
from robotol.core.workspace.chain_bounds import (
    ChainBounds,
    chain_bounds,
    frames_before_motions,
    rotation_remainder,
)

Array = NDArray[np.float64]

#: The three node angles of a revolute joint, relative to the box centre (rad).
NODE_ANGLES = np.array([0.0, 2.0 * math.pi / 3.0, -2.0 * math.pi / 3.0])
#: Largest angle of one arc piece (rad): the apex then lies at most 1/cos(0.2) − 1 = 2 % out.
ARC_PIECE = 0.2
#: Most pieces per arc (a large box is split anyway; its bound only orders it).
MAX_PIECES = 5
#: Relative error of a computed node Jacobian's contribution against W × L (module docstring).
ROUNDING_RELATIVE = 1e-10
#: Relative error of a computed squared vertex value against (W × L)² (module docstring).
SQUARE_RELATIVE = 1e-12
#: (1 + 8u): the last correctly rounded operations of a bound.
ROUND_UP = 1.0 + 8.0 * 2.0 ** -53
#: Elements of one (boxes, vertices, 3, corners) block.
BLOCK_ELEMENTS = 1 << 20


@dataclass(frozen=True)
class MergedColumns:
    """Groups of Jacobian columns that are equal at every pose.

    ``group[c]`` is the group of column c; ``centre``/``half``/``magnitude`` are the groups'
    summed intervals (mm / rad); ``column[g]`` a representative column of group g.
    """

    group: tuple[int, ...]
    column: tuple[int, ...]
    centre: Array
    half: Array


def merged_columns(robot: SerialRobot, bounds: ChainBounds) -> MergedColumns:
    """Merge columns whose Jacobian columns coincide for every pose (nominal chain).

    Columns c1 < c2 (motions k1 ≤ k2) coincide when both motions are of one kind about/along
    one local axis and every motion strictly between them is

    * the identity at nominal (value 0, no joint variable): J is the *nominal* Jacobian, so its
      deviations do not enter; or
    * for translations: any translation (a translation does not turn the axis); or
    * for rotations: a translation along that same axis (u × (p − o − λu) = u × (p − o)).

    Then the axes are equal, and for rotations the origins differ by a multiple of the axis.
    """
    motions = chain_motions(robot)
    n = len(bounds.parameters)
    parent = list(range(n))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    def coincide(k1: int, k2: int) -> bool:
        m1, m2 = motions[k1], motions[k2]
        if k1 == k2:
            return True
        if m1.kind != m2.kind or m1.axis != m2.axis:
            return False
        for k in range(k1 + 1, k2):
            m = motions[k]
            identity = "q" not in m.params and m.nominal(robot) == 0.0
            if identity:
                continue
            if m.kind == "T" and (m1.kind == "T" or m.axis == m1.axis):
                continue
            return False
        return True

    order = sorted(range(n), key=lambda c: bounds.motion_of[c])
    for x, c1 in enumerate(order):
        for c2 in order[x + 1:]:
            if coincide(bounds.motion_of[c1], bounds.motion_of[c2]):
                parent[find(c2)] = find(c1)
    roots = sorted({find(c) for c in range(n)})
    index = {root: g for g, root in enumerate(roots)}
    group = tuple(index[find(c)] for c in range(n))
    centre = np.zeros(len(roots))
    half = np.zeros(len(roots))
    for c, g in enumerate(group):
        centre[g] += bounds.centre[c]
        half[g] += bounds.half[c]
    return MergedColumns(group=group, column=tuple(roots), centre=centre, half=half)


@dataclass(frozen=True)
class BoxBounds:
    """Bounds of a batch of boxes ``centre ± half_width``, mm.

    ``upper`` bounds the error over each box (every pose, every deviation in the continuous
    tolerance box); ``linear`` is the centre's linear worst case (max over corners of ‖J δ_s‖,
    a real value of the linear model); ``split`` the joint to bisect next.
    """

    upper: Array
    linear: Array
    split: NDArray[np.intp]
    """Joint indices (from 0), one per box."""
    work: int = 0
    """Values computed for the batch, a count of the work done (the same on every machine): the
    node columns, 1 per vertex screened, and per vertex whose corners are taken 3 (A + B)(1 + R)
    for the halves' sums and 1 + R per corner enumerated (A, B corners of the halves, R rest
    columns)."""


def arc_pieces(half_width: float) -> int:
    """Pieces k of a revolute joint's arc of half-width ``half_width`` (rad).

    w/k ≤ :data:`ARC_PIECE` where affordable, and always w/k < 0.45 π (the apex finite, not far out).
    """
    needed = math.floor(half_width / (0.45 * math.pi)) + 1
    wanted = max(1, math.ceil(half_width / ARC_PIECE))
    return int(max(needed, min(wanted, MAX_PIECES)))


def arc_vertices(half_width: float, pieces: int) -> Array:
    """The polygon around the arc [−w, w] (module docstring, 5): (k + 2, 2) points, local frame."""
    angles = [-half_width, half_width]
    radii = [1.0, 1.0]
    for i in range(1, pieces + 1):
        angles.append(-half_width + (2 * i - 1) * half_width / pieces)
        radii.append(1.0 / math.cos(half_width / pieces))
    return np.array([[r * math.cos(a), r * math.sin(a)] for a, r in zip(angles, radii, strict=True)])


def barycentric_weights(points: Array) -> Array:
    """λ_n(x) = (1 + 2 x·N_n) / 3 of ``points`` (m, 2) on the nodes of :data:`NODE_ANGLES`, (m, 3)."""
    nodes = np.stack([np.cos(NODE_ANGLES), np.sin(NODE_ANGLES)], axis=1)
    return np.asarray((1.0 + 2.0 * points @ nodes.T) / 3.0, dtype=np.float64)


#: A prismatic joint's two ends as weights on its nodes (q_c, q_c − w, q_c + w).
PRISMATIC_WEIGHTS = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])


class ArcBoxBounder:
    """The bound of the module docstring for one robot (constants computed once).

    Parameters
    ----------
    robot : SerialRobot
    free : sequence of int
        0-based joints that vary (the others are held fixed: width 0).
    """

    def __init__(self, robot: SerialRobot, free: Sequence[int], *, angle: bool = False):
        self.robot = robot
        self.free = list(free)
        self.angle = bool(angle)
        self.bounds: ChainBounds = chain_bounds(robot)
        self.merged = merged_columns(robot, self.bounds)
        self._motions = chain_motions(robot)
        b, mc = self.bounds, self.merged
        # Each merged column's motion, that motion's axis, and whether it turns (for columns()).
        self._column_motion = np.array([b.motion_of[c] for c in mc.column], dtype=np.intp)
        self._column_axis = np.array([self._motions[k].axis for k in self._column_motion], dtype=np.intp)
        self._column_turns = np.array([bool(b.rotation[c]) for c in mc.column], dtype=bool)
        #: The remainder added to every box: ρ₂ (mm), or ρ_ω (rad) for the angle.
        self.remainder = rotation_remainder(robot) if self.angle else self.bounds.rho2
        if self.angle:
            size = np.array([1.0 if b.rotation[c] else 0.0 for c in mc.column])
        else:
            size = np.array([b.levers[b.motion_of[c]] if b.rotation[c] else 1.0 for c in mc.column])
        weight = size * (np.abs(mc.centre) + mc.half)
        #: L of the module docstring: a bound of ‖J(q) δ‖ at every real pose, mm.
        self.reach = float(weight.sum())
        # the largest groups get their corners, the others the triangle inequality (module docstring)
        order = sorted(range(len(mc.column)), key=lambda g: (-weight[g], g))
        self.enumerated = sorted(order[:MAX_CORNER_PARAMETERS])
        self.rest = sorted(order[MAX_CORNER_PARAMETERS:])
        n_enum = len(self.enumerated)
        symmetric = n_enum > 0 and not np.any(mc.centre)
        half_count = (n_enum + 1) // 2
        self._halves = (_half_corners(mc.half, self.enumerated[:half_count], symmetric),
                        _half_corners(mc.half, self.enumerated[half_count:], False))
        signs = _signs(n_enum, symmetric)
        #: The corners of the enumerated groups' tolerance box about the centre, (G, K), mm / rad.
        self.deltas: Array = np.repeat(mc.centre[:, None], signs.shape[1], axis=1)
        self.deltas[self.enumerated] += mc.half[self.enumerated, None] * signs

    corners = True
    batch_size = 32

    def columns(self, q: Array) -> Array:
        """The merged Jacobian columns J_g(q), shape (..., 3, G), for poses ``q`` (..., n).

        With ``angle``: the orientation Jacobian's columns, the world axis u_k of a rotation and
        0 for a translation (rad per rad).
        """
        frames, p = frames_before_motions(self.robot, q)
        # Every column at once, element for element the arithmetic of one column at a time.
        u = frames[self._column_motion, ..., :3, self._column_axis]  # (G, ..., 3)
        turns = self._column_turns.reshape((-1,) + (1,) * (u.ndim - 1))
        if self.angle:
            values = np.where(turns, u, 0.0)
        else:
            origins = frames[self._column_motion, ..., :3, 3]
            values = np.where(turns, np.cross(u, p - origins), u)
        return np.ascontiguousarray(np.moveaxis(values, 0, -1))

    def corner_maximum(self, q: Array) -> Array:
        """The linear model's worst case max_s ‖J(q) δ_s‖ at poses ``q`` (B, n), mm.

        Exact over every corner up to :data:`MAX_CORNER_PARAMETERS` merged columns; beyond, an
        upper value with the rest to second order (module docstring). No ρ₂.
        """
        return self._linear_maximum(self.columns(q))

    def _linear_maximum(self, cols: Array) -> Array:
        """max_s ‖J δ_s‖ for columns ``cols`` (B, 3, G), shape (B,).

        The enumerated corners exactly, the rest to second order (module docstring, "Many
        parameters").
        """
        w = cols @ self.deltas  # (B, 3, K)
        squares = np.einsum("bxk,bxk->bk", w, w)
        if self.rest:
            d = cols[:, :, self.rest]  # (B, 3, R)
            h = self.merged.half[self.rest]
            squares = squares + 2.0 * (np.abs(np.einsum("bxk,bxr->bkr", w, d)) @ h)
            squares = squares + _rest_square(d, h)[:, None]
        return np.asarray(np.sqrt(squares.max(axis=1)), dtype=np.float64)

    def pieces(self, half_width: Array) -> NDArray[np.intp]:
        """Arc pieces per box and free joint (0 for a prismatic joint), shape (B, f)."""
        out = np.zeros((len(half_width), len(self.free)), dtype=np.intp)
        for a, j in enumerate(self.free):
            if self.bounds.revolute[j]:
                out[:, a] = [arc_pieces(float(w)) for w in half_width[:, j]]
        return out

    def evaluate(self, centre: Array, half_width: Array, threshold: float | None = None) -> BoxBounds:
        """Bounds for boxes ``centre ± half_width`` of shape (B, n) (fixed joints: width 0).

        ``threshold``: a box whose bound is already known to exceed it gets a valid but looser
        bound (module docstring); None gives every box its full bound.
        """
        n_box = len(centre)
        upper, linear = np.empty(n_box), np.empty(n_box)
        split = np.zeros(n_box, dtype=np.intp)
        if not n_box:
            return BoxBounds(upper, linear, split)
        pieces = self.pieces(half_width)
        keys, inverse = np.unique(pieces, axis=0, return_inverse=True)
        work = 0
        for g, key in enumerate(keys):
            rows = np.nonzero(inverse.reshape(-1) == g)[0]
            upper[rows], linear[rows], split[rows], done = self._group(centre[rows], half_width[rows],
                                                                       key, threshold)
            work += done
        return BoxBounds(upper, linear, split, work)

    def _group(self, centre: Array, half_width: Array, pieces: Array, threshold: float | None
               ) -> tuple[Array, Array, NDArray[np.intp], int]:
        """Boxes that share their arcs' piece counts; the last item is the work done (BoxBounds)."""
        free, f, nb = self.free, len(self.free), len(centre)
        grid = np.repeat(centre[:, None, :], 3 ** f, axis=1)
        index = np.indices((3,) * f).reshape(f, -1)
        weights = []
        for a, j in enumerate(free):
            w = half_width[:, j]
            if self.bounds.revolute[j]:
                grid[:, :, j] += NODE_ANGLES[index[a]]
                weights.append(np.stack([barycentric_weights(arc_vertices(float(x), int(pieces[a])))
                                         for x in w]))
            else:
                offsets = np.stack([np.zeros(nb), -w, w], axis=1)
                grid[:, :, j] += offsets[:, index[a]]
                weights.append(np.broadcast_to(PRISMATIC_WEIGHTS, (nb, 2, 3)))
        nodes = self.columns(grid)  # (B, 3^f, 3, G)
        n_g = nodes.shape[-1]
        verts = nodes.reshape((nb,) + (3,) * f + (3, n_g))
        spread = np.ones(nb)
        for a in range(f):
            verts = _contract(verts, weights[a], a)
            spread *= np.abs(weights[a]).sum(axis=2).max(axis=1)
        verts = verts.reshape(nb, -1, 3, n_g)  # (B, V, 3, G)
        half = self.merged.half
        linear = self._linear_maximum(nodes[:, 0])
        # the triangle bound at every vertex: a valid, cheaper bound of the box
        screen = (np.linalg.norm(verts @ self.merged.centre, axis=2)
                  + np.linalg.norm(verts, axis=2) @ half).max(axis=1)
        best = screen.copy()
        work = int(nodes.size + verts.shape[0] * verts.shape[1])
        scale = spread * self.reach  # W × L
        target = give_up = [None] * nb
        if threshold is not None:
            # the corner maximum up to which a box settles: the threshold less what is added
            # below, exactly (give_up) and with the root's rounding bounded (target ≤ give_up)
            room = threshold / ROUND_UP - self.remainder - ROUNDING_RELATIVE * scale
            give_up = list(np.sqrt(np.maximum(room ** 2 - SQUARE_RELATIVE * scale ** 2, 0.0)))
            target = list(room - math.sqrt(SQUARE_RELATIVE) * scale)
        for b in range(nb):
            if threshold is None or linear[b] <= threshold:
                corners, enumerated = self._corners_max(verts[b], float(linear[b]), target[b],
                                                        centre=nodes[b, 0], give_up=give_up[b])
                best[b] = min(screen[b], corners)
                work += enumerated
        best = np.sqrt(best ** 2 + SQUARE_RELATIVE * scale ** 2) + ROUNDING_RELATIVE * scale
        upper = (best + self.remainder) * ROUND_UP
        split = self._split(nodes, half_width, f)
        return upper, linear, split, work

    def _corners_max(self, verts: Array, known: float = 0.0, target: float | None = None, *,
                     centre: Array | None = None, give_up: float | None = None) -> tuple[float, int]:
        """Max over vertices and every corner of ‖V(x) δ_s‖ by the meet-in-the-middle split.

        With the columns split in halves P, Q: V δ_s = X_a + Y_b (X_a = V c + Σ_P s_g h_g V_g over
        the first half's signs, Y_b = Σ_Q s_g h_g V_g) and ‖X_a + Y_b‖² = ‖X_a‖² + ‖Y_b‖² +
        2 X_a·Y_b: 3 products per corner instead of 3 G; the rest columns add
        2 Σ_R h_g |(X_a + Y_b)·V_g| and a constant (module docstring). A vertex whose triangle
        reach max_a ‖X_a‖ + max_b ‖Y_b‖ + Σ_R h_g ‖V_g‖ does not exceed ``known`` (a value already
        reached) cannot raise the maximum and is skipped; the others are taken largest first.
        ``verts`` (V, 3, G); returns ≥ ``known``.

        ``target`` and ``centre`` (the centre's columns J(q_c), (3, G), whose corner maximum is
        ``known``): a vertex whose perturbation bound (module docstring, "Work saved") lies at
        or below ``target`` is not enumerated and counts with that bound, so the value returned
        lies between the exact maximum and max(exact maximum, ``target``). ``give_up``: once a
        vertex exceeds it the box cannot settle, and the vertices left count with their cheaper
        bounds (valid, looser: the box is split anyway). Also returns the values computed, the
        work of :class:`BoxBounds`.
        """
        first, second = self._halves
        x = verts[:, :, first[0]] @ first[1] + (verts @ self.merged.centre)[:, :, None]  # (V, 3, A)
        y = verts[:, :, second[0]] @ second[1]  # (V, 3, B)
        xx = np.einsum("vxa,vxa->va", x, x)
        yy = np.einsum("vxb,vxb->vb", y, y)
        d = verts[:, :, self.rest]  # (V, 3, R): the rest, to second order (module docstring)
        h = self.merged.half[self.rest]
        dx = np.einsum("vxa,vxr->var", x, d)
        dy = np.einsum("vxb,vxr->vbr", y, d)
        rest_square = _rest_square(d, h)
        # the triangle inequality's reach bounds the second-order value too: it prunes vertices
        reach = np.sqrt(xx.max(axis=1)) + np.sqrt(yy.max(axis=1)) + np.linalg.norm(d, axis=1) @ h
        bounded = -np.inf  # the largest bound of a vertex not enumerated
        cheap = reach
        if target is not None and centre is not None:
            size = np.abs(self.merged.centre) + self.merged.half
            cheap = np.minimum(reach, known + np.linalg.norm(verts - centre[None], axis=1) @ size)
            skip = cheap <= max(known, target)
            bounded = float(cheap[skip].max(initial=-np.inf))
            reach = np.where(skip, -np.inf, reach)
        order = np.argsort(-reach)
        # the half sums, their squares and their products with the rest: 3 (A + B)(1 + R) a vertex
        best, enumerated = known, 3 * len(verts) * (x.shape[2] + y.shape[2]) * (1 + len(h))
        per = max(1, BLOCK_ELEMENTS // (x.shape[2] * y.shape[2]))
        start = 0
        while start < len(order):
            # a few of the farthest-reaching vertices first: their maximum prunes the rest
            stop = start + (min(8, per) if start == 0 else per)
            part = order[start:stop]
            start = stop
            part = part[reach[part] > best]
            if not len(part):
                continue
            enumerated += len(part) * x.shape[2] * y.shape[2] * (1 + len(h))
            cross = np.matmul(np.swapaxes(x[part], 1, 2), y[part])  # (v, A, B)
            total = xx[part, :, None] + yy[part, None, :] + 2.0 * cross
            for g in range(len(h)):
                total += 2.0 * h[g] * np.abs(dx[part, :, None, g] + dy[part, None, :, g])
            total += rest_square[part, None, None]
            best = max(best, float(np.sqrt(np.maximum(total.max(axis=(1, 2)), 0.0)).max()))
            if give_up is not None and best > give_up:
                # the box cannot settle: the vertices left keep their cheaper bounds
                left = order[start:]
                bounded = max(bounded, float(cheap[left[reach[left] > best]].max(initial=-np.inf)))
                break
        return max(best, bounded), enumerated

    def _split(self, nodes: Array, half_width: Array, f: int) -> NDArray[np.intp]:
        """The joint whose arc moves the error most (half-width × amplitude), per box."""
        if not f:
            return np.zeros(len(nodes), dtype=np.intp)
        weight = np.abs(self.merged.centre) + self.merged.half
        score = np.empty((len(nodes), f))
        for a in range(f):
            step = [0] * f
            step[a] = 1
            node = int(np.ravel_multi_index(tuple(step), (3,) * f))
            score[:, a] = np.linalg.norm(nodes[:, node] - nodes[:, 0], axis=1) @ weight
        score *= half_width[:, self.free]
        return np.asarray(self.free, dtype=np.intp)[np.argmax(score, axis=1)]


def _rest_square(d: Array, h: Array) -> Array:
    """Σ_{g,g'} h_g h_g' |d_g·d_g'|: a bound of ‖Σ_g s_g h_g d_g‖² over every sign, shape (B,).

    ``d``: the columns (B, 3, R); ``h``: their half-widths (R,).
    """
    gram = np.abs(np.einsum("bxr,bxs->brs", d, d))
    return np.asarray(np.einsum("r,brs,s->b", h, gram, h), dtype=np.float64)


def _signs(count: int, first_fixed: bool) -> Array:
    """Every sign vector of ``count`` entries as columns, (count, 2^count).

    With ``first_fixed`` only those whose first entry is +1 (a symmetric box: s and −s give equal
    norms).
    """
    varied = count - 1 if first_fixed and count else count
    codes = np.arange(1 << varied)[:, None] >> np.arange(varied)
    signs = ((codes & 1) * 2.0 - 1.0).T.astype(np.float64)
    if varied < count:
        signs = np.vstack([np.ones((1, signs.shape[1])), signs])
    return signs


def _half_corners(half: Array, columns: list[int], first_fixed: bool) -> tuple[list[int], Array]:
    """The columns of one half and its corners' offsets h_g s_g, (len, 2^len or 2^(len−1))."""
    return columns, half[columns, None] * _signs(len(columns), first_fixed)


def _contract(verts: Array, weights: Array, axis: int) -> Array:
    """Replace node axis ``axis`` (after the box axis) of ``verts`` by the vertices: Σ_n λ_vn V_n."""
    moved = np.moveaxis(verts, 1 + axis, -1)  # (B, ..., 3, G, 3 nodes)
    out = np.einsum("b...n,bvn->b...v", moved, weights)
    return np.moveaxis(out, -1, 1 + axis)


__all__ = ["ArcBoxBounder", "BoxBounds", "MergedColumns", "merged_columns", "arc_pieces",
           "arc_vertices", "barycentric_weights", "NODE_ANGLES", "ARC_PIECE", "MAX_PIECES",
           "ROUNDING_RELATIVE", "SQUARE_RELATIVE"]
