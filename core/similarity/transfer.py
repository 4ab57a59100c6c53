"""Similarity transfer of tolerances within a robot family (serial paper §IV, §V, §VI.II–III).

A *sample* robot whose tolerances are solved (allocated and proved) hands its
tolerances to a *target* robot of the same structure:

* **Problem 1** (§IV.II, Eqs. 10–11): the two robots are similar (every length
  of the sample is ``k`` times the target's, Eq. 8) and the accuracies scale
  alike (``k_r = r_A / r_B = k``, Eq. 9). Length tolerances are divided by
  ``k``; angles (joint tolerances, twist/offset tolerances) are kept.
* **Problem 2** (§IV.II, Eqs. 12–16): similar, but ``k_r ≠ k``. An
  intermediate robot B of the target's size with ``r_B = r_A / k`` is solved by
  Problem 1; with ``m`` a common divisor of ``r_B`` and ``r_B'``,
  ``i1 = r_B / m`` and ``i2 = r_B' / m`` (Eq. 13), the tolerances of B are
  scaled by ``i2 / i1`` (Eqs. 15–16).
* **Problem 3** (§V, Eqs. 17–21): same structure, not similar. Phase 1 builds
  the intermediate robot C — the target's dimensions, each length tolerance
  keeping the sample's tolerance-to-length ratio (Eq. 17), the sample's joint
  tolerances — and finds ``r_C`` by the exact check at the target's survey
  poses, rounded up to a step. Phase 2 scales C to the target's radius by
  ``i2 / i1`` with ``i1 = r_C / m``, ``i2 = r_D / m`` (Eqs. 18–21).

Every transfer ends with the exact check of the result at the target's survey
poses; where it fails, the auto-fix of :mod:`robotol.core.allocation.first_allocation` narrows the
tolerances. The result carries the whole working (ratios, ``m``, ``i1``,
``i2``, every intermediate robot's tolerances and check) for display.

Tolerances are deviations (:class:`robotol.core.model.Tolerance`); scaling a tolerance
scales both deviations, which keeps the split between the two sides (the
paper's "distribute the deviation on two sides according to the sample").

Rules of this module where the paper is silent or mixes readings
-----------------------------------------------------------------
* Which tolerances scale with size (Eqs. 11 and 17): every tolerance measured
  in mm (``d``, ``a``, the ``q`` of a prismatic joint); tolerances in rad
  (``q`` of a revolute joint, ``theta``, ``alpha``, ``beta``) do not change
  with size. A length tolerance on a parameter whose nominal is 0 (so Eq. 17
  has no ratio) is scaled by the mean dimensional ratio.
* Which tolerances scale with accuracy (Eqs. 15–16, 20–21): geometric
  tolerances (``theta``, ``d``, ``a``, ``alpha``, ``beta``) always follow
  ``i2 / i1`` (Eq. 15 / 20). The joint variables ``q`` follow it when it
  tightens (``i2 < i1``, Eq. 16 / 21); when it loosens, they are kept, as in
  §VI.II.II case 2 (joint tolerances are sensor and motor resolutions, and a
  coarser one buys nothing), unless ``loosen_joints=True``. The same rule is
  used in Problem 3's phase 2, whose worked example only tightens.
* Widths and half-widths: §VI.II.II case 1 computes ``0.000393 / 10 · 6 =
  0.000236`` for a joint whose Table 2 tolerance is ±0.000393, and Table 5
  then prints ±0.000118, halving it a second time; §VI.III computes
  ``0.000786 / 7 · 5 = 0.000561`` from the *width* 0.000786 = 2 × 0.000393.
  This module scales deviations, so it gives ±0.000236 (width 0.000472) for B'
  and ±0.000281 (width 0.000561) for D: the reading consistent with Table 2,
  with Eq. 16, and with §VI.III.
* ``m``: by default the greatest common divisor of the two radii as exact
  decimals (0.1 for 0.5/0.3 and for 0.5/0.7). The paper used m = 0.05 for
  0.5/0.3 (i1 = 10, i2 = 6); only ``i2 / i1`` enters the tolerances, so any
  common divisor gives the same result (pass ``m=0.05`` to see the paper's).

Units: mm and rad.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from decimal import Decimal
from fractions import Fraction
from types import MappingProxyType
from typing import TypedDict, Unpack

from robotol.core.allocation.cost import DEFAULT_SETTINGS, tolerance_cost
from robotol.core.allocation.first_allocation import AutofixResult
from robotol.core.allocation.first_allocation import autofix as run_autofix
from robotol.core.model import (
    PARAMETERS,
    AllocationSettings,
    RobotStudy,
    SerialRobot,
    Tolerance,
    is_angular,
    parse_parameter_id,
    tolerances_to_dict,
)
from robotol.core.progress import ProgressCallback, report, wrap_progress
from robotol.core.serial.check import DEFAULT_MAX_COMBINATIONS, CheckResult, check_study
from robotol.core.similarity.classification import (
    ANGLE_TOLERANCE,
    DEFAULT_RATIO_TOLERANCE,
    Classification,
    StructureMismatch,
    accuracy_ratio,
    classify,
    structure_differences,
)
from robotol.core.similarity.working import (
    AutofixRecord,
    FirstApproximation,
    IntermediateRobot,
    RadiusSearch,
    ScalingRow,
    ToleranceChange,
    TransferWorking,
)

#: Step r_C is rounded up to (the paper chose r_C = 0.7 mm), mm.
DEFAULT_RADIUS_STEP = 0.1
#: Levels of the phase-1 check that finds r_C (2 = corners: the paper's 4,096 of Fig. 10).
DEFAULT_RADIUS_LEVELS = 2
#: Radii and m are read as exact fractions with at most this denominator (1 nm resolution).
_MAX_DENOMINATOR = 10**9


# ---- The common divisor m (Eqs. 13, 18)


def _exact(value: float) -> Fraction:
    """``value`` as the exact decimal it was written as (``0.3`` -> 3/10), 1 nm resolution."""
    return Fraction(Decimal(repr(float(value)))).limit_denominator(_MAX_DENOMINATOR)


def _fraction_gcd(x: Fraction, y: Fraction) -> Fraction:
    return Fraction(math.gcd(x.numerator * y.denominator, y.numerator * x.denominator),
                    x.denominator * y.denominator)


@dataclass(frozen=True)
class DivisorSteps:
    """``m``, ``i1 = r_from / m``, ``i2 = r_to / m`` (Eqs. 13, 18) and the factor ``i2 / i1``."""

    m: float
    i1: int
    i2: int

    @property
    def factor(self) -> float:
        """The accuracy scale factor ``i2 / i1`` (Eqs. 15–16, 20–21)."""
        return self.i2 / self.i1

    def to_dict(self) -> dict[str, object]:
        """Plain data (JSON types): ``m`` (mm), ``i1``, ``i2`` and the factor."""
        return {"m": self.m, "i1": self.i1, "i2": self.i2, "factor": self.factor}


def divisor_steps(r_from: float, r_to: float, m: float | None = None) -> DivisorSteps:
    """The common divisor ``m`` of two radii and the step counts ``i1``, ``i2``.

    Parameters
    ----------
    r_from, r_to : float
        Radius of the robot whose tolerances are known and of the one sought, mm.
    m : float, optional
        A common divisor to use (it must divide both radii); by default the
        greatest common divisor of the radii read as exact decimals
        (0.5 and 0.3 -> 0.1; 0.5 and 0.7 -> 0.1).
    """
    if not (r_from > 0 and r_to > 0):
        raise ValueError(f"radii must be > 0 mm, got {r_from} and {r_to}")
    a, b = _exact(r_from), _exact(r_to)
    step = _fraction_gcd(a, b) if m is None else _exact(m)
    if step <= 0:
        raise ValueError(f"common divisor m must be > 0 mm, got {m}")
    i1, i2 = a / step, b / step
    if i1.denominator != 1 or i2.denominator != 1:
        raise ValueError(f"m = {float(step):g} mm does not divide both radii "
                         f"{float(a):g} and {float(b):g} mm")
    return DivisorSteps(m=float(step), i1=int(i1), i2=int(i2))


def round_up(value: float, step: float) -> float:
    """``value`` rounded up to a multiple of ``step`` (r_C in §VI.III: ≤ 0.7 -> 0.7), mm."""
    if not step > 0:
        raise ValueError(f"radius step must be > 0 mm, got {step}")
    exact_step = _exact(step)
    count = math.ceil(Fraction(value) / exact_step)
    return float(max(count, 1) * exact_step)


# ---- The scaling rules (Eqs. 11, 15–17, 20–21)


def _is_joint_variable(param_id: str) -> bool:
    return parse_parameter_id(param_id)[0] == "q"


def size_scaled(
    sample_robot: SerialRobot,
    target_robot: SerialRobot,
    k: float,
    ratios: Mapping[str, float] | None = None,
) -> tuple[dict[str, Tolerance], list[ScalingRow]]:
    """Tolerances for the target's size: lengths divided by a ratio (Eqs. 11, 17), angles kept.

    Parameters
    ----------
    sample_robot, target_robot : SerialRobot
    k : float
        Dimensional ratio sample/target: every length tolerance is divided by
        it (Eq. 11) unless ``ratios`` are given.
    ratios : mapping, optional
        Ratio sample/target per length parameter id, for a robot that is not
        similar: each length tolerance keeps the sample's tolerance-to-length
        ratio (Eq. 17); one whose parameter has no ratio (nominal 0, or a
        prismatic ``q``) is divided by ``k``.

    Returns
    -------
    tolerances : dict param id -> Tolerance
    rows : list of ScalingRow
        The working per parameter: ``parameter``, ``before``, ``factor``, ``after``, ``rule``.
    """
    tolerances: dict[str, Tolerance] = {}
    rows: list[ScalingRow] = []
    for pid, tol in sample_robot.tolerances().items():
        if is_angular(sample_robot, pid):
            factor, rule = 1.0, "angle: kept"
        elif ratios is None:
            factor, rule = 1.0 / k, "length / k (Eq. 11)"
        elif pid in ratios:
            factor = 1.0 / ratios[pid]
            rule = f"length × {target_robot.nominal(pid):g}/{sample_robot.nominal(pid):g} (Eq. 17)"
        else:
            factor, rule = 1.0 / k, "length / k (no nominal ratio for Eq. 17)"
        tolerances[pid] = tol.scaled(factor)
        rows.append(_row(pid, tol, factor, tolerances[pid], rule))
    return tolerances, rows


def accuracy_scaled(
    tolerances: Mapping[str, Tolerance],
    factor: float,
    *,
    loosen_joints: bool = False,
    equations: tuple[int, int] = (15, 16),
) -> tuple[dict[str, Tolerance], list[ScalingRow], str]:
    """Tolerances for another radius of the same robot: times ``i2 / i1`` (Eqs. 15–16, 20–21).

    Geometric tolerances always take ``factor``; joint variables take it when
    it tightens (``factor < 1``) and are kept when it loosens (§VI.II.II case 2)
    unless ``loosen_joints``. ``equations`` only labels the working rows
    ((15, 16) in Problem 2, (20, 21) in Problem 3).

    Returns
    -------
    tolerances, rows, joint_rule
        ``joint_rule`` is ``"scaled"`` or ``"kept"``.
    """
    if not factor > 0:
        raise ValueError(f"accuracy scale factor must be > 0, got {factor}")
    scale_joints = factor <= 1.0 or loosen_joints
    out: dict[str, Tolerance] = {}
    rows: list[ScalingRow] = []
    for pid, tol in tolerances.items():
        if _is_joint_variable(pid) and not scale_joints:
            f, rule = 1.0, "joint: kept (looser radius, §VI.II.II case 2)"
        else:
            f = factor
            rule = (f"joint × i2/i1 (Eq. {equations[1]})" if _is_joint_variable(pid)
                    else f"link × i2/i1 (Eq. {equations[0]})")
        out[pid] = tol.scaled(f)
        rows.append(_row(pid, tol, f, out[pid], rule))
    return out, rows, "scaled" if scale_joints else "kept"


def _row(pid: str, before: Tolerance, factor: float, after: Tolerance, rule: str) -> ScalingRow:
    return ScalingRow(parameter=pid, before=before, factor=factor, after=after, rule=rule)


# ---- Transfer


@dataclass(frozen=True, eq=False)
class TransferResult:
    """The tolerances transferred from a sample robot to one target, with the working.

    Attributes
    ----------
    robot : SerialRobot
        The target robot with its final tolerances (after auto-fix if one ran).
    study : RobotStudy
        ``robot`` with the target's radius and the survey poses used.
    problem : int
        1, 2 or 3 (§IV.II, §V).
    classification : Classification
    working : TransferWorking
        Every step (see :func:`transfer`); ``working.to_dict()`` is plain JSON.
    first_check : CheckResult
        Exact check of the first approximation (the scaled tolerances).
    check : CheckResult
        Exact check of the final tolerances.
    autofix : AutofixResult or None
        The auto-fix run where the first approximation failed.
    cost : float
    """

    robot: SerialRobot
    study: RobotStudy
    problem: int
    classification: Classification
    working: TransferWorking
    first_check: CheckResult
    check: CheckResult
    autofix: AutofixResult | None = None
    cost: float = float("nan")

    @property
    def name(self) -> str:
        """Name of the target robot."""
        return self.robot.name

    @property
    def tolerances(self) -> dict[str, Tolerance]:
        """The target's final tolerances by parameter id (mm or rad)."""
        return self.robot.tolerances()

    @property
    def passed(self) -> bool:
        """True if the final exact check finds no combination outside r."""
        return self.check.passed

    @property
    def verdict(self) -> str:
        """``"pass"``, ``"pass after auto-fix"``, or ``"FAIL"``."""
        return self.working.verdict

    def to_dict(self) -> dict[str, object]:
        """``{"name", "tolerances": {pid: [lower, upper]}, "check", "working", ...}``."""
        return {
            "name": self.name,
            "radius": self.study.radius,
            "problem": self.problem,
            "verdict": self.verdict,
            "cost": self.cost,
            "tolerances": tolerances_to_dict(self.tolerances),
            "check": self.check.to_dict(),
            "working": self.working.to_dict(),
            "autofix": None if self.autofix is None else self.autofix.to_dict(),
        }


