"""A second-order (Taylor) bound of the linearised tool point error over a box of poses (issue 24).

The certificate (:mod:`robotol.core.workspace.certificate`) needs, for a box of poses
``Q = q_c ± w`` (only the free joints vary, ``t = q − q_c``, ``|t_j| ≤ w_j``), an upper bound of

    max_{q ∈ Q} max_{δ ∈ D} ‖e(q, δ)‖,   e(q, δ) = p(q, δ) − p(q, 0),

D the continuous tolerance box. With J(q) the parameter Jacobian:

1. ‖e(q, δ) − J(q) δ‖ ≤ ρ₂ for every q and δ ∈ D (second order in the deviations,
   :func:`robotol.core.workspace.chain_bounds.chain_bounds`).
2. ‖J(q) δ‖ is convex in δ, so max_{δ∈D} ‖J(q) δ‖ is attained at a corner δ_s of D.
   Columns of J that are equal at every pose (:func:`merged_columns`: motions about/along the
   same axis with nothing between them that could separate them) are added, their intervals
   summed: the image of D under J is unchanged and there are fewer corners.
3. For a corner s, ``v_s(t) = J(q_c + t) δ_s`` is smooth in t. Taylor's theorem with the
   integral remainder gives

       v_s(t) = a + B t + ½ H[t, t] + R₃(t),    ‖R₃(t)‖ ≤ ρ₃ = ⅙ Σ_ijl T_ijl w_i w_j w_l,

   a = J(q_c) δ_s, B = [∂_j J δ_s], H = [∂_i ∂_j J δ_s] (analytic: :func:`jacobian_second_derivatives`)
   and T_ijl ≥ sup ‖∂_i ∂_j ∂_l (J(q) δ)‖ over poses and δ ∈ D (:func:`third_order_constants`).
4. With P(t) = a + B t + ½ H[t, t], expanding the square,

       ‖P(t)‖² = ‖a‖² + 2 gᵀt + tᵀ M t + (Bt)·H[t, t] + ¼ ‖H[t, t]‖²,
       g = Bᵀa,   M = BᵀB + Σ_x a_x H_x,

   and with β = Σ_j w_j ‖b_j‖ ≥ ‖Bt‖ and η = Σ_ij w_i w_j ‖h_ij‖ ≥ ‖H[t, t]‖ the last two terms
   are at most βη + ¼η² (Cauchy–Schwarz and the triangle inequality).
5. The quadratic part, in unit coordinates τ = t / w (g̃ = w∘g, M̃ = W M W, τ ∈ [−1, 1]^f):

   * crude: 2 gᵀt + tᵀMt ≤ 2 Σ |g̃_j| + Σ_j max(M̃_jj, 0) + Σ_{i≠j} |M̃_ij|;
   * Lagrangian: for any d ≥ 0 with N = d I − M̃ ≻ 0 (λ_min(N) ≥ μ > 0) and any y,
     2 g̃ᵀτ + τᵀM̃τ = 2 g̃ᵀτ − τᵀNτ + d ‖τ‖² ≤ g̃ᵀN⁻¹g̃ + d f, and
     g̃ᵀN⁻¹g̃ = 2 g̃ᵀy − yᵀNy + (g̃ − Ny)ᵀN⁻¹(g̃ − Ny) ≤ 2 g̃ᵀy − yᵀNy + ‖g̃ − Ny‖² / μ.
     y comes from an eigendecomposition of M̃ (only a guess: the identity holds for any y);
     μ = d − λ̂_max − ε_eig·‖M̃‖_F where λ̂_max is the computed largest eigenvalue and
     ε_eig = :data:`EIGEN_RELATIVE_ERROR` bounds the backward error of the symmetric eigensolver
     (LAPACK's ``syevd`` is backward stable: the computed eigenvalues are those of M̃ + E,
     ‖E‖₂ ≤ p(f)·u·‖M̃‖₂ with u = 2⁻⁵³ and p a modest polynomial; for f ≤ 10, p(f)·u < 1e-12).
     Near a maximum M̃ ≺ 0 and d = 0 gives the unconstrained maximum of the quadratic: the
     excess of the bound over the true maximum is then of third order in w.

   Hence per corner  U_s = sqrt(‖a‖² + QP + βη + ¼η²) + ρ₃ + ρ₂,  and the first-order bound of
   the earlier certificate, U¹_s = sqrt(‖a‖² + 2 Σ w_j |a·b_j| + β²) + ½ wᵀÑw + ρ₂ (Ñ from
   :func:`robotol.core.workspace.chain_bounds.jacobian_curvature`), holds as well; the box's
   bound is max_s min(U_s, U¹_s).

Floating point
--------------
Every quantity under the square root is a sum of at most n ≤ 10⁴ rounded products; by the
standard bound |fl(Σ) − Σ| ≤ γ_n Σ |terms| (γ_n = n u / (1 − n u) < 1.2e-12) the computed
value is within :data:`SUM_RELATIVE_ERROR` × (the sum of the terms' magnitudes) of the exact
one, and that much is added before the root; the root and the last three additions are
correctly rounded (relative error ≤ u each), covered by the factor (1 + 8u). The constants
ρ₂, Ñ and T carry the same margin (:data:`robotol.core.workspace.chain_bounds.FP_MARGIN`).

Units: mm and rad (prismatic joints mm).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robotol.core.model import SerialRobot
from robotol.core.serial.kinematics import chain_motions
from robotol.core.workspace.bounds import MAX_CORNER_PARAMETERS
from robotol.core.workspace.chain_bounds import (
    FP_MARGIN,
    ChainBounds,
    chain_bounds,
    frames_before_motions,
    jacobian_curvature,
)

Array = NDArray[np.float64]

#: Backward error of the symmetric eigensolver relative to ‖M̃‖_F (see the module docstring).
EIGEN_RELATIVE_ERROR = 1e-10
#: Relative error of a computed sum against the sum of its terms' magnitudes (γ_n, n ≤ 10⁴).
SUM_RELATIVE_ERROR = 1e-10
#: (1 + 8u): the last correctly rounded operations of a bound.
ROUND_UP = 1.0 + 8.0 * 2.0 ** -53
#: Corners per box that get the Lagrangian bound (the others keep their cheaper, valid bounds).
REFINED_CORNERS = 48
#: Elements of the (box, corner, joint, joint) arrays per batch.
BATCH_ELEMENTS = 1 << 21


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


def jacobian_second_derivatives(robot: SerialRobot, bounds: ChainBounds, q: Array, joints: Sequence[int],
                                columns: Sequence[int] | None = None) -> tuple[Array, Array, Array]:
    """J (B, 3, C), ∂_a J (B, f, 3, C) and ∂_a ∂_b J (B, f, f, 3, C), analytic, at poses ``q`` (B, n).

    ``columns`` selects columns of ``bounds.parameters`` (default all). Rules: a revolute joint
    with axis z and origin o turns every point x after it, ∂x = z × (x − o), and every direction
    d after it, ∂d = z × d; a prismatic joint moves every point after it, ∂x = z. A rotation
    column is u × (p − o_k), a translation column u (serial paper Eq. 2); the second
    derivatives follow by the product rule applied to these rules.
    """
    motions = chain_motions(robot)
    frames, p = frames_before_motions(robot, q)
    n_m = len(motions)
    u = np.stack([frames[k][..., :3, motions[k].axis] for k in range(n_m)])  # (M, B, 3)
    o = frames[:, ..., :3, 3]  # (M, B, 3)
    cols = list(range(len(bounds.parameters))) if columns is None else list(columns)
    f = len(joints)
    km = [bounds.joint_motion[i] for i in joints]
    rev = [bool(bounds.revolute[i]) for i in joints]
    batch = q.shape[0]
    du = np.zeros((n_m, f, batch, 3))
    do = np.zeros((n_m, f, batch, 3))
    dp = np.zeros((f, batch, 3))
    for a in range(f):
        z, oa = u[km[a]], o[km[a]]
        dp[a] = _cross(z, p - oa) if rev[a] else z
        for m in range(km[a] + 1, n_m):
            if rev[a]:
                du[m, a] = _cross(z, u[m])
                do[m, a] = _cross(z, o[m] - oa)
            else:
                do[m, a] = z

    def d2u(m: int, a: int, b: int) -> Array:
        if not (km[a] < m and rev[a]):
            return np.zeros((batch, 3))
        return _cross(du[km[a], b], u[m]) + _cross(u[km[a]], du[m, b])

    def d2o(m: int, a: int, b: int) -> Array:
        if not km[a] < m:
            return np.zeros((batch, 3))
        if not rev[a]:
            return du[km[a], b]
        return _cross(du[km[a], b], o[m] - o[km[a]]) + _cross(u[km[a]], do[m, b] - do[km[a], b])

    d2p = np.zeros((f, f, batch, 3))
    for a in range(f):
        for b in range(f):
            if rev[a]:
                d2p[a, b] = _cross(du[km[a], b], p - o[km[a]]) + _cross(u[km[a]], dp[b] - do[km[a], b])
            else:
                d2p[a, b] = du[km[a], b]
    n_c = len(cols)
    jac = np.empty((batch, 3, n_c))
    djac = np.zeros((batch, f, 3, n_c))
    d2jac = np.zeros((batch, f, f, 3, n_c))
    for x, c in enumerate(cols):
        k = bounds.motion_of[c]
        if bounds.rotation[c]:
            lever = p - o[k]
            jac[:, :, x] = _cross(u[k], lever)
            dl = [dp[a] - do[k, a] for a in range(f)]
            for a in range(f):
                djac[:, a, :, x] = _cross(du[k, a], lever) + _cross(u[k], dl[a])
            for a in range(f):
                for b in range(a, f):
                    val = (_cross(d2u(k, a, b), lever) + _cross(du[k, a], dl[b])
                           + _cross(du[k, b], dl[a]) + _cross(u[k], d2p[a, b] - d2o(k, a, b)))
                    d2jac[:, a, b, :, x] = val
                    d2jac[:, b, a, :, x] = val
        else:
            jac[:, :, x] = u[k]
            for a in range(f):
                djac[:, a, :, x] = du[k, a]
                for b in range(a, f):
                    val = d2u(k, a, b)
                    d2jac[:, a, b, :, x] = val
                    d2jac[:, b, a, :, x] = val
    return jac, djac, d2jac


def third_order_constants(bounds: ChainBounds, joints: Sequence[int]) -> Array:
    """T (f, f, f): T_ijl ≥ sup ‖∂_i ∂_j ∂_l (J(q) δ)‖ over every pose and δ ∈ D, mm/rad³.

    T_ijl = Σ_c m_c τ_c,ijl with, for column c at motion k and the joints' motions k_i, k_j, k_l:

    * rotation column, three revolute joints: τ = Λ_{max(k, k_i, k_j, k_l)}. A revolute joint
      turns everything after it rigidly, so each derivative replaces the part of the nested
      cross product u × (… × (p − o)) that lies after it by z × (that part): a chain of cross
      products with unit vectors applied to p − o_m, m the latest motion involved, and
      ‖p − o_m‖ ≤ Λ_m (:class:`ChainBounds`);
    * rotation column, exactly one prismatic joint acting after it (k_p > k): the derivative
      replaces p − o by the unit axis of the prismatic joint: τ = 1; before it (it shifts p
      and o_k alike) τ = 0; two or more prismatic derivatives: 0 (p is affine in each
      prismatic variable and a translation turns nothing);
    * translation column u_k: only revolute joints before it turn it, each derivative a cross
      product with a unit vector: τ = 1 if all three are revolute and before k, else 0.
    """
    f = len(joints)
    out = np.zeros((f, f, f))
    km = [bounds.joint_motion[i] for i in joints]
    rev = [bool(bounds.revolute[i]) for i in joints]
    for i in range(f):
        for j in range(f):
            for l_ in range(f):
                trio = (i, j, l_)
                prism = [x for x in trio if not rev[x]]
                total = 0.0
                for c, k in enumerate(bounds.motion_of):
                    if bounds.rotation[c]:
                        if not prism:
                            n = bounds.levers[max(k, *(km[x] for x in trio))]
                        elif len(prism) == 1:
                            n = 1.0 if km[prism[0]] > k else 0.0
                        else:
                            n = 0.0
                    else:
                        n = 1.0 if not prism and all(km[x] < k for x in trio) else 0.0
                    total += bounds.magnitude[c] * n
                out[i, j, l_] = total
    return out * FP_MARGIN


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


class BoxBounder:
    """The box bound of the module docstring for one robot (constants computed once).

    Parameters
    ----------
    robot : SerialRobot
    free : sequence of int
        0-based joints that vary (the others are held fixed: width 0).
    corners : bool, optional
        Enumerate the corners of the (merged) tolerance box; default: up to
        :data:`robotol.core.workspace.bounds.MAX_CORNER_PARAMETERS` merged columns, else the
        triangle bound (‖J c‖ + Σ h_k ‖J_k‖, expanded the same way).
    """

    def __init__(self, robot: SerialRobot, free: Sequence[int], corners: bool | None = None):
        self.robot = robot
        self.free = list(free)
        self.bounds: ChainBounds = chain_bounds(robot)
        self.merged = merged_columns(robot, self.bounds)
        self.curvature = jacobian_curvature(self.bounds, self.free)
        self.third = third_order_constants(self.bounds, self.free)
        n_group = len(self.merged.column)
        self.corners = n_group <= MAX_CORNER_PARAMETERS if corners is None else corners
        self.signs = self._signs(n_group) if self.corners else np.zeros((n_group, 0))

    def _signs(self, n_group: int) -> Array:
        # a symmetric box: the corners s and -s give the same norms, keep s_0 = +1
        varied = n_group - 1 if n_group and not np.any(self.merged.centre) else n_group
        codes = np.arange(1 << varied)[:, None] >> np.arange(varied)
        signs = ((codes & 1) * 2.0 - 1.0).T.astype(np.float64)
        if varied < n_group:
            signs = np.vstack([np.ones((1, signs.shape[1])), signs])
        return signs

    @property
    def batch_size(self) -> int:
        """Boxes evaluated together, sized to keep each batch's arrays bounded."""
        f = len(self.free)
        per_box = (1 + f + f * f) * 3 * max(1, self.signs.shape[1])
        return int(max(1, min(1024, BATCH_ELEMENTS // per_box)))

    def evaluate(self, centre: Array, half_width: Array, threshold: float | None = None) -> BoxBounds:
        """Bounds for boxes ``centre ± half_width`` of shape (B, n) (fixed joints: width 0).

        ``threshold``: corners whose cheaper bounds are already ≤ it skip the Lagrangian bound
        (the box's bound is then still valid, possibly larger than it could be, never below
        the true maximum). None refines every corner.
        """
        out_u, out_l, out_s = [], [], []
        step = self.batch_size
        for start in range(0, len(centre), step):
            part = slice(start, start + step)
            u, lin, s = self._evaluate(centre[part], half_width[part], threshold)
            out_u.append(u)
            out_l.append(lin)
            out_s.append(s)
        if not out_u:
            empty = np.zeros(0)
            return BoxBounds(empty, empty, np.zeros(0, dtype=int))
        return BoxBounds(np.concatenate(out_u), np.concatenate(out_l), np.concatenate(out_s))

    def _evaluate(self, centre: Array, half_width: Array, threshold: float | None
                  ) -> tuple[Array, Array, Array]:
        b, mc = self.bounds, self.merged
        free = self.free
        w = half_width[:, free]  # (B, f)
        jac, djac, d2jac = jacobian_second_derivatives(self.robot, b, centre, free, mc.column)
        rho2 = b.rho2
        first = 0.5 * np.einsum("bi,ij,bj->b", w, self.curvature, w)
        rho3 = taylor_remainder(self.third, w)
        if self.corners:
            signs = self.signs
            a = (jac @ mc.centre)[:, :, None] + (jac * mc.half) @ signs  # (B, 3, K)
            bb = (djac @ mc.centre)[..., None] + (djac * mc.half) @ signs  # (B, f, 3, K)
            hh = (d2jac @ mc.centre)[..., None] + (d2jac * mc.half) @ signs  # (B, f, f, 3, K)
        else:
            # the triangle bound as one "corner": norms of |J c| + Σ h_k |J_k| (coordinate-free)
            return self._triangle(jac, djac, d2jac, w, first, rho3)
        aa, g, bn, hn, gt, mt, crude, rest, magnitude = corner_terms(a, bb, hh, w)
        beta = np.einsum("bf,bkf->bk", w, bn)
        u1 = np.sqrt(aa + 2.0 * np.einsum("bf,bkf->bk", w, np.abs(g)) + beta ** 2) + first[:, None] + rho2
        u2 = _root(aa + crude + rest, magnitude) + rho3[:, None] + rho2
        upper = np.minimum(u1, u2)
        need = np.ones_like(upper, dtype=bool) if threshold is None else upper > threshold
        if threshold is not None and upper.shape[1] > REFINED_CORNERS:
            # only a box's REFINED_CORNERS highest corners get the Lagrangian bound: if more
            # corners than that lie above the threshold the box will be split anyway
            kth = np.partition(upper, upper.shape[1] - REFINED_CORNERS, axis=1)[:, -REFINED_CORNERS]
            need &= upper >= kth[:, None]
        if np.any(need) and w.shape[1]:
            qp = _lagrangian(gt[need], mt[need])
            better = _root(aa[need] + qp + rest[need], magnitude[need] + np.abs(qp)) \
                + rho3[np.nonzero(need)[0]] + rho2
            upper[need] = np.minimum(upper[need], better)
        top = np.argmax(upper, axis=1)
        rows = np.arange(len(centre))
        score = w * (bn[rows, top] + np.einsum("bj,bij->bi", w, hn[rows, top])
                     + 0.5 * np.einsum("bj,bl,ijl->bi", w, w, self.third))
        split = np.asarray(free)[np.argmax(score, axis=1)] if free else np.zeros(len(centre), dtype=int)
        return upper.max(axis=1) * ROUND_UP, np.sqrt(aa.max(axis=1)), split

    def _triangle(self, jac: Array, djac: Array, d2jac: Array, w: Array, first: Array, rho3: Array
                  ) -> tuple[Array, Array, Array]:
        """Above the corner limit: ‖J c‖ + Σ_k h_k ‖J_k‖ expanded to first order with Ñ."""
        mc = self.merged
        col = np.linalg.norm(jac, axis=1)
        dcol = np.linalg.norm(djac, axis=2)
        shift = jac @ mc.centre
        dshift = djac @ mc.centre
        centre_value = np.linalg.norm(shift, axis=1) + col @ mc.half
        upper = (centre_value + np.einsum("bf,bf->b", w, np.linalg.norm(dshift, axis=2) + dcol @ mc.half)
                 + first + self.bounds.rho2)
        score = w * (dcol @ (np.abs(mc.centre) + mc.half) + w @ self.curvature)
        split = np.asarray(self.free)[np.argmax(score, axis=1)] if self.free \
            else np.zeros(len(jac), dtype=int)
        return upper * ROUND_UP * (1.0 + SUM_RELATIVE_ERROR), centre_value, split


def taylor_remainder(third: Array, w: Array) -> Array:
    """ρ₃ = ⅙ Σ_ijl T_ijl w_i w_j w_l (module docstring, 3) for half-widths ``w`` (B, f), mm."""
    return np.einsum("bi,bj,bl,ijl->b", w, w, w, third) / 6.0


def corner_terms(a: Array, bb: Array, hh: Array, w: Array) -> tuple[Array, ...]:
    """The terms of ‖P(t)‖² (module docstring, 4–5) for every box b and corner k.

    ``a`` (B, 3, K), ``bb`` (B, f, 3, K), ``hh`` (B, f, f, 3, K): the corner's value, gradient and
    Hessian in t at the box centre; ``w`` (B, f). Returns ``aa`` = ‖a‖², ``g`` = Bᵀa (B, K, f),
    ``bn`` = ‖b_j‖, ``hn`` = ‖h_ij‖, ``gt`` = w∘g, ``mt`` = W M W (B, K, f, f), ``crude`` (the
    crude bound of 2gᵀt + tᵀMt), ``rest`` = βη + ¼η² and ``magnitude`` (the terms' magnitudes,
    for the rounding bound). So max_t ‖P(t)‖² ≤ aa + crude + rest.
    """
    aa = np.einsum("bxk,bxk->bk", a, a)
    g = np.einsum("bxk,bfxk->bkf", a, bb)  # (B, K, f)
    bn = np.sqrt(np.einsum("bfxk,bfxk->bkf", bb, bb))  # (B, K, f)
    hn = np.sqrt(np.einsum("bijxk,bijxk->bkij", hh, hh))  # (B, K, f, f)
    beta = np.einsum("bf,bkf->bk", w, bn)
    eta = np.einsum("bi,bj,bkij->bk", w, w, hn)
    mm = np.einsum("bixk,bjxk->bkij", bb, bb) + np.einsum("bxk,bijxk->bkij", a, hh)
    gt = g * w[:, None, :]
    mt = mm * w[:, None, :, None] * w[:, None, None, :]
    diag = np.einsum("bkii->bki", mt)
    crude = 2.0 * np.abs(gt).sum(axis=2) + np.maximum(diag, 0.0).sum(axis=2) \
        + np.abs(mt).sum(axis=(2, 3)) - np.abs(diag).sum(axis=2)
    rest = beta * eta + 0.25 * eta ** 2
    magnitude = aa + 2.0 * np.abs(gt).sum(axis=2) + np.abs(mt).sum(axis=(2, 3)) + rest
    return aa, g, bn, hn, gt, mt, crude, rest, magnitude


def _cross(x: Array, y: Array) -> Array:
    """X × y over the last axis (3), batched: np.cross without its axis bookkeeping."""
    out = np.empty(np.broadcast_shapes(x.shape, y.shape))
    out[..., 0] = x[..., 1] * y[..., 2] - x[..., 2] * y[..., 1]
    out[..., 1] = x[..., 2] * y[..., 0] - x[..., 0] * y[..., 2]
    out[..., 2] = x[..., 0] * y[..., 1] - x[..., 1] * y[..., 0]
    return out


def _root(value: Array, magnitude: Array) -> Array:
    """Sqrt of a computed sum raised by its rounding bound (module docstring), ≥ 0."""
    return np.sqrt(np.maximum(value + SUM_RELATIVE_ERROR * magnitude, 0.0))


def _lagrangian(gt: Array, mt: Array) -> Array:
    """The Lagrangian bound of max_{τ ∈ [−1,1]^f} 2 g̃ᵀτ + τᵀM̃τ (module docstring, 5), shape (N,).

    Every candidate multiplier d gives a valid bound; the smallest is returned. A candidate
    whose μ is not positive gives +inf.
    """
    f = gt.shape[-1]
    lam, vec = np.linalg.eigh(mt)  # ascending
    top = lam[:, -1]
    err = EIGEN_RELATIVE_ERROR * np.sqrt(np.einsum("nij,nij->n", mt, mt))
    c = np.einsum("nji,nj->ni", vec, gt)
    plus = np.maximum(top, 0.0)
    sigma = np.sqrt(np.einsum("ni,ni->n", c, c) / f)
    candidates = [np.where(top + 2.0 * err < 0.0, 0.0, np.inf)]
    for factor in (0.25, 0.5, 1.0, 2.0, 4.0):
        candidates.append(plus + 2.0 * err + factor * sigma)
    best = np.full(len(gt), np.inf)
    eye = np.eye(f)
    for d in candidates:
        ok = np.isfinite(d)
        if not np.any(ok):
            continue
        dd = d[ok]
        gap = dd[:, None] - lam[ok]
        y = np.einsum("nij,nj->ni", vec[ok], c[ok] / np.maximum(gap, 1e-300))
        n_mat = dd[:, None, None] * eye - mt[ok]
        ny = np.einsum("nij,nj->ni", n_mat, y)
        resid = gt[ok] - ny
        mu = dd - top[ok] - err[ok]
        value = (2.0 * np.einsum("ni,ni->n", gt[ok], y) - np.einsum("ni,ni->n", y, ny)
                 + np.einsum("ni,ni->n", resid, resid) / np.where(mu > 0, mu, np.nan) + dd * f)
        value = np.where(mu > 0, value, np.inf)
        best[ok] = np.minimum(best[ok], value)
    return best


__all__ = ["BoxBounder", "BoxBounds", "MergedColumns", "corner_terms", "taylor_remainder",
           "EIGEN_RELATIVE_ERROR", "SUM_RELATIVE_ERROR",
           "jacobian_second_derivatives", "merged_columns", "third_order_constants"]
