"""Rigorous derivative bounds of a serial chain's tool point, and its q-invariant joints.

Forward kinematics is a product of elementary motions (:mod:`robotol.core.serial.kinematics`),
each a rotation about or a translation along a unit axis ``u_m`` through the origin
``o_m`` of the frame before it. Every toleranced parameter adds to one motion value
``v_m``, so with ``p`` the tool point (serial paper Eq. 1):

* translation ``m``: ∂p/∂v_m = u_m;  rotation ``m``: ∂p/∂v_m = u_m × (p − o_m).
* A rotation ``l`` turns everything after it, a translation shifts it. Differentiating
  once more therefore either turns a vector (its norm is kept), replaces ``p − o`` by
  ``u × (p − o)``, or gives zero. Every second derivative is bounded by a *lever*
  Λ_m ≥ ‖p − o_m‖ (rotation pairs) or by 1 (a translation axis turned by an earlier
  rotation).
* The lever needs no pose: ``p − o_m`` is the sum of the translations after motion
  ``m`` (each turned by rotations) plus the flange's tool point, so
  Λ_m = Σ_{m' ≥ m, translation} max|v_{m'}| + ‖flange · tool‖, with ``max|v|`` taken
  over the joint range (prismatic joints) and the tolerance box. Λ_m does not grow
  along the chain.

Hence the constants below (all pose-independent, all sup-bounds over the joint
ranges and the continuous tolerance box):

* :func:`parameter_hessian_remainder` ρ₂ = ½ Σ_{c,d} m_c m_d H_cd bounds the
  second-order remainder ‖e(q, δ) − J(q) δ‖ ≤ ρ₂ of the tool point error
  ``e = p(q, δ) − p(q, 0)`` for every δ in the tolerance box (Taylor with integral
  remainder), where ``m_c = max(|lower_c|, |upper_c|)`` and H_cd bounds
  ‖∂²p/∂v_k∂v_l‖: Λ_{max(k,l)} for two rotations, 1 for a rotation before a
  translation, 0 otherwise.
* The levers also bound ‖J_c(q)‖ ≤ Λ_k for a rotation column (1 for a translation), which the
  box bound's rounding argument uses (:mod:`robotol.core.workspace.box_arcs`).

:func:`frames_before_motions` gives the frames before every motion, batched.
:func:`invariant_joints` finds the joints whose value never changes the error distance.

Floating point: every constant is a sum of at most a few thousand non-negative products of
inputs, each rounded once; its computed value is within γ_n ≤ n·u/(1 − n·u) < 1e-12 (n ≤ 4000,
u = 2⁻⁵³) of the exact sum, relatively (no cancellation: all terms are ≥ 0). Multiplying by
:data:`FP_MARGIN` = 1 + 1e-9 therefore makes each constant at least its exact value.

Units: mm and rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robotol.core.model import SerialRobot
from robotol.core.serial.kinematics import (
    ElementaryMotion,
    chain_motions,
    elementary_matrices,
    frames_along_chain,
)

Array = NDArray[np.float64]

#: Raises a computed sum of non-negative rounded terms above its exact value (module docstring).
FP_MARGIN = 1.0 + 1e-9


@dataclass(frozen=True)
class ChainBounds:
    """Pose-independent data of a toleranced chain for the certificate's bounds.

    Attributes
    ----------
    parameters : tuple of str
        Toleranced parameter ids (the columns), in ``robot.tolerances()`` order.
    motion_of : tuple of int
        Motion index of each column.
    rotation : ndarray of bool, shape (P,)
        True where the column's motion is a rotation.
    centre, half, magnitude : ndarray, shape (P,)
        Interval centres ``c``, half-widths ``h`` and ``m = max(|lower|, |upper|)`` (mm / rad).
    joint_motion : tuple of int
        Motion index of each joint's variable ``q``.
    revolute : ndarray of bool, shape (n,)
    levers : ndarray, shape (M,)
        Λ_m ≥ sup ‖p − o_m‖ over the ranges and the tolerance box, mm.
    rho2 : float
        ρ₂, the second-order remainder bound in the deviations, mm.
    """

    parameters: tuple[str, ...]
    motion_of: tuple[int, ...]
    rotation: Array
    centre: Array
    half: Array
    magnitude: Array
    joint_motion: tuple[int, ...]
    revolute: Array
    levers: Array
    rho2: float


def _flange_tool_point(robot: SerialRobot) -> Array:
    frame = np.eye(4) if robot.flange is None else np.array(robot.flange, dtype=float)
    return (frame @ np.array([*robot.tool, 1.0]))[:3]


def chain_bounds(robot: SerialRobot) -> ChainBounds:
    """The constants of :class:`ChainBounds` for ``robot`` with its tolerances and joint ranges."""
    motions = chain_motions(robot)
    tolerances = robot.tolerances()
    ids = list(tolerances)
    column_motion = {pid: k for k, m in enumerate(motions) for pid in m.param_ids}
    motion_of = tuple(column_motion[pid] for pid in ids)
    dev_max = np.zeros(len(motions))
    for pid, k in zip(ids, motion_of, strict=True):
        tol = tolerances[pid]
        dev_max[k] += max(abs(tol.lower), abs(tol.upper))
    reach = np.zeros(len(motions) + 1)
    reach[-1] = float(np.linalg.norm(_flange_tool_point(robot)))
    for k in range(len(motions) - 1, -1, -1):
        motion = motions[k]
        extent = 0.0
        if motion.kind == "T":
            nominal = motion.nominal(robot)
            if "q" in motion.params:
                lo, hi = robot.joints[motion.joint].qrange
                extent = max(abs(nominal + lo), abs(nominal + hi))
            else:
                extent = abs(nominal)
            extent += dev_max[k]
        reach[k] = reach[k + 1] + extent
    levers = reach[:-1] * FP_MARGIN
    rotation = np.array([motions[k].kind == "R" for k in motion_of], dtype=bool)
    centre = np.array([tolerances[p].center for p in ids], dtype=float)
    half = np.array([tolerances[p].half_width for p in ids], dtype=float)
    magnitude = np.array([max(abs(tolerances[p].lower), abs(tolerances[p].upper)) for p in ids])
    joint_motion = tuple(
        next(k for k, m in enumerate(motions) if m.joint == i and "q" in m.params)
        for i in range(robot.dof)
    )
    revolute = np.array([j.joint_type == "revolute" for j in robot.joints], dtype=bool)
    hessian = np.zeros((len(ids), len(ids)))
    for a, ka in enumerate(motion_of):
        for b, kb in enumerate(motion_of):
            k, l = min(ka, kb), max(ka, kb)
            kind_k, kind_l = motions[k].kind, motions[l].kind
            if kind_k == "R" and kind_l == "R":
                hessian[a, b] = levers[l]
            elif kind_k == "R" and kind_l == "T" and k < l:
                hessian[a, b] = 1.0
    rho2 = 0.5 * float(magnitude @ hessian @ magnitude)
    return ChainBounds(
        parameters=tuple(ids), motion_of=motion_of, rotation=rotation, centre=centre, half=half,
        magnitude=magnitude, joint_motion=joint_motion, revolute=revolute, levers=levers,
        rho2=rho2 * FP_MARGIN,
    )


def parameter_hessian_remainder(robot: SerialRobot) -> float:
    """ρ₂ (mm): ‖p(q, δ) − p(q, 0) − J(q) δ‖ ≤ ρ₂ for every pose and every δ in the tolerance box."""
    return chain_bounds(robot).rho2


def rotation_remainder(robot: SerialRobot) -> float:
    """ρ_ω (rad): |angle(R(q, 0)ᵀ R(q, δ)) − ‖Σ_k δ_k u_k(q)‖| ≤ ρ_ω at every pose, δ in the box.

    u_k is the world axis of toleranced rotation k in the nominal chain (the orientation
    Jacobian's column). Proof. Inserting the nominal frames P_k before each rotation,
    R(q, δ) R(q, 0)ᵀ = Π_k exp(δ_k û_k) exactly (rotations about one axis commute, so a motion's
    deviations sum). Let d be the rotation angle metric (bi-invariant) and a_k = δ_k u_k,
    S_m = Σ_{k≤m} a_k. For g(t) = (e^X e^{tY})⁻¹ e^{X+tY} the body velocities are Y and
    A(X + tY) Y with A(Z) = (1 − e^{−ad Z})/ad Z, whose eigenvalues (1 − e^{−iθ})/(iθ) give
    ‖(I − A(Z)) Y‖ ≤ ½ ‖Z‖ ‖Y‖; a rotation by φ moves a vector by at most φ times its length.
    So f(t) = angle(g(t)) obeys f′ ≤ ½ ‖X + tY‖ ‖Y‖ + f ‖Y‖, f(0) = 0, and by Grönwall
    d(e^X e^Y, e^{X+Y}) ≤ ½ e^{‖Y‖} (‖X‖ + ½‖Y‖) ‖Y‖. By right invariance and induction,
    d(Π_k e^{a_k}, e^{S_n}) ≤ Σ_{m≥2} ½ e^{μ_m} (Σ_{k<m} μ_k + ½ μ_m) μ_m with μ_k = max ‖a_k‖, and
    d(I, e^S) = ‖S‖ for ‖S‖ ≤ π. Rounding: a sum of non-negative terms, × :data:`FP_MARGIN`.
    """
    tolerances = robot.tolerances()
    total = 0.0
    before = 0.0
    for motion in chain_motions(robot):
        if motion.kind != "R":
            continue
        mu = sum(max(abs(tolerances[p].lower), abs(tolerances[p].upper))
                 for p in motion.param_ids if p in tolerances)
        if mu and before:  # the first factor alone is its own exponential: no error
            total += 0.5 * float(np.exp(mu)) * (before + 0.5 * mu) * mu
        before += mu
    return total * FP_MARGIN


def frames_before_motions(robot: SerialRobot, q: Array) -> tuple[Array, Array]:
    """Frames before every motion, shape (M, ..., 4, 4), and the nominal tool point (..., 3)."""
    frames = frames_along_chain(robot, q)
    last = frames[-1]
    point = last[..., :3, :3] @ _flange_tool_point(robot) + last[..., :3, 3]
    return np.stack(frames[:-1]), point


# ---- Invariances


def _is_identity(robot: SerialRobot, motion: ElementaryMotion, moving: bool) -> bool:
    """A fixed step of zero nominal value with no tolerance: it changes nothing."""
    return "q" not in motion.params and not moving and motion.nominal(robot) == 0.0


def _leads_the_chain(robot: SerialRobot, motions: list[ElementaryMotion], moving: list[bool],
                     k: int) -> bool:
    """Nothing toleranced before motion ``k`` but steps about its own axis and identities.

    :func:`invariant_joints`' first rule.
    """
    before = k - 1
    while before >= 0 and (motions[before].axis == motions[k].axis
                           or _is_identity(robot, motions[before], moving[before])):
        before -= 1
    return not any(moving[: before + 1])


def invariant_joints(robot: SerialRobot) -> frozenset[int]:
    """0-based joints whose value never changes ‖p(q, δ) − p(q, 0)‖, for any δ in the box.

    Found from the chain's algebra (:func:`robotol.core.serial.kinematics.chain_motions`), never by
    sampling. A motion is an *identity* when its nominal value is 0 and it carries neither a
    joint variable nor a tolerance: it is the identity for the nominal and every deviated chain.

    * **Leading joints.** Write the chain as ``P · C · M(q_j + ε) · S(δ)`` with ``M`` the joint's
      motion (a rotation about or a translation along local axis a) and ε its deviations. If
      every motion of ``C`` is an identity or a motion about/along the same axis a (a rotation
      about a and a translation along a commute with ``M``, so ``C`` moves into ``S``), and no
      motion of ``P`` carries a tolerance, then ``P`` is one rigid transform for the nominal and
      every deviated chain, and the distance is ‖M(ε) C S(δ) − C S(0)‖ for every q_j (and every
      earlier q). This covers joint 1 with standard D-H and any base, a URDF joint 1 whose
      origin has zero roll/pitch/yaw steps between its toleranced offsets and its rotation, and
      the modified convention when α1, β1, a1 are untoleranced.
    * **Trailing joints.** Walking from the tool point back, track what is known of the point
      x carried by the motions after motion k, for every δ in the box: it is the origin, or it
      lies on the line through the origin along a known direction d, or nothing is known. A
      rotation leaves the origin in place and a rotation about d leaves the line in place; an
      untoleranced fixed rotation turns d; a translation along b moves the origin onto the
      line along b, and keeps a line along b; an identity changes nothing. A revolute joint
      whose rotation's axis passes through x (x the origin, or d its axis) leaves both the
      nominal and the deviated point in place, so the error does not depend on it (e.g. the
      tool on the last axis with no tool offset, or a wrist centre).
    """
    motions = chain_motions(robot)
    toleranced = set(robot.tolerances())
    moving = [bool(set(m.param_ids) & toleranced) for m in motions]

    invariant: set[int] = set()
    for k, motion in enumerate(motions):
        if "q" not in motion.params:
            continue
        if _leads_the_chain(robot, motions, moving, k):
            invariant.add(motion.joint)
    point = _flange_tool_point(robot)
    direction: Array | None = None
    state = "origin" if np.all(point == 0.0) else "line"
    if state == "line":
        direction = point / np.linalg.norm(point)
    for k in range(len(motions) - 1, -1, -1):
        motion = motions[k]
        if _is_identity(robot, motions[k], moving[k]):
            continue
        axis = np.zeros(3)
        axis[motion.axis] = 1.0
        on_axis = state == "origin" or (direction is not None and bool(np.all(
            np.abs(np.cross(direction, axis)) == 0.0)))
        if motion.kind == "R":
            if on_axis:
                if "q" in motion.params:
                    invariant.add(motion.joint)
                continue
            if "q" in motion.params or moving[k]:
                break
            assert direction is not None
            direction = elementary_matrices("R", motion.axis, motion.nominal(robot))[:3, :3] @ direction
        else:
            if state == "origin":
                state, direction = "line", axis
            elif not on_axis:
                break
    return frozenset(invariant)


def angle_invariant_joints(robot: SerialRobot) -> frozenset[int]:
    """0-based joints whose value never changes the tool's rotation-error angle, any δ in the box.

    The angle is that of Π_k exp(δ_k û_k) over the toleranced rotations, u_k the nominal world
    axes (:func:`rotation_remainder`). A prismatic joint turns no axis; a revolute joint turns
    only the axes after its rotation, so with no toleranced rotation after it the angle does not
    depend on it; and a leading joint (:func:`invariant_joints`' first rule) turns every axis
    rigidly, which conjugates the product and keeps its angle.
    """
    motions = chain_motions(robot)
    toleranced = set(robot.tolerances())
    moving = [bool(set(m.param_ids) & toleranced) for m in motions]
    turning = [m.kind == "R" and moving[k] for k, m in enumerate(motions)]

    invariant: set[int] = set()
    for k, motion in enumerate(motions):
        if "q" not in motion.params:
            continue
        if motion.kind == "T" or not any(turning[k + 1:]):
            invariant.add(motion.joint)
            continue
        if _leads_the_chain(robot, motions, moving, k):
            invariant.add(motion.joint)
    return frozenset(invariant)


def joint_box(robot: SerialRobot) -> tuple[Array, Array]:
    """Lower and upper joint values of the workspace (``qrange``: qlim, or ±π), rad / mm."""
    lower = np.array([j.qrange[0] for j in robot.joints], dtype=float)
    upper = np.array([j.qrange[1] for j in robot.joints], dtype=float)
    return lower, upper


__all__ = [
    "ChainBounds", "chain_bounds", "parameter_hessian_remainder", "rotation_remainder",
    "frames_before_motions", "invariant_joints", "angle_invariant_joints", "joint_box",
]