@dataclass(frozen=True)
class _Survey:
    """The survey poses every check of one transfer runs at, its budget and its progress."""

    poses: tuple[tuple[float, ...], ...]
    max_combinations: int
    progress: ProgressCallback | None
    #: The target's orientation limit, rad (None: position only).
    max_angle: float | None = None

    def study(self, robot: SerialRobot, radius: float, *, orientation: bool = True) -> RobotStudy:
        """The study of ``robot`` at ``radius`` (mm); with the target's angle limit unless told not."""
        return RobotStudy(robot=robot, radius=radius, poses=self.poses,
                          max_angle=self.max_angle if orientation else None)

    def check(self, robot: SerialRobot, radius: float, levels: int, start: float,
              end: float, *, orientation: bool = True) -> CheckResult:
        """Exact check of ``robot`` against ``radius`` (mm), reported as ``start..end`` of the job.

        ``orientation=False`` checks the position only (the intermediate robots B and C,
        whose checks find radii).
        """
        return check_study(self.study(robot, radius, orientation=orientation), levels=levels,
                           max_combinations=self.max_combinations,
                           progress=wrap_progress(self.progress, start, end))


@dataclass(frozen=True)
class _FirstApproximation:
    """What Problem 1, 2 or 3 hands to the final check: the scaled tolerances and their working."""

    problem: int
    tolerances: dict[str, Tolerance]
    rows: list[ScalingRow]
    factor: float
    check_span: tuple[float, float]
    steps: DivisorSteps | None = None
    joint_rule: str = "kept"
    intermediate: IntermediateRobot | None = None


