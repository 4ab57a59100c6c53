"""Auto-fix of a failing tolerance set (serial paper Eq. 7, Fig. 2, §VI.IV).

While any combination lies outside r at any survey pose, narrow: each link
interval is divided into m = ``divisions`` equal parts and at its j-th
narrowing one part comes off each end (width · (m − 2j)/m, Eq. 7). Each step
narrows the loosest link tolerance, together with every other link tolerance
within one of the loosest one's divisions of it (so once the loose ones come
down to the level of the rest, they are narrowed together, as §III.II asks);
a tolerance whose next step would cross its tightest bound stays where it is.
Joint tolerances (encoder resolutions) are kept unless no link tolerance can be
narrowed any more; then the loosest joint moves to the next finer encoder
resolution (or, without encoders, is narrowed by Eq. 7 too). Every step is an
exact re-check. With ``loosen=True`` a passing set is then loosened by a common
factor, found by bisection, until its exact worst case lies within 0.5 % below
r (joint tolerances stay put when encoder resolutions are set).

With an orientation limit (``study.max_angle``) a set fails when a combination lies
outside r or turns the tool frame by more than the limit. A step while some pose fails on
the distance narrows as above; a step while the poses fail on the angle only narrows the
link tolerances ranked by their one-at-a-time rotation angle at the failing poses
(:func:`robotol.core.serial.contributions.angle_one_at_a_time`): the largest, with every other one
within one Eq. 7 step of it; lengths do not turn the tool and are left alone. When no link
can turn it any less, the joint of the largest angle contribution moves to the next finer
encoder resolution (or takes an Eq. 7 step). The loosening keeps both limits: it stops
within 0.5 % below ``(1 - margin)·r`` or ``(1 - margin)·max_angle``, whichever comes first.

Units: mm and rad; tolerances are half-widths ``h`` (``±h``) unless named widths.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

from robotol.core.allocation.cost import DEFAULT_SETTINGS, cost_of, parameter_size, reference_length
from robotol.core.allocation.problem import (
    FIT_MAXITER,
    AllocationError,
    check_tolerances,
    encoder_resolution,
    fit_factor,
    parameter_bounds,
)
from robotol.core.model import (
    AllocationSettings,
    RobotStudy,
    SerialRobot,
    Tolerance,
    is_angular,
    parse_parameter_id,
    tolerances_to_dict,
)
from robotol.core.progress import ProgressCallback, report, wrap_progress
from robotol.core.serial.check import DEFAULT_MAX_COMBINATIONS, CheckResult
from robotol.core.serial.contributions import angle_contributions_over_poses

#: The loosening stops when the exact worst case is within this fraction below r.
LOOSEN_REL = 0.005
_SAME = 1e-3  # two encoder resolutions closer than this (relative) count as equal


# ---- Results


@dataclass(frozen=True)
class AutofixStep:
    """One exact re-check of the auto-fix.

    Attributes
    ----------
    index : int
        0 for the start, then 1, 2, …
    action : {"start", "narrow", "loosen"}
    changed : tuple of str
        Parameters changed by this step.
    tolerances : dict of str to Tolerance
        The whole set checked at this step.
    max_distance : float
        Exact worst case over all survey poses, mm.
    outside : int
        Combinations outside r, over all poses.
    passed : bool
    cost : float
    note : str
    max_angle : float or None
        Exact largest rotation-error angle over all survey poses, rad (None without a limit).
    """

    index: int
    action: str
    changed: tuple[str, ...]
    tolerances: dict[str, Tolerance]
    max_distance: float
    outside: int
    passed: bool
    cost: float = math.nan
    note: str = ""
    max_angle: float | None = None

    def to_dict(self) -> dict[str, object]:
        """Plain data of this step (JSON types): action, changed ids, tolerances (mm, rad), distances (mm)."""
        return {
            "index": self.index, "action": self.action, "changed": list(self.changed),
            "tolerances": tolerances_to_dict(self.tolerances), "max_distance": self.max_distance,
            "outside": self.outside, "passed": self.passed, "cost": self.cost, "note": self.note,
            "max_angle": self.max_angle,
        }


@dataclass(frozen=True)
class AutofixResult:
    """The auto-fix (Eq. 7, Fig. 2) and the optional economical loosening.

    Attributes
    ----------
    robot : SerialRobot
        The final set on the study's robot.
    steps : tuple of AutofixStep
    check : CheckResult
        Exact check of the final set.
    cost_before, cost_after : float
    passed : bool
        True when the final set has every combination inside r.
    message : str
        Why the auto-fix stopped.
    """

    robot: SerialRobot
    steps: tuple[AutofixStep, ...]
    check: CheckResult
    cost_before: float
    cost_after: float
    passed: bool = True
    message: str = ""

    @property
    def tolerances(self) -> dict[str, Tolerance]:
        """The final tolerances by parameter id (mm or rad)."""
        return self.robot.tolerances()

    def to_dict(self) -> dict[str, object]:
        """``robotol autofix --json``."""
        return {
            "tolerances": tolerances_to_dict(self.tolerances),
            "check": self.check.to_dict(),
            "cost": self.cost_after,
            "cost_before": self.cost_before,
            "cost_after": self.cost_after,
            "passed": self.passed,
            "message": self.message,
            "max_distance": self.check.max_distance,
            "max_angle": self.check.max_angle,
            "angle_limit": self.check.angle_limit,
            "steps": [s.to_dict() for s in self.steps],
        }


# ---- Public API


def autofix(
    study: RobotStudy,
    settings: AllocationSettings = DEFAULT_SETTINGS,
    *,
    levels: int = 3,
    loosen: bool = True,
    margin: float = 0.0,
    narrow_by: Literal["absolute", "relative"] = "absolute",
    max_combinations: int = DEFAULT_MAX_COMBINATIONS,
    progress: ProgressCallback | None = None,
) -> AutofixResult:
    """Narrow a failing set until the combined exact check passes, then loosen it (Eq. 7, Fig. 2).

    Parameters
    ----------
    study : RobotStudy
        The robot with the tolerances to fix, r and the survey poses.
    settings : AllocationSettings
        ``divisions`` (m of Eq. 7), ``bounds`` (a tolerance never goes below its
        tightest bound), ``encoder_counts`` (joint resolutions), cost model.
    levels : int
        Levels per parameter of each exact re-check.
    loosen : bool
        After passing, loosen by a common factor to just inside r (within 0.5 %).
    margin : float
        Loosen only to just inside ``(1 - margin) · r`` (and ``(1 - margin) · max_angle``
        with an orientation limit): the share kept in reserve (0 to 0.5; 0 = up to r).
    narrow_by : {"absolute", "relative"}
        Which tolerance counts as the loosest: the largest half-width (an angle
        counted as the arc it sweeps at the robot's reference length), or the
        largest half-width relative to the parameter's size.
    max_combinations : int
        Budget of the exact check per pose.
    progress : callable, optional
        ``progress(done, total) -> bool``; False raises ``core.Cancelled``.

    Returns
    -------
    AutofixResult
        ``passed`` False (with ``message``) when every tolerance is at its tightest
        bound and combinations still lie outside r.
    """
    if narrow_by not in ("absolute", "relative"):
        raise ValueError(f"narrow_by must be 'absolute' or 'relative', got {narrow_by!r}")
    if not study.poses:
        raise AllocationError(f"robot {study.robot.name!r} has no survey poses to check")
    if not study.robot.tolerances():
        raise AllocationError(f"robot {study.robot.name!r} has no tolerances to fix; allocate first")
    if isinstance(margin, bool) or not isinstance(margin, (int, float)) or not 0.0 <= margin <= 0.5:
        raise AllocationError(f"the loosening margin must be between 0 and 0.5 of r, got {margin!r}")
    run = _AutofixRun(study, settings, levels=levels, loosen=loosen, narrow_by=narrow_by,
                      max_combinations=max_combinations, progress=progress, margin=float(margin))
    check = run.recheck("start", ())
    message = ""
    while not check.passed:
        chosen, note = run.narrow(check)
        if not chosen:
            message = run.stuck_message()
            break
        check = run.recheck("narrow", chosen, note)
    final_check = check
    angle = _angle_phrase(study.max_angle, margin)
    if check.passed and loosen:
        final_check = run.loosen(check)
        target = "" if margin == 0 else f", kept {100 * margin:g} % of r in reserve"
        message = (f"passes; loosened by a common factor to {final_check.max_distance:.6g} mm "
                   f"(r = {study.radius:g} mm{target}){angle(final_check)}")
    elif check.passed:
        message = (f"passes with {final_check.max_distance:.6g} mm (r = {study.radius:g} mm)"
                   f"{angle(final_check)}")
    report(progress, 1000, 1000)
    return run.result(final_check, message)


# ---- Private API


def _angle_phrase(limit: float | None, margin: float) -> Callable[[CheckResult], str]:
    """``", 0.0061 rad (limit 0.0077 rad)"`` for a check, or ``""`` without a limit."""
    def phrase(check: CheckResult) -> str:
        if limit is None or check.max_angle is None:
            return ""
        kept = "" if margin == 0 else f", kept {100 * margin:g} % in reserve"
        return f", {check.max_angle:.6g} rad (limit {limit:.6g} rad{kept})"
    return phrase


class _AutofixRun:
    """The working set of one auto-fix and its steps: narrow (Eq. 7), then loosen.

    ``current`` is the set being fixed, ``steps_of[pid]`` the number j of Eq. 7
    narrowings applied to ``pid`` so far, ``steps`` the record of every exact re-check.
    """

    def __init__(
        self,
        study: RobotStudy,
        settings: AllocationSettings,
        *,
        levels: int,
        loosen: bool,
        narrow_by: Literal["absolute", "relative"],
        max_combinations: int,
        progress: ProgressCallback | None,
        margin: float = 0.0,
    ) -> None:
        self.study, self.settings = study, settings
        self.levels, self.max_combinations, self.progress = levels, max_combinations, progress
        self.narrow_by = narrow_by
        self.robot = robot = study.robot
        self.original = original = robot.tolerances()
        self.m = settings.divisions
        self.length = reference_length(robot)
        self.link_ids = [pid for pid in original if parse_parameter_id(pid)[0] != "q"]
        self.joint_ids = [pid for pid in original if parse_parameter_id(pid)[0] == "q"]
        self.bounds = {pid: parameter_bounds(robot, pid, settings) for pid in original}
        self.encoders = sorted({encoder_resolution(n) for n in settings.encoder_counts})
        self.steps_of = {pid: 0 for pid in original}
        self.max_steps = (self.m - 1) // 2
        narrow_budget = sum(self.max_steps for _ in original) + len(self.joint_ids) * len(self.encoders)
        self.total = narrow_budget + (FIT_MAXITER if loosen else 0) + 1
        self.done = 0
        #: The loosening stops just inside this worst case, mm (r less the margin kept).
        self.loosen_to = study.radius * (1.0 - margin)
        #: ... and just inside this rotation angle, rad (None without an orientation limit).
        self.angle_to = None if study.max_angle is None else study.max_angle * (1.0 - margin)
        self.current: dict[str, Tolerance] = dict(original)
        self.steps: list[AutofixStep] = []

    # -- exact re-checks and their record

    def check(self, tolerances: dict[str, Tolerance]) -> CheckResult:
        """Exact check of ``tolerances`` at r, as the next of ``total`` progress phases."""
        done = self.done
        self.done = done + 1
        return check_tolerances(
            self.study, tolerances, levels=self.levels, max_combinations=self.max_combinations,
            progress=wrap_progress(self.progress, done / self.total, (done + 1) / self.total))

    def record(self, action: str, changed: Sequence[str], tolerances: dict[str, Tolerance],
               check: CheckResult, note: str = "") -> None:
        self.steps.append(AutofixStep(
            index=len(self.steps), action=action, changed=tuple(changed), tolerances=dict(tolerances),
            max_distance=check.max_distance, outside=check.outside, passed=check.passed,
            cost=cost_of(self.robot, tolerances, self.settings), note=note, max_angle=check.max_angle))

    def recheck(self, action: str, changed: Sequence[str], note: str = "") -> CheckResult:
        """Check the current set and record it as one step."""
        check = self.check(self.current)
        self.record(action, changed, self.current, check, note)
        return check

    # -- narrowing (Eq. 7)

    def measure(self, pid: str, tol: Tolerance) -> float:
        """How loose ``tol`` is, mm (or relative).

        Its half-width (an angle as the arc at the reference length), divided by
        the parameter's size when narrowing by relative size.
        """
        scale = self.length if is_angular(self.robot, pid) else 1.0
        if self.narrow_by == "relative":
            return tol.half_width * scale / parameter_size(self.robot, pid)
        return tol.half_width * scale

    def narrowed(self, pid: str, j: int) -> Tolerance:
        """The original interval of ``pid`` after j Eq. 7 narrowings: w0·j/m off each end."""
        tol0 = self.original[pid]
        cut = tol0.width / self.m * j
        return Tolerance(tol0.lower + cut, tol0.upper - cut)

    def can_narrow(self, pid: str) -> bool:
        j = self.steps_of[pid] + 1
        return j <= self.max_steps and self.narrowed(pid, j).half_width >= self.bounds[pid][0] * (1 - 1e-12)

    def narrow_by_eq7(self, pid: str) -> None:
        self.steps_of[pid] += 1
        self.current[pid] = self.narrowed(pid, self.steps_of[pid])

    def narrow(self, check: CheckResult | None = None) -> tuple[list[str], str]:
        """One narrowing step: the loosest links, else the loosest joint; ``([], "")`` if none can.

        When ``check`` fails on the angle only, the links and joints that turn the tool most.
        """
        if check is not None and self.fails_on_angle_only(check):
            return self.narrow_for_angle(check)
        chosen = self.narrow_links()
        if chosen:
            return chosen, f"Eq. 7 step on {', '.join(chosen)} (m = {self.m})"
        return self.narrow_joint()

    def narrow_links(self) -> list[str]:
        """Eq. 7 step on the loosest link tolerance and every one within a division of it."""
        candidates = [pid for pid in self.link_ids if self.can_narrow(pid)]
        if not candidates:
            return []
        current = self.current
        loosest = max(candidates, key=lambda p: self.measure(p, current[p]))
        level = self.measure(loosest, current[loosest])
        # One Eq. 7 step takes a division w0/m off each end: the half-width drops by w0/m.
        division = self.measure(loosest, Tolerance.symmetric(self.original[loosest].width / self.m))
        chosen = [p for p in candidates if self.measure(p, current[p]) >= level - division * (1 - 1e-9)]
        for pid in chosen:
            self.narrow_by_eq7(pid)
        return chosen

    def narrow_joint(self) -> tuple[list[str], str]:
        """Narrow the loosest joint: next finer encoder resolution, or an Eq. 7 step."""
        current = self.current
        if self.encoders:
            options: list[tuple[float, str, float]] = []
            for pid in self.joint_ids:
                half = current[pid].half_width
                finer = [e for e in self.encoders if e < half * (1 - _SAME) and e >= self.bounds[pid][0]]
                if finer:
                    options.append((half, pid, max(finer)))
            if not options:
                return [], ""
            _, pid, new = max(options)
            current[pid] = Tolerance.symmetric(new)
            return [pid], f"{pid} to the next finer encoder resolution ±{new:.6g} rad"
        candidates = [pid for pid in self.joint_ids if self.can_narrow(pid)]
        if not candidates:
            return [], ""
        pid = max(candidates, key=lambda p: current[p].half_width)
        self.narrow_by_eq7(pid)
        return [pid], f"Eq. 7 step on {pid} (m = {self.m}): the links cannot be narrowed further"

    # -- narrowing for the orientation limit

    @staticmethod
    def fails_on_angle_only(check: CheckResult) -> bool:
        """True when no pose has a combination outside r but some turn beyond the angle limit."""
        return (check.angle_limit is not None and bool(check.outside_angle)
                and all(p.max_distance <= p.radius for p in check.poses))

    def angle_contributions(self, check: CheckResult, ids: Sequence[str]) -> dict[str, float]:
        """One-at-a-time rotation angle of each of ``ids`` at its current tolerance, rad.

        The largest over the poses failing on the angle.
        """
        poses = [p.q for p in check.poses if p.outside_angle]
        robot = self.robot.with_tolerances(self.current, clear=True)
        values = angle_contributions_over_poses(robot, poses, list(ids))
        return dict(zip(ids, map(float, values), strict=True))

    def narrow_for_angle(self, check: CheckResult) -> tuple[list[str], str]:
        """Eq. 7 step on the links that turn the tool most, else the joint that does."""
        links = [pid for pid in self.link_ids if self.can_narrow(pid)]
        turning = {p: v for p, v in self.angle_contributions(check, links).items() if v > 0.0}
        if turning:
            top = max(turning, key=lambda p: turning[p])
            # one Eq. 7 step takes w0/m off the half-width: the top's angle drops about in proportion
            drop = turning[top] * (self.original[top].width / self.m) / self.current[top].half_width
            chosen = [p for p in links if turning.get(p, 0.0) >= turning[top] - drop * (1 - 1e-9)]
            for pid in chosen:
                self.narrow_by_eq7(pid)
            return chosen, (f"Eq. 7 step on {', '.join(chosen)} (m = {self.m}): the largest "
                            "rotation-angle contribution")
        return self.narrow_joint_for_angle(check)

    def narrow_joint_for_angle(self, check: CheckResult) -> tuple[list[str], str]:
        """The joint of the largest angle contribution: next finer encoder resolution, or Eq. 7."""
        current = self.current
        if self.encoders:
            finer = {pid: [e for e in self.encoders
                           if e < current[pid].half_width * (1 - _SAME) and e >= self.bounds[pid][0]]
                     for pid in self.joint_ids}
            movable = [pid for pid in self.joint_ids if finer[pid]]
        else:
            movable = [pid for pid in self.joint_ids if self.can_narrow(pid)]
        turning = {p: v for p, v in self.angle_contributions(check, movable).items() if v > 0.0}
        if not turning:
            return [], ""
        pid = max(turning, key=lambda p: turning[p])
        if self.encoders:
            new = max(finer[pid])
            current[pid] = Tolerance.symmetric(new)
            return [pid], (f"{pid} to the next finer encoder resolution ±{new:.6g} rad: the largest "
                           "rotation-angle contribution")
        self.narrow_by_eq7(pid)
        return [pid], f"Eq. 7 step on {pid} (m = {self.m}): the largest rotation-angle contribution"

    def stuck_message(self) -> str:
        at_bound = ", ".join(sorted(self.original))
        limit = "" if self.study.max_angle is None else \
            f" and within the orientation limit {self.study.max_angle:.6g} rad"
        return (f"cannot bring every combination inside r = {self.study.radius:g} mm{limit}: the "
                f"tolerances ({at_bound}) cannot be narrowed further without crossing their tightest "
                f"bounds; loosen r{'' if not limit else ', the limit'} or the bounds")

    # -- loosening by a common factor

    def loosen(self, check: CheckResult) -> CheckResult:
        """Loosen the passing current set by the largest common factor whose exact check passes.

        Joint tolerances stay put when encoder resolutions are set; each tolerance stops at
        its loosest bound. Returns the check of the new current set.
        """
        free = [pid for pid in self.current if not (self.encoders and pid in self.joint_ids)]
        base = dict(self.current)
        f_max = max((self.bounds[p][1] / base[p].half_width for p in free), default=1.0)
        if not (free and f_max > 1.0) or self.value(check) > self.loosen_to:
            return check
        evaluate = functools.partial(self._loosening_trial, base, free)
        f_best, _, final_check = fit_factor(evaluate, self.loosen_to, 1.0, self.value(check), check,
                                            f_max=f_max, rel=LOOSEN_REL)
        self.current = self.loosened(base, free, f_best)
        return final_check

    def loosened(self, base: dict[str, Tolerance], free: Sequence[str], f: float) -> dict[str, Tolerance]:
        """``base`` with every ``free`` tolerance scaled by ``f``, capped at its loosest bound."""
        out = dict(base)
        for pid in free:
            out[pid] = base[pid].scaled(min(f, self.bounds[pid][1] / base[pid].half_width))
        return out

    def _loosening_trial(self, base: dict[str, Tolerance], free: Sequence[str], f: float
                         ) -> tuple[float, bool, CheckResult]:
        tols = self.loosened(base, free, f)
        result = self.check(tols)
        self.record("loosen", free, tols, result, f"common factor {f:.6g}")
        return self.value(result), result.passed and self.value(result) <= self.loosen_to, result

    def value(self, check: CheckResult) -> float:
        """What the loosening drives to ``loosen_to``, mm.

        The distance, or with an angle limit ``max(distance, angle · loosen_to / angle_to)``
        (the worse figure against its target).
        """
        if self.angle_to is None or check.max_angle is None:
            return check.max_distance
        return max(check.max_distance, check.max_angle * self.loosen_to / self.angle_to)

    def result(self, final_check: CheckResult, message: str) -> AutofixResult:
        robot, settings = self.robot, self.settings
        return AutofixResult(
            robot=robot.with_tolerances(self.current, clear=True), steps=tuple(self.steps),
            check=final_check, cost_before=cost_of(robot, self.original, settings),
            cost_after=cost_of(robot, self.current, settings), passed=final_check.passed,
            message=message,
        )


__all__ = ["LOOSEN_REL", "AutofixResult", "AutofixStep", "autofix"]
