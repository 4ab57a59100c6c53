"""A certificate of the tool point error over the whole joint-range box (issue 16 item 3).

The workspace search (:func:`robotol.core.workspace.search.find_worst_pose`) finds real poses:
a lower bound. :func:`certify_workspace` proves an *upper* bound by branch and bound over
boxes ``Q = q_c ± w`` of joint space, so its verdict is one of

* ``"certified"`` — every box's bound is ≤ r: for every pose in the joint ranges and every
  deviation δ in the continuous tolerance box, ‖p(q, δ) − p(q, 0)‖ ≤ ``upper_bound`` ≤ r;
* ``"fails"`` — a real pose whose exact check (combinations of the grid's corners, exact
  FK: :func:`robotol.core.serial.check.scan_pose`) exceeds r;
* ``"undecided"`` — the budget ran out; ``upper_bound`` is still proven, ``gap`` is its
  distance to the worst pose found.

What each box's bound proves
----------------------------
With ``e(q, δ) = p(q, δ) − p(q, 0)`` and J the parameter Jacobian (serial paper Eq. 2
linearised; constants from :mod:`robotol.core.workspace.chain_bounds`):

1. ‖e(q, δ) − J(q) δ‖ ≤ ρ₂ (second order in the deviations, Hessian × m²).
2. max_δ ‖J(q) δ‖ is attained at a corner δ_s = c + diag(h) s (the norm is convex).
3. For a corner, v_s(q) = J(q) δ_s = a_s + Σ_j t_j b_sj + R with t = q − q_c, a_s =
   J(q_c) δ_s, b_sj = ∂_j J(q_c) δ_s and ‖R‖ ≤ ½ wᵀ Ñ w (Taylor in q, Ñ from the chain).
4. max_{|t_j| ≤ w_j} ‖a + Σ t_j b_j‖² ≤ ‖a‖² + 2 Σ_j w_j |a·b_j| + (Σ_j w_j ‖b_j‖)².

So  UB(Q) = max_s sqrt(‖a_s‖² + 2 Σ_j w_j |a_s·b_sj| + (Σ_j w_j ‖b_sj‖)²) + ½ wᵀÑw + ρ₂
bounds the error over the box; near a maximum a_s·b_sj ≈ 0 and the excess over the
centre's linear worst case is second order in w. A triangle version (‖J c‖ + Σ h_k ‖J_k‖
expanded the same way) screens boxes first and replaces the corners above
:data:`MAX_CORNER_PARAMETERS` toleranced parameters.

Orientation
-----------
With an orientation limit (``max_angle``) the certificate covers the rotation angle too, by
a bound that holds at every pose: each toleranced rotation enters the chain as an
elementary rotation about a fixed axis, so ``R(q, δ) = R(q, 0) · Π_k C_k Rot(δ_k) C_kᵀ``
(``C_k`` the frames before it) and, the rotation angle being a metric on rotations,

    angle(R(q, 0)ᵀ R(q, δ)) ≤ Σ_k |δ_k| ≤ Σ_k max(|lower_k|, |upper_k|)   (at most π).

If that bound is within the limit the orientation is CERTIFIED over the workspace; if a
real pose found by the workspace search turns the tool beyond the limit it FAILS; else it
is UNDECIDED (the bound does not shrink with the boxes: the worst angle found is the
search's, not a proof). ``verdict`` combines both (FAILS if either fails, CERTIFIED only
if both are); ``position_verdict`` and ``angle_verdict`` keep them apart.

Invariant joints (:func:`robotol.core.workspace.chain_bounds.invariant_joints`: joint 1 under a
rotation of the whole arm about the base axis, a wrist joint whose axis carries the tool
point) are fixed at one value, which is exact, not an approximation.

Units: mm and rad (prismatic joints mm).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robotol.core.errors import RoboTolError
from robotol.core.model import RobotStudy, SerialRobot
from robotol.core.optimize.polish import polish_maximum
from robotol.core.progress import ProgressCallback, report
from robotol.core.serial.check import PoseCheck, TooManyCombinations, scan_pose
from robotol.core.serial.kinematics import chain_motions
from robotol.core.workspace.bounds import MAX_CORNER_PARAMETERS
from robotol.core.workspace.box_taylor import BoxBounder, BoxBounds
from robotol.core.workspace.chain_bounds import invariant_joints, joint_box
from robotol.core.workspace.search import find_worst_pose

Array = NDArray[np.float64]

DEFAULT_BUDGET = 200_000
#: A box is settled when its bound is ≤ min(r, (1 + TIGHTNESS) × the worst pose found): the
#: certified bound then lies within this fraction of the worst pose (or at most r).
TIGHTNESS = 0.02
#: Exact corner checks of the polish of the worst pose (before and after the branch and bound).
POLISH_EVALUATIONS = 150


class NothingToVerify(RoboTolError):
    """The robot has no toleranced parameter: there is no error to certify."""


@dataclass(frozen=True)
class WorkspaceCertificate:
    """The verdict of :func:`certify_workspace`.

    Attributes
    ----------
    verdict : {"certified", "fails", "undecided"}
    radius : float
        Permitted sphere radius r, mm.
    upper_bound : float or None
        Proven bound of the error over the joint-range box and the continuous tolerance
        box, mm (None for ``"fails"``: the search stopped at the failing pose).
    worst : PoseCheck
        The largest exact error found at a real pose (``levels`` grid), with its q and
        the deviation combination.
    boxes_examined : int
        Boxes whose bound was computed.
    boxes_to_decide : int
        Boxes examined when the verdict was reached (the rest tightened the bound).
    boxes_left : int
        Boxes not yet decided when the run stopped (0 when certified).
    exceeding : int
        Examined boxes whose centre's linear worst case (corner max) exceeds r.
    gap : float or None
        ``upper_bound − worst.max_distance``, mm.
    fixed_joints : tuple of int
        1-based joints held fixed because the error does not depend on them.
    bound : {"corner_max", "worst_case"}
        The box bound used (corners, or the triangle bound above
        :data:`MAX_CORNER_PARAMETERS` parameters).
    rho2 : float
        The second-order remainder in the deviations included in every box bound, mm.
    seconds : float
    reason : str
        Why the run stopped.
    angle_limit : float or None
        The orientation limit, rad (None: the certificate covers the position only).
    angle_bound : float or None
        Proven bound of the rotation-error angle at every pose and deviation, rad.
    angle_verdict : {"certified", "fails", "undecided"} or None
    worst_angle : PoseCheck or None
        The largest rotation angle found at a real pose (the workspace search's), exact check.
    position_verdict : str
        The verdict of the position alone (``verdict`` without a limit).
    angle_reason : str
        How the orientation verdict was reached (rad; ``""`` without a limit).
    """

    verdict: str
    radius: float
    upper_bound: float | None
    worst: PoseCheck
    boxes_examined: int
    boxes_left: int
    exceeding: int
    gap: float | None
    fixed_joints: tuple[int, ...]
    levels: int
    bound: str
    rho2: float
    seconds: float
    reason: str
    robot: str = ""
    angle_limit: float | None = None
    angle_bound: float | None = None
    angle_verdict: str | None = None
    worst_angle: PoseCheck | None = None
    position_verdict: str = ""
    angle_reason: str = ""
    boxes_to_decide: int = 0

    @property
    def passed(self) -> bool:
        """True only for a certified workspace (a proven bound <= r everywhere, and <= the limit)."""
        return self.verdict == "certified"

    @property
    def failing_q(self) -> tuple[float, ...]:
        """The pose that makes it fail: the position's worst if that fails, else the angle's."""
        if self.worst_angle is not None and self.angle_verdict == "fails" \
                and (self.position_verdict or self.verdict) != "fails":
            return self.worst_angle.q
        return self.worst.q

    def to_dict(self) -> dict[str, object]:
        """Plain JSON data (mm, rad)."""
        return {
            "verdict": self.verdict,
            "radius": self.radius,
            "upper_bound": self.upper_bound,
            "worst": {
                "q": list(self.worst.q),
                "max_distance": self.worst.max_distance,
                "distance": self.worst.max_distance,
                "deviation": dict(self.worst.worst),
                "outside": self.worst.outside,
                "combinations": self.worst.combinations,
            },
            "boxes": self.boxes_examined,
            "boxes_to_decide": self.boxes_to_decide,
            "screened": self.boxes_examined,
            "exceeding": self.exceeding,
            "boxes_left": self.boxes_left,
            "gap": self.gap,
            "fixed_joints": list(self.fixed_joints),
            "levels": self.levels,
            "bound": self.bound,
            "rho2": self.rho2,
            "seconds": self.seconds,
            "reason": self.reason,
            "robot": self.robot,
            "position_verdict": self.position_verdict or self.verdict,
            "angle_limit": self.angle_limit,
            "angle_bound": self.angle_bound,
            "angle_verdict": self.angle_verdict,
            "angle_reason": self.angle_reason,
            "worst_angle": None if self.worst_angle is None else {
                "q": list(self.worst_angle.q), "angle": self.worst_angle.max_angle,
                "deviation": dict(self.worst_angle.worst_angle or {}),
                "outside": self.worst_angle.outside_angle,
                "combinations": self.worst_angle.combinations},
        }


def rotation_bound(robot: SerialRobot) -> float:
    """``Σ_k max(|lower_k|, |upper_k|)`` over the toleranced rotations, at most π, rad.

    Bounds the tool frame's rotation-error angle at every pose and every deviation in the
    tolerance box (see the module docstring).
    """
    tolerances = robot.tolerances()
    total = 0.0
    for motion in chain_motions(robot):
        if motion.kind != "R":
            continue
        for pid in motion.param_ids:
            if pid in tolerances:
                total += max(abs(tolerances[pid].lower), abs(tolerances[pid].upper))
    return min(total, math.pi)


# ---- Branch and bound


def certify_workspace(
    robot: SerialRobot,
    radius: float,
    *,
    levels: int = 3,
    budget: int = DEFAULT_BUDGET,
    time_limit: float | None = None,
    refine: int = POLISH_EVALUATIONS,
    search_samples: int = 20_000,
    seed: int | None = 0,
    progress: ProgressCallback | None = None,
    max_angle: float | None = None,
    tightness: float | None = None,
) -> WorkspaceCertificate:
    """Certify, or refute, ``error ≤ radius`` over the whole joint-range box.

    The verdict, the bound and the box count are a function of the inputs and ``budget``
    only: boxes are examined best first (largest parent bound, ties by creation order) in
    batches of a fixed size, and nothing depends on the clock, except the optional
    ``time_limit``, the user's stop, which says so in ``reason``.

    Parameters
    ----------
    robot : SerialRobot
        With tolerances and joint ranges (``qrange``: qlim, or ±π for a revolute joint).
    radius : float
        Permitted sphere radius r, mm.
    levels : int
        Levels of the exact check reported at the worst pose found (a pose is declared
        failing by its corner combinations, which every grid contains).
    budget : int
        Most boxes to examine.
    time_limit : float, optional
        Seconds after which the user wants the run stopped (None: no limit, the default);
        a stopped run is UNDECIDED and its reason says "stopped after … s".
    refine : int
        Exact corner checks of each polish of the worst pose found
        (:func:`robotol.core.optimize.polish.polish_maximum`).
    search_samples : int
        Poses screened by :func:`robotol.core.workspace.search.find_worst_pose` before the
        branch and bound (0: none). A failing pose it finds decides FAILS at once.
    seed : int or None
        Seed of that search.
    max_angle : float, optional
        Orientation limit, rad: certify the rotation angle too (:func:`rotation_bound`, the
        search's worst angle); None certifies the position only.
    progress : callable, optional
        ``progress(boxes examined, budget) -> bool``; False cancels (:class:`Cancelled`).
    tightness : float, optional
        After CERTIFIED, keep splitting (within ``budget``) the settled boxes whose bound lies
        above (1 + tightness) × the worst pose found, so the stated bound comes within that
        fraction of it; the verdict does not change. None (default): stop at the verdict
        (the bound is then only known to be ≤ r).

    Returns
    -------
    WorkspaceCertificate
    """
    if not radius > 0:
        raise RoboTolError(f"radius must be > 0 mm, got {radius}")
    if int(budget) != budget or budget < 1:
        raise RoboTolError(f"budget must be a positive whole number of boxes, got {budget!r}")
    if time_limit is not None and not time_limit > 0:
        raise RoboTolError(f"time limit must be > 0 s, got {time_limit!r}")
    if not robot.tolerances():
        raise NothingToVerify(f"robot {robot.name!r} has no toleranced parameter: nothing to verify")
    started = time.monotonic()
    lower, upper = joint_box(robot)
    fixed = invariant_joints(robot)
    free = [i for i in range(robot.dof) if i not in fixed and upper[i] > lower[i]]
    centre0 = 0.5 * (lower + upper)
    for i in fixed:
        centre0[i] = min(max(0.0, lower[i]), upper[i])
    half0 = np.zeros(robot.dof)
    half0[free] = 0.5 * (upper[free] - lower[free])
    bounder = BoxBounder(robot, free)
    lo_free, hi_free = lower[free], upper[free]

    best = _exact(robot, centre0, radius)
    angle_found: PoseCheck | None = None
    if search_samples:
        found = find_worst_pose(RobotStudy(robot, radius, max_angle=max_angle), samples=int(search_samples),
                                levels=2, seed=seed,  # cancellable: told as 0 boxes examined
                                progress=None if progress is None else lambda d, t: progress(0, budget))
        position = found.worst if found.worst_distance is None else found.worst_distance
        if position.max_distance > best.max_distance:
            best = position
        angle_found = found.worst_angle
    best = _polish(robot, best, radius, free, lo_free, hi_free, refine)
    failing: PoseCheck | None = best if best.max_distance > radius else None

    pending_c = centre0[None].copy()
    pending_w = half0[None].copy()
    pending_p = np.array([np.inf])
    pending_id = np.array([0], dtype=np.int64)
    settled_c, settled_w = np.zeros((0, robot.dof)), np.zeros((0, robot.dof))
    settled_p, settled_id = np.zeros(0), np.zeros(0, dtype=np.int64)
    next_id = 1
    examined = exceeding = 0
    best_linear = -np.inf
    reason = "every box is settled"
    decided_after = 0
    decided = stopped = False
    report(progress, 0, budget)
    for phase in ("decide", "tighten"):
        if phase == "tighten":
            decided_after = examined
            decided = not stopped and failing is None and not len(pending_p)
            if stopped or failing is not None or len(pending_p) or tightness is None:
                break
            loose = settled_p > (1.0 + tightness) * best.max_distance
            pending_c, pending_w, pending_p, pending_id = (
                settled_c[loose], settled_w[loose], settled_p[loose], settled_id[loose])
            settled_c, settled_w, settled_p, settled_id = (
                settled_c[~loose], settled_w[~loose], settled_p[~loose], settled_id[~loose])
        while len(pending_p) and failing is None:
            if examined >= budget:
                if phase == "decide":
                    reason = f"budget of {budget:,} boxes spent"
                stopped = True
                break
            if time_limit is not None and examined and time.monotonic() - started > time_limit:
                if phase == "decide":
                    reason = f"stopped after {time_limit:g} s (the time limit asked for)"
                stopped = True
                break
            take = min(len(pending_p), bounder.batch_size, budget - examined)
            order = np.lexsort((pending_id, -pending_p))
            idx, rest = order[:take], order[take:]
            c, w, parent, cid = pending_c[idx], pending_w[idx], pending_p[idx], pending_id[idx]
            pending_c, pending_w, pending_p, pending_id = (
                pending_c[rest], pending_w[rest], pending_p[rest], pending_id[rest])
            settle = radius if phase == "decide" else \
                min(radius, (1.0 + (tightness or 0.0)) * best.max_distance)
            result = bounder.evaluate(c, w, threshold=settle)
            upper_c = np.minimum(result.upper, parent)  # the parent's bound covers its halves too
            examined += len(c)
            exceeding += int(np.count_nonzero(result.linear > radius))
            top = int(np.argmax(result.linear))
            if result.linear[top] > best_linear and result.linear[top] > best.max_distance:
                best_linear = float(result.linear[top])
                check = _exact(robot, c[top], radius)
                if check.max_distance > best.max_distance:
                    best = _polish(robot, check, radius, free, lo_free, hi_free, refine)
                if best.max_distance > radius:
                    failing = best
            done = upper_c <= settle
            settled_c = np.concatenate([settled_c, c[done]])
            settled_w = np.concatenate([settled_w, w[done]])
            settled_p = np.concatenate([settled_p, upper_c[done]])
            settled_id = np.concatenate([settled_id, cid[done]])
            open_ = ~done
            if np.any(open_):
                oc, ow, op, os_ = c[open_], w[open_].copy(), upper_c[open_], result.split[open_]
                rows = np.arange(len(oc))
                ow[rows, os_] *= 0.5
                left, right = oc.copy(), oc.copy()
                left[rows, os_] -= ow[rows, os_]
                right[rows, os_] += ow[rows, os_]
                ids = next_id + np.arange(2 * len(oc), dtype=np.int64)
                next_id += 2 * len(oc)
                pending_c = np.concatenate([pending_c, left, right])
                pending_w = np.concatenate([pending_w, ow, ow])
                pending_p = np.concatenate([pending_p, op, op])
                pending_id = np.concatenate([pending_id, ids])
            report(progress, examined, budget)

    best = _polish(robot, best, radius, free, lo_free, hi_free, refine)
    worst = _scan(robot, best.q, radius, levels)
    bound: float | None = max(float(settled_p.max(initial=0.0)), float(pending_p.max(initial=0.0)))
    gap: float | None
    if failing is not None or worst.max_distance > radius:
        verdict, bound, gap = "fails", None, None
        reason = "a pose exceeds r"
    else:
        verdict = "certified" if decided else "undecided"
        assert bound is not None
        gap = bound - worst.max_distance
    orientation = _Orientation.of(robot, max_angle, angle_found, centre0, radius, levels)
    position_verdict = verdict
    verdict = orientation.combined(verdict)
    return WorkspaceCertificate(
        verdict=verdict, radius=float(radius), upper_bound=bound, worst=worst,
        angle_limit=max_angle, angle_bound=orientation.bound, angle_verdict=orientation.verdict,
        worst_angle=orientation.worst, position_verdict=position_verdict, angle_reason=orientation.reason,
        boxes_examined=examined, boxes_to_decide=decided_after, boxes_left=int(len(pending_p)),
        exceeding=exceeding, gap=gap,
        fixed_joints=tuple(sorted(i + 1 for i in fixed)), levels=int(levels),
        bound="corner_max" if bounder.corners else "worst_case", rho2=bounder.bounds.rho2,
        seconds=time.monotonic() - started, reason=reason, robot=robot.name,
    )


@dataclass(frozen=True)
class _Orientation:
    """The orientation part of a certificate (all None without a limit)."""

    verdict: str | None = None
    bound: float | None = None
    worst: PoseCheck | None = None
    reason: str = ""

    @staticmethod
    def of(robot: SerialRobot, limit: float | None, found: PoseCheck | None, centre: Array,
           radius: float, levels: int) -> _Orientation:
        """The orientation verdict: the rotation bound, else the worst angle found at a real pose."""
        if limit is None:
            return _Orientation()
        q = centre if found is None else np.array(found.q)
        worst = _scan(robot, q, radius, levels, max_angle=limit)
        bound = rotation_bound(robot)
        if bound <= limit:
            return _Orientation("certified", bound, worst,
                                f"proven bound {bound:.6g} rad <= limit {limit:.6g} rad")
        if worst.max_angle is not None and worst.max_angle > limit:
            return _Orientation("fails", bound, worst,
                                f"a pose turns the tool by {worst.max_angle:.6g} rad > {limit:.6g} rad")
        return _Orientation("undecided", bound, worst,
                            f"proven bound {bound:.6g} rad above the limit {limit:.6g} rad; worst "
                            f"angle found by the workspace search {worst.max_angle:.6g} rad")

    def combined(self, position: str) -> str:
        """The certificate's verdict from the position's and this one."""
        if self.verdict is None:
            return position
        if "fails" in (position, self.verdict):
            return "fails"
        return "certified" if position == self.verdict == "certified" else "undecided"


def _scan(robot: SerialRobot, q: Array | tuple[float, ...], radius: float, levels: int,
          max_angle: float | None = None) -> PoseCheck:
    """The exact check at ``levels``, or at the corners when ``levels`` exceeds the budget.

    E.g. 3^19 combinations for a 19-parameter arm: the corners (2 levels) decide a failing pose.
    """
    try:
        return scan_pose(robot, q, radius, levels=levels, max_angle=max_angle)
    except TooManyCombinations:
        return scan_pose(robot, q, radius, levels=2, max_angle=max_angle)


def _exact(robot: SerialRobot, q: Array, radius: float) -> PoseCheck:
    """The exact corner check (2 levels, every corner of the tolerance box) at ``q``."""
    return scan_pose(robot, q, radius, levels=2)


def _polish(robot: SerialRobot, best: PoseCheck, radius: float, free: list[int],
            lower: Array, upper: Array, evaluations: int) -> PoseCheck:
    """The exact corner distance polished over the free joints from ``best`` (deterministic)."""
    if not free or evaluations < 1:
        return best
    q0 = np.array(best.q)
    found = [best]

    def distance(x: Array) -> float:
        q = q0.copy()
        q[free] = x
        check = _exact(robot, q, radius)
        if check.max_distance > found[0].max_distance:
            found[0] = check
        return check.max_distance

    polish_maximum(distance, q0[free], lower, upper, max_evaluations=int(evaluations))
    return found[0]


__all__ = ["WorkspaceCertificate", "BoxBounds", "BoxBounder", "NothingToVerify",
           "certify_workspace", "MAX_CORNER_PARAMETERS", "rotation_bound"]