def _survey_poses(sample: RobotStudy, target: RobotStudy) -> tuple[tuple[tuple[float, ...], ...], str]:
    """The target's survey poses, else the sample's, and whose they are."""
    if target.poses:
        return target.poses, "target"
    if sample.poses:
        return sample.poses, "sample"
    raise ValueError(f"neither target {target.robot.name!r} nor sample {sample.robot.name!r} "
                     "has survey poses to check the transfer at")


def _problem_number(classification: Classification, kr: float, rtol: float) -> int:
    """1 (similar, k = k_r), 2 (similar, k ≠ k_r) or 3 (not similar): §IV.II, §V."""
    if not classification.similar:
        return 3
    return 1 if abs(classification.k / kr - 1.0) <= rtol else 2


def _problem_1(sample: RobotStudy, target: RobotStudy, k: float) -> _FirstApproximation:
    """Lengths / k, angles kept (Eqs. 10–11)."""
    tolerances, rows = size_scaled(sample.robot, target.robot, k)
    return _FirstApproximation(problem=1, tolerances=tolerances, rows=rows, factor=1.0 / k,
                               check_span=(0.0, 0.5))


def _intermediate_robot(target: SerialRobot, tolerances: Mapping[str, Tolerance],
                        letter: str) -> SerialRobot:
    robot = target.with_tolerances(tolerances, clear=True)
    return replace(robot, name=f"{target.name} (intermediate {letter})")


