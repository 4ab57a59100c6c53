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
:class:`robotol.core.workspace.box_arcs.ArcBoxBounder` bounds, for a box of poses, the largest
error at any pose of the box and any deviation in the continuous tolerance box: the linearised
error J(q) δ (serial paper Eq. 2) is multi-affine in (cos q_j, sin q_j), so its norm over the box
is at most its largest value at the vertices of polygons drawn around each joint's arc, taken
at every corner of the tolerance box; the second-order remainder in the deviations ρ₂ is added.
The polygons' excess shrinks with the square of the box, so a few boxes settle a robot whose
worst pose is within a few per cent of r.

Orientation
-----------
With an orientation limit (``max_angle``) the certificate covers the rotation angle too, by
a bound that holds at every pose: each toleranced rotation enters the chain as an
elementary rotation about a fixed axis, so ``R(q, δ) = R(q, 0) · Π_k C_k Rot(δ_k) C_kᵀ``
(``C_k`` the frames before it) and, the rotation angle being a metric on rotations,

    angle(R(q, 0)ᵀ R(q, δ)) ≤ Σ_k |δ_k| ≤ Σ_k max(|lower_k|, |upper_k|)   (at most π).

That bound holds everywhere but lies far above the angle reached, so the angle gets its own
branch and bound: its linearisation ‖Σ_k δ_k u_k(q)‖ (u_k the nominal world axes, the
orientation Jacobian's columns) is multi-affine in (cos q_j, sin q_j) like the position's, so
:class:`ArcBoxBounder` with ``angle=True`` bounds it per box, and
:func:`robotol.core.workspace.chain_bounds.rotation_remainder` bounds the rest (a Grönwall bound
of the product's departure from one exponential). The stated bound is the smaller of the two.
A real pose beyond the limit FAILS; a bound within it CERTIFIES (tightened to 2 % of the worst
angle found); else UNDECIDED with both numbers. ``verdict`` combines both (FAILS if either
fails, CERTIFIED only if both are); ``position_verdict`` and ``angle_verdict`` keep them apart.

Invariant joints (:func:`robotol.core.workspace.chain_bounds.invariant_joints`: joint 1 under a
rotation of the whole arm about the base axis, a wrist joint whose axis carries the tool
point) are fixed at one value, which is exact, not an approximation.

Units: mm and rad (prismatic joints mm).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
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
from robotol.core.workspace.box_arcs import ArcBoxBounder, BoxBounds
from robotol.core.workspace.chain_bounds import angle_invariant_joints, invariant_joints, joint_box
from robotol.core.workspace.search import find_worst_pose

Array = NDArray[np.float64]

DEFAULT_BUDGET = 200_000
#: A box is settled when its bound is ≤ min(r, (1 + TIGHTNESS) × the worst pose found): the
#: certified bound then lies within this fraction of the worst pose (or at most r).
TIGHTNESS = 0.02
#: The work the tightening after CERTIFIED may do (:attr:`BoxBounds.work`, values computed; on this
#: project's 2-core test machine about 15–50 s). Counted, not timed, so the stated bound is the
#: same on every machine; a robot whose boxes are costly (Kinova: 25 parameters, 5 free joints)
#: states a looser bound instead of tightening for hours.
TIGHTENING_WORK = 4_000_000_000
#: Exact corner checks of the polish of the worst pose (before and after the branch and bound).
POLISH_EVALUATIONS = 150
#: Exact corner checks of each of the workspace search's three refinements. The certificate then
#: climbs the linear model from the best of them (cheap) and checks where it ends exactly, so
#: the search stops short of its own default (400): robot A, × 1.080 and × 1.0963 reach the
#: same worst poses with 60 as with 400, at a third of the search's time.
SEARCH_EVALUATIONS = 60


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
    angle_boxes: int = 0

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
            "angle_boxes": self.angle_boxes,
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


class _BoxSearch:
    """Best-first branch and bound of one box bound against a limit (module docstring).

    Boxes are examined largest parent bound first (ties by creation order) in batches of the
    bounder's fixed size, so what is examined is a function of the inputs and the budget only.
    ``run(found, examine)``: ``found()`` is the largest real value found so far; ``examine(q)``
    checks the centre of a batch's box with the largest linear value exactly (when that value
    beats the largest found) and returns True when that reveals a pose beyond the limit.
    """

    def __init__(self, bounder: ArcBoxBounder, centre: Array, half: Array, limit: float, *,
                 budget: int, tightness: float | None, time_limit: float | None, started: float,
                 progress: ProgressCallback | None):
        self.bounder, self.limit, self.budget, self.tightness = bounder, float(limit), int(budget), tightness
        self.time_limit, self.started, self.progress = time_limit, started, progress
        dof = len(centre)
        self.pending_c, self.pending_w = centre[None].copy(), half[None].copy()
        self.pending_p, self.pending_id = np.array([np.inf]), np.array([0], dtype=np.int64)
        self.settled_c, self.settled_w = np.zeros((0, dof)), np.zeros((0, dof))
        self.settled_p, self.settled_id = np.zeros(0), np.zeros(0, dtype=np.int64)
        self.next_id = 1
        self.examined = self.exceeding = self.decided_after = self.work = self.decided_work = 0
        self.decided = self.stopped = self.failed = False
        self.reason = "every box is settled"
        self.tightening_stop = ""

    @property
    def bound(self) -> float:
        """The proven bound over every box examined or pending (mm, or rad for the angle)."""
        return max(float(self.settled_p.max(initial=0.0)), float(self.pending_p.max(initial=0.0)))

    @property
    def left(self) -> int:
        """Boxes not settled when the run stopped."""
        return int(len(self.pending_p))

    def run(self, found: Callable[[], float], examine: Callable[[Array], bool]) -> None:
        """Decide, then (``tightness``) bring the bound within that fraction of ``found()``."""
        report(self.progress, 0, self.budget)
        self._phase(found, examine, deciding=True)
        self.decided_after, self.decided_work = self.examined, self.work
        self.decided = not self.stopped and not self.failed and not len(self.pending_p)
        if not self.decided or self.tightness is None:
            return
        loose = self.settled_p > (1.0 + self.tightness) * found()
        self.pending_c, self.pending_w, self.pending_p, self.pending_id = (
            self.settled_c[loose], self.settled_w[loose], self.settled_p[loose], self.settled_id[loose])
        self.settled_c, self.settled_w, self.settled_p, self.settled_id = (
            self.settled_c[~loose], self.settled_w[~loose], self.settled_p[~loose], self.settled_id[~loose])
        self._phase(found, examine, deciding=False)
        within = self.bound <= (1.0 + self.tightness) * found()
        share = f"{100 * self.tightness:g}%"  # 2%, 0.5%: never rounded to 0%
        how = f"within {share} of" if within else f"more than {share} above"
        self.reason = f"every box is settled; the bound is {how} the worst pose found"
        if self.tightening_stop and not within:
            self.reason += (f" (the tightening stopped after {self.examined - self.decided_after:,} "
                            f"boxes, at {self.tightening_stop})")

    def _stop(self, deciding: bool, reason: str, tightening_stop: str) -> None:
        """Stop the phase: a deciding phase says ``reason``, a tightening one ``tightening_stop``."""
        self.stopped = True
        if deciding:
            self.reason = reason
        else:
            self.tightening_stop = tightening_stop

    def _phase(self, found: Callable[[], float], examine: Callable[[Array], bool], deciding: bool) -> None:
        best_linear = -np.inf
        while len(self.pending_p) and not self.failed:
            if self.examined >= self.budget:
                self._stop(deciding, f"budget of {self.budget:,} boxes spent", "its box budget")
                return
            if not deciding and self.work - self.decided_work >= TIGHTENING_WORK:
                self._stop(deciding, "", "its work limit")
                return
            if self.time_limit is not None and self.examined \
                    and time.monotonic() - self.started > self.time_limit:
                self._stop(deciding, f"stopped after {self.time_limit:g} s (the time limit asked for)",
                           "the time limit asked for")
                return
            take = min(len(self.pending_p), self.bounder.batch_size, self.budget - self.examined)
            order = np.lexsort((self.pending_id, -self.pending_p))
            idx, rest = order[:take], order[take:]
            c, w = self.pending_c[idx], self.pending_w[idx]
            parent, cid = self.pending_p[idx], self.pending_id[idx]
            self.pending_c, self.pending_w, self.pending_p, self.pending_id = (
                self.pending_c[rest], self.pending_w[rest], self.pending_p[rest], self.pending_id[rest])
            settle = self.limit if deciding else min(self.limit, (1.0 + (self.tightness or 0.0)) * found())
            result = self.bounder.evaluate(c, w, threshold=settle)
            self.work += result.work
            upper_c = np.minimum(result.upper, parent)  # the parent's bound covers its halves too
            self.examined += len(c)
            self.exceeding += int(np.count_nonzero(result.linear > self.limit))
            top = int(np.argmax(result.linear))
            if result.linear[top] > best_linear and result.linear[top] > found():
                best_linear = float(result.linear[top])
                self.failed = examine(c[top])
            done = upper_c <= settle
            self.settled_c = np.concatenate([self.settled_c, c[done]])
            self.settled_w = np.concatenate([self.settled_w, w[done]])
            self.settled_p = np.concatenate([self.settled_p, upper_c[done]])
            self.settled_id = np.concatenate([self.settled_id, cid[done]])
            open_ = ~done
            if np.any(open_):
                oc, ow, op, os_ = c[open_], w[open_].copy(), upper_c[open_], result.split[open_]
                rows = np.arange(len(oc))
                ow[rows, os_] *= 0.5
                left, right = oc.copy(), oc.copy()
                left[rows, os_] -= ow[rows, os_]
                right[rows, os_] += ow[rows, os_]
                ids = self.next_id + np.arange(2 * len(oc), dtype=np.int64)
                self.next_id += 2 * len(oc)
                self.pending_c = np.concatenate([self.pending_c, left, right])
                self.pending_w = np.concatenate([self.pending_w, ow, ow])
                self.pending_p = np.concatenate([self.pending_p, op, op])
                self.pending_id = np.concatenate([self.pending_id, ids])
            report(self.progress, self.examined, self.budget)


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
    tightness: float | None = TIGHTNESS,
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
        After CERTIFIED, keep splitting (within ``budget`` and :data:`TIGHTENING_WORK`) the settled
        boxes whose bound lies above (1 + tightness) × the worst pose found, so the stated bound
        comes within that fraction of it; the verdict does not change. Default :data:`TIGHTNESS`
        (2 %); None stops at the verdict (the bound is then only known to be ≤ r).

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
    fixed = invariant_joints(robot)
    lower, upper, free, centre0, half0 = _root_box(robot, fixed)
    bounder = ArcBoxBounder(robot, free)
    lo_free, hi_free = lower[free], upper[free]

    best = _exact(robot, centre0, radius)
    angle_found: PoseCheck | None = None
    if search_samples:
        found = find_worst_pose(RobotStudy(robot, radius, max_angle=max_angle), samples=int(search_samples),
                                levels=2, seed=seed, max_evaluations=SEARCH_EVALUATIONS,
                                # cancellable: told as 0 boxes examined
                                progress=None if progress is None else lambda d, t: progress(0, budget))
        position = found.worst if found.worst_distance is None else found.worst_distance
        if position.max_distance > best.max_distance:
            best = position
        angle_found = found.worst_angle
    best = _polish(robot, best, radius, free, lo_free, hi_free, refine, bounder)
    failing: PoseCheck | None = best if best.max_distance > radius else None

    def examine(centre: Array) -> bool:
        nonlocal best
        check = _exact(robot, centre, radius)
        if check.max_distance > best.max_distance:
            best = _polish(robot, check, radius, free, lo_free, hi_free, refine, bounder)
        return best.max_distance > radius

    boxes = _BoxSearch(bounder, centre0, half0, radius, budget=budget, tightness=tightness,
                       time_limit=time_limit, started=started, progress=progress)
    if failing is None:
        boxes.run(lambda: best.max_distance, examine)
    failing = failing or (best if boxes.failed else None)
    reason = boxes.reason
    best = _polish(robot, best, radius, free, lo_free, hi_free, refine, bounder)
    worst = _scan(robot, best.q, radius, levels)
    bound: float | None = boxes.bound
    gap: float | None
    if failing is not None or worst.max_distance > radius:
        verdict, bound, gap = "fails", None, None
        reason = "a pose exceeds r"
    else:
        verdict = "certified" if boxes.decided else "undecided"
        assert bound is not None
        gap = bound - worst.max_distance
    orientation = _Orientation.of(robot, max_angle, angle_found, centre0, radius, levels,
                                  budget=budget, tightness=tightness, time_limit=time_limit,
                                  progress=progress, refine=refine)
    position_verdict = verdict
    verdict = orientation.combined(verdict)
    return WorkspaceCertificate(
        verdict=verdict, radius=float(radius), upper_bound=bound, worst=worst,
        angle_limit=max_angle, angle_bound=orientation.bound, angle_verdict=orientation.verdict,
        worst_angle=orientation.worst, position_verdict=position_verdict, angle_reason=orientation.reason,
        boxes_examined=boxes.examined, boxes_to_decide=boxes.decided_after, boxes_left=boxes.left,
        exceeding=boxes.exceeding, gap=gap, angle_boxes=orientation.boxes,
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
    boxes: int = 0

    @staticmethod
    def of(robot: SerialRobot, limit: float | None, found: PoseCheck | None, centre: Array,
           radius: float, levels: int, *, budget: int, tightness: float | None,
           time_limit: float | None, progress: ProgressCallback | None, refine: int) -> _Orientation:
        """The orientation verdict: a branch and bound of the angle (box_arcs, ``angle=True``).

        The proven bound is the smaller of the boxes' and :func:`rotation_bound`'s; the worst
        angle is the search's pose polished on the linear angle, checked exactly.
        """
        if limit is None:
            return _Orientation()
        started = time.monotonic()
        fixed = angle_invariant_joints(robot)
        lower, upper, free, centre0, half0 = _root_box(robot, fixed)
        bounder = ArcBoxBounder(robot, free, angle=True)
        q = centre if found is None else np.array(found.q)
        best = _polish(robot, _exact(robot, q, radius, limit), radius, free, lower[free], upper[free],
                       refine, bounder, limit)

        def examine(q_box: Array) -> bool:
            nonlocal best
            check = _exact(robot, q_box, radius, limit)
            if _value(check, limit) > _value(best, limit):
                best = _polish(robot, check, radius, free, lower[free], upper[free], refine, bounder, limit)
            return _value(best, limit) > limit

        boxes = _BoxSearch(bounder, centre0, half0, limit, budget=budget, tightness=tightness,
                           time_limit=time_limit, started=started, progress=progress)
        if _value(best, limit) <= limit:
            boxes.run(lambda: _value(best, limit), examine)
        worst = _scan(robot, best.q, radius, levels, max_angle=limit)
        angle = _value(worst, limit)
        bound = min(boxes.bound, rotation_bound(robot))
        if angle > limit or boxes.failed:
            return _Orientation("fails", bound, worst, f"a pose turns the tool by {angle:.6g} rad > "
                                f"{limit:.6g} rad", boxes.examined)
        if bound <= limit:
            return _Orientation("certified", bound, worst, f"proven bound {bound:.6g} rad <= limit "
                                f"{limit:.6g} rad; worst angle found {angle:.6g} rad", boxes.examined)
        return _Orientation("undecided", bound, worst,
                            f"proven bound {bound:.6g} rad above the limit {limit:.6g} rad; worst "
                            f"angle found {angle:.6g} rad ({boxes.reason})", boxes.examined)

    def combined(self, position: str) -> str:
        """The certificate's verdict from the position's and this one."""
        if self.verdict is None:
            return position
        if "fails" in (position, self.verdict):
            return "fails"
        return "certified" if position == self.verdict == "certified" else "undecided"


def _root_box(robot: SerialRobot, fixed: frozenset[int]) -> tuple[Array, Array, list[int], Array, Array]:
    """The joint ranges, the free joints and the first box (centre, half-widths) of the search.

    A joint in ``fixed`` (the error does not depend on it) gets width 0, held at 0 where its
    range allows.
    """
    lower, upper = joint_box(robot)
    free = [i for i in range(robot.dof) if i not in fixed and upper[i] > lower[i]]
    centre = 0.5 * (lower + upper)
    for i in fixed:
        centre[i] = min(max(0.0, lower[i]), upper[i])
    half = np.zeros(robot.dof)
    half[free] = 0.5 * (upper[free] - lower[free])
    return lower, upper, free, centre, half


def _scan(robot: SerialRobot, q: Array | tuple[float, ...], radius: float, levels: int,
          max_angle: float | None = None) -> PoseCheck:
    """The exact check at ``levels``, or at the corners when ``levels`` exceeds the budget.

    E.g. 3^19 combinations for a 19-parameter arm: the corners (2 levels) decide a failing pose.
    """
    try:
        return scan_pose(robot, q, radius, levels=levels, max_angle=max_angle)
    except TooManyCombinations:
        return scan_pose(robot, q, radius, levels=2, max_angle=max_angle)


def _exact(robot: SerialRobot, q: Array, radius: float, max_angle: float | None = None) -> PoseCheck:
    """The exact corner check (2 levels, every corner of the tolerance box) at ``q``."""
    return scan_pose(robot, q, radius, levels=2, max_angle=max_angle)


def _value(check: PoseCheck, max_angle: float | None) -> float:
    """What a search maximises: the distance (mm), or with an angle limit the angle (rad)."""
    if max_angle is None:
        return check.max_distance
    return 0.0 if check.max_angle is None else float(check.max_angle)


def _polish(robot: SerialRobot, best: PoseCheck, radius: float, free: list[int],
            lower: Array, upper: Array, evaluations: int, bounder: ArcBoxBounder,
            max_angle: float | None = None) -> PoseCheck:
    """``best`` moved uphill over the free joints, deterministic.

    The polisher climbs the linear model's corner maximum (cheap: one Jacobian per step; the
    angle's model with ``max_angle``) from ``best``; the pose it reaches gets the exact corner
    check, which is kept if it is larger. The exact check, not the model, decides every
    reported value.
    """
    if not free or evaluations < 1:
        return best
    q0 = np.array(best.q)

    def linear(x: Array) -> float:
        q = q0.copy()
        q[free] = x
        return float(bounder.corner_maximum(q[None])[0])

    polished = polish_maximum(linear, q0[free], lower, upper, max_evaluations=int(evaluations))
    q = q0.copy()
    q[free] = polished.x
    check = _exact(robot, q, radius, max_angle)
    return check if _value(check, max_angle) > _value(best, max_angle) else best


__all__ = ["WorkspaceCertificate", "BoxBounds", "ArcBoxBounder", "NothingToVerify",
           "certify_workspace", "MAX_CORNER_PARAMETERS", "rotation_bound"]