def _problem_2(sample: RobotStudy, target: RobotStudy, k: float, survey: _Survey, *, levels: int,
               m: float | None, loosen_joints: bool) -> _FirstApproximation:
    """Robot B = Problem 1 at r_B = r_A / k (Eq. 12), then × i2 / i1 (Eqs. 13–16)."""
    r_b = sample.radius / k
    b_tolerances, b_rows = size_scaled(sample.robot, target.robot, k)
    b_robot = _intermediate_robot(target.robot, b_tolerances, "B")
    b_check = survey.check(b_robot, r_b, levels, 0.0, 0.3, orientation=False)
    steps = divisor_steps(r_b, target.radius, m)
    tolerances, rows, joint_rule = accuracy_scaled(b_tolerances, steps.factor,
                                                   loosen_joints=loosen_joints)
    intermediate = IntermediateRobot(name="B", robot=b_robot.name, radius=r_b, rows=tuple(b_rows),
                                     tolerances=b_tolerances, check=b_check)
    return _FirstApproximation(problem=2, tolerances=tolerances, rows=rows, factor=steps.factor,
                               check_span=(0.3, 0.6), steps=steps, joint_rule=joint_rule,
                               intermediate=intermediate)


def _problem_3(sample: RobotStudy, target: RobotStudy, classification: Classification,
               survey: _Survey, *, radius_levels: int, radius_step: float, m: float | None,
               loosen_joints: bool) -> _FirstApproximation:
    """Phase 1: robot C (Eq. 17) and r_C by its exact check; phase 2: × i2 / i1 (Eqs. 18–21)."""
    c_tolerances, c_rows = size_scaled(sample.robot, target.robot, classification.k,
                                       classification.ratios)
    c_robot = _intermediate_robot(target.robot, c_tolerances, "C")
    c_scan = survey.check(c_robot, target.radius, radius_levels, 0.0, 0.3, orientation=False)
    r_found = c_scan.max_distance
    r_c = round_up(r_found, radius_step)
    # The same corners judged against the chosen r_C (cheap: 2^n per pose).
    c_check = survey.check(c_robot, r_c, radius_levels, 0.3, 0.35, orientation=False)
    steps = divisor_steps(r_c, target.radius, m)
    tolerances, rows, joint_rule = accuracy_scaled(c_tolerances, steps.factor,
                                                   loosen_joints=loosen_joints, equations=(20, 21))
    search = RadiusSearch(found=r_found, chosen=r_c, step=radius_step, levels=int(radius_levels),
                          per_pose=tuple(p.max_distance for p in c_scan.poses))
    intermediate = IntermediateRobot(name="C", robot=c_robot.name, radius=r_c, rows=tuple(c_rows),
                                     tolerances=c_tolerances, check=c_check, radius_search=search)
    return _FirstApproximation(problem=3, tolerances=tolerances, rows=rows, factor=steps.factor,
                               check_span=(0.35, 0.6), steps=steps, joint_rule=joint_rule,
                               intermediate=intermediate)


def _autofix_changes(before: Mapping[str, Tolerance],
                     after: Mapping[str, Tolerance]) -> tuple[ToleranceChange, ...]:
    """The tolerances that differ, in D-H order."""
    return tuple(
        ToleranceChange(parameter=pid, before=before.get(pid), after=after.get(pid))
        for pid in sorted(before.keys() | after.keys(), key=_pid_order)
        if before.get(pid) != after.get(pid)
    )


def _final_check(
    first_robot: SerialRobot, first_check: CheckResult, radius: float, survey: _Survey,
    settings: AllocationSettings, *, autofix: bool, levels: int, autofix_loosen: bool,
) -> tuple[SerialRobot, CheckResult, AutofixResult | None, AutofixRecord]:
    """The first approximation if it passes, else the auto-fix's narrowing of it (§VI.IV)."""
    if first_check.passed:
        return first_robot, first_check, None, AutofixRecord(needed=False)
    if not autofix:
        return first_robot, first_check, None, AutofixRecord(needed=True, message="auto-fix disabled")
    fix = run_autofix(survey.study(first_robot, radius), settings, levels=levels,
                      loosen=autofix_loosen, max_combinations=survey.max_combinations,
                      progress=wrap_progress(survey.progress, 0.6, 1.0))
    record = AutofixRecord(
        needed=True, applied=True, steps=len(fix.steps),
        changed=_autofix_changes(first_robot.tolerances(), fix.robot.tolerances()),
        cost_before=fix.cost_before, cost_after=fix.cost_after, message=fix.message,
    )
    return fix.robot, fix.check, fix, record


def _verdict(check: CheckResult, fix: AutofixResult | None) -> str:
    if not check.passed:
        return "FAIL"
    return "pass after auto-fix" if fix is not None else "pass"


def transfer(
    sample: RobotStudy,
    target: RobotStudy,
    settings: AllocationSettings = DEFAULT_SETTINGS,
    *,
    levels: int = 3,
    radius_levels: int = DEFAULT_RADIUS_LEVELS,
    radius_step: float = DEFAULT_RADIUS_STEP,
    rtol: float = DEFAULT_RATIO_TOLERANCE,
    m: float | None = None,
    loosen_joints: bool = False,
    autofix: bool = True,
    autofix_loosen: bool = False,
    max_combinations: int = DEFAULT_MAX_COMBINATIONS,
    progress: ProgressCallback | None = None,
) -> TransferResult:
    """Transfer a solved sample robot's tolerances to a target of the same structure.

    Parameters
    ----------
    sample : RobotStudy
        The sample robot A with its proved tolerances and radius r_A (mm).
    target : RobotStudy
        The target robot (its own tolerances are replaced), its required
        radius (mm) and survey poses. Without poses the sample's poses are
        used (recorded as ``working.poses_from == "sample"``).
    settings : AllocationSettings
        Passed to the auto-fix and the cost model.
    levels : int
        Levels of the exact check of the result (3 = the paper's 3^12).
    radius_levels : int
        Levels of Problem 3's phase-1 check that finds r_C (2 = the corners of Fig. 10).
    radius_step : float
        r_C is rounded up to a multiple of this, mm (0.1 gives the paper's 0.7).
    rtol : float
        Relative tolerance of "all ratios equal" and of "k = k_r".
    m : float, optional
        Common divisor of Eqs. 13 / 18 (default: the greatest, see :func:`divisor_steps`).
    loosen_joints : bool
        Scale joint tolerances also when the radius loosens (default: keep them).
    autofix : bool
        Run :func:`robotol.core.allocation.first_allocation.autofix` where the first approximation fails.
    autofix_loosen : bool
        Let the auto-fix also loosen tolerances with margin (default: only narrow).
    max_combinations : int
        Budget of the exact check per pose.
    progress : callable, optional
        ``progress(done, total) -> bool``; False cancels (:class:`core.Cancelled`).

    Returns
    -------
    TransferResult
        ``working`` (a :class:`~robotol.core.similarity.working.TransferWorking`)
        holds ``problem``, ``k``, ``kr``, ``ratios``, ``m``, ``i1``, ``i2``,
        ``factor``, ``joint_rule``, ``rows`` (per parameter: before, factor,
        after, rule), ``intermediate`` (robot B or C: tolerances, check,
        radius; for C also the ``radius_search`` that found r_C),
        ``first_approximation`` (tolerances, check), ``autofix``,
        ``failing_poses``, ``verdict``, ``cost``.

    Raises
    ------
    StructureMismatch
        The robots do not share one structure (the message says what differs).
    ValueError
        The sample has no tolerances, or there are no survey poses.
    """
    sample_robot, target_robot = sample.robot, target.robot
    if not sample_robot.tolerances():
        raise ValueError(f"sample robot {sample_robot.name!r} has no tolerances: "
                         "allocate (and check) it before transferring")
    classification = classify(sample_robot, target_robot, rtol=rtol)
    poses, poses_from = _survey_poses(sample, target)
    kr = accuracy_ratio(sample.radius, target.radius)
    r_target = target.radius
    report(progress, 0, 1000)
    survey = _Survey(poses=poses, max_combinations=max_combinations, progress=progress,
                     max_angle=target.max_angle)

    problem = _problem_number(classification, kr, rtol)
    if problem == 1:
        scaled = _problem_1(sample, target, classification.k)
    elif problem == 2:
        scaled = _problem_2(sample, target, classification.k, survey, levels=levels, m=m,
                            loosen_joints=loosen_joints)
    else:
        scaled = _problem_3(sample, target, classification, survey, radius_levels=radius_levels,
                            radius_step=radius_step, m=m, loosen_joints=loosen_joints)

    first_robot = target_robot.with_tolerances(scaled.tolerances, clear=True)
    first_check = survey.check(first_robot, r_target, levels, *scaled.check_span)
    final_robot, final_check, fix, fix_record = _final_check(
        first_robot, first_check, r_target, survey, settings, autofix=autofix, levels=levels,
        autofix_loosen=autofix_loosen)
    cost = tolerance_cost(final_robot, settings)
    steps = scaled.steps
    working = TransferWorking(
        problem=problem,
        sample=sample_robot.name, sample_radius=sample.radius,
        sample_tolerances=sample_robot.tolerances(),
        target=target_robot.name, target_radius=r_target,
        similar=classification.similar, k=classification.k, kr=kr,
        ratios=classification.ratios, differences=classification.differences, rtol=rtol,
        m=None if steps is None else steps.m, i1=None if steps is None else steps.i1,
        i2=None if steps is None else steps.i2, factor=scaled.factor,
        joint_rule=scaled.joint_rule, levels=int(levels), poses_from=poses_from,
        intermediate=scaled.intermediate, rows=tuple(scaled.rows),
        first_approximation=FirstApproximation(tolerances=scaled.tolerances, check=first_check),
        autofix=fix_record, failing_poses=tuple(final_check.failing_poses()),
        verdict=_verdict(final_check, fix), cost=cost,
    )
    report(progress, 1000, 1000)
    return TransferResult(
        robot=final_robot, study=survey.study(final_robot, r_target), problem=problem,
        classification=classification, working=working,
        first_check=first_check, check=final_check, autofix=fix, cost=cost,
    )


def _pid_order(pid: str) -> tuple[int, int]:
    name, index = parse_parameter_id(pid)
    return index, PARAMETERS.index(name)

# ---- Families


@dataclass(frozen=True, eq=False)
class FamilyResult:
    """Transfers of one sample robot to several targets.

    Attributes
    ----------
    sample : str
        Name of the sample robot.
    results : tuple of TransferResult
        One per target, in the order given.
    summary : tuple of dict
        One row per target: ``robot``, ``radius`` (mm), ``problem``, ``k``,
        ``kr``, ``verdict``, ``passed``, ``max_distance`` (mm), ``cost``.
    """

    sample: str
    results: tuple[TransferResult, ...]
    summary: tuple[Mapping[str, object], ...] = field(default=())

    @property
    def passed(self) -> bool:
        """True if every target passed its final exact check."""
        return all(r.passed for r in self.results)

    def to_dict(self) -> dict[str, object]:
        """Plain data (JSON types): the sample, whether all passed, the summary rows, each transfer."""
        return {"sample": self.sample, "passed": self.passed,
                "summary": [dict(row) for row in self.summary],
                "robots": [r.to_dict() for r in self.results]}


class TransferOptions(TypedDict, total=False):
    """The keyword options of :func:`transfer` that :func:`transfer_family` passes on to each."""

    levels: int
    radius_levels: int
    radius_step: float
    rtol: float
    m: float | None
    loosen_joints: bool
    autofix: bool
    autofix_loosen: bool
    max_combinations: int


def transfer_family(
    sample: RobotStudy,
    targets: Sequence[RobotStudy],
    settings: AllocationSettings = DEFAULT_SETTINGS,
    *,
    progress: ProgressCallback | None = None,
    **options: Unpack[TransferOptions],
) -> FamilyResult:
    """Transfer one sample robot's tolerances to every target in one call.

    ``options`` are those of :func:`transfer` (``levels``, ``radius_levels``,
    ``radius_step``, ``rtol``, ``m``, ``loosen_joints``, ``autofix``, …).
    A target of another structure raises :class:`StructureMismatch` naming it.
    """
    targets = tuple(targets)
    if not targets:
        raise ValueError("transfer_family needs at least one target robot")
    for target in targets:  # refuse a mismatched member before any work
        differences = structure_differences(sample.robot, target.robot)
        if differences:
            raise StructureMismatch(sample.robot.name, target.robot.name, differences)
    n = len(targets)
    results = tuple(
        transfer(sample, target, settings, progress=wrap_progress(progress, i / n, (i + 1) / n),
                 **options)
        for i, target in enumerate(targets)
    )
    summary = tuple(
        MappingProxyType({
            "robot": r.name, "radius": r.study.radius, "problem": r.problem,
            "k": r.working.k, "kr": r.working.kr, "verdict": r.verdict,
            "passed": r.passed, "max_distance": r.check.max_distance, "cost": r.cost,
        })
        for r in results
    )
    return FamilyResult(sample=sample.robot.name, results=results, summary=summary)


__all__ = [
    "ANGLE_TOLERANCE", "DEFAULT_RADIUS_LEVELS", "DEFAULT_RADIUS_STEP", "DEFAULT_RATIO_TOLERANCE",
    "Classification", "DivisorSteps", "FamilyResult", "StructureMismatch", "TransferOptions",
    "TransferResult", "TransferWorking", "accuracy_ratio", "accuracy_scaled", "classify", "divisor_steps",
    "round_up", "size_scaled", "structure_differences", "transfer", "transfer_family",
]
