"""The allocation problem shared by the first allocation and the auto-fix (serial paper §III.II).

Which parameters form the link and joint groups (Eqs. 3–4), the half-width bounds
every tolerance stays within, encoder resolutions, the exact check of exactly one
set of tolerances, and the search for the largest common factor whose exact check
passes (used by the group scale-down and by the auto-fix loosening).

Units: mm and rad; tolerances are half-widths ``h`` (``±h``) unless named widths.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Final, Literal, TypeVar

from robotol.core.errors import RoboTolError
from robotol.core.model import (
    AllocationSettings,
    RobotStudy,
    SerialRobot,
    Tolerance,
    is_angular,
)
from robotol.core.progress import ProgressCallback
from robotol.core.serial.check import CheckResult, check_study

#: Default (tightest, loosest) half-widths of a length, mm.
DEFAULT_LENGTH_BOUNDS = (0.005, 1.0)
#: Default (tightest, loosest) half-widths of an angle, rad: 2π/2^20 … 2π/1000.
DEFAULT_ANGLE_BOUNDS = (2.0 * math.pi / 2**20, 2.0 * math.pi / 1000)
#: The group scale-down stops when the group's worst case is within this fraction below its share.
FIT_REL = 0.002
#: Most exact checks one common-factor search runs.
FIT_MAXITER = 40
#: ``check_tolerances(..., max_angle=STUDY_LIMIT)``: check against the study's own angle limit.
STUDY_LIMIT: Final = "study"


class AllocationError(RoboTolError):
    """The allocation problem cannot be solved as posed (bounds, poses, groups)."""


# ---- Groups and bounds


def parameter_groups(robot: SerialRobot) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The link group and the joint group of ``robot`` (serial paper Eqs. 3–4).

    Returns
    -------
    (link_ids, joint_ids)
        Links: every ``d``/``a`` with a non-zero nominal or a tolerance, and every
        toleranced ``theta``/``alpha``/``beta``; joints: ``q`` of every joint.
    """
    existing = robot.tolerances()
    links: list[str] = []
    for i, joint in enumerate(robot.joints, start=1):
        for name in joint.geometry_names:
            pid = f"{name}{i}"
            if pid in existing or (name in joint.length_names and joint.nominal(name) != 0.0):
                links.append(pid)
    joints = tuple(f"q{i}" for i in range(1, robot.dof + 1))
    return tuple(links), joints


def parameter_bounds(
    robot: SerialRobot, param_id: str, settings: AllocationSettings
) -> tuple[float, float]:
    """(tightest, loosest) half-width of ``param_id``: ``settings.bounds`` or the defaults."""
    if param_id in settings.bounds:
        lo, hi = settings.bounds[param_id]
    else:
        lo, hi = DEFAULT_ANGLE_BOUNDS if is_angular(robot, param_id) else DEFAULT_LENGTH_BOUNDS
    if not (0.0 < lo <= hi and math.isfinite(hi)):
        raise AllocationError(
            f"bounds of {param_id}: need 0 < tightest <= loosest half-width, got ({lo}, {hi})")
    return float(lo), float(hi)

def check_tolerances(
    study: RobotStudy,
    tolerances: Mapping[str, Tolerance],
    radius: float | None = None,
    *,
    levels: int,
    max_combinations: int,
    progress: ProgressCallback | None = None,
    max_angle: float | None | Literal["study"] = STUDY_LIMIT,
) -> CheckResult:
    """Exact check of exactly ``tolerances`` on the study's robot at its poses, against ``radius``.

    ``radius`` defaults to the study's r (mm); a group is checked against its share.
    ``max_angle`` (rad) defaults to the study's orientation limit (None: position only);
    a group is checked against its share of it.
    """
    robot = study.robot.with_tolerances(dict(tolerances), clear=True)
    limit = study.max_angle if isinstance(max_angle, str) else max_angle
    target = replace(study, robot=robot, radius=study.radius if radius is None else radius,
                     max_angle=limit)
    return check_study(target, levels=levels, max_combinations=max_combinations, progress=progress)


def encoder_resolution(counts: int) -> float:
    """Half-width ±2π/N (rad) of an encoder with N counts per revolution."""
    return 2.0 * math.pi / int(counts)

# ---- The common factor

#: What an evaluation of :func:`fit_factor` carries along with its worst case (a check, ...).
_Payload = TypeVar("_Payload")


def fit_factor(
    evaluate: Callable[[float], tuple[float, bool, _Payload]],
    target: float,
    lo: float,
    value_lo: float,
    payload_lo: _Payload | None,
    *,
    hi: float | None = None,
    value_hi: float | None = None,
    f_max: float = math.inf,
    rel: float = FIT_REL,
    maxiter: int = FIT_MAXITER,
) -> tuple[float, float, _Payload]:
    """Largest common factor f whose exact check passes, its worst case just below ``target``.

    ``evaluate(f)`` returns ``(worst case, passed, payload)``; ``passed`` is the
    exact check's own verdict (no combination outside), which alone decides: a
    worst case that equals ``target`` after the square root may still have a
    combination outside. ``lo`` passes; ``hi``, if given, fails. The search
    interpolates linearly (the worst case is nearly proportional to the factor)
    and brackets, stopping once a passing value is within ``rel`` below target.

    Returns
    -------
    (factor, value, payload) of the best passing evaluation; if none passed
    (``payload_lo`` None and every trial failed), the evaluation at ``lo``.
    """
    best: tuple[float, float, _Payload | None] = (lo, value_lo, payload_lo)
    goal = target * (1.0 - 0.5 * rel)
    previous: tuple[float, float] | None = None  # the passing point before ``lo``
    for _ in range(maxiter):
        if best[1] >= target * (1.0 - rel) and best[2] is not None:
            break
        if hi is None:
            if previous is not None and value_lo > previous[1]:
                # secant through the last two passing points (part of the worst case may not scale)
                guess = lo + (goal - value_lo) * (lo - previous[0]) / (value_lo - previous[1])
            else:
                guess = lo * goal / value_lo if value_lo > 0 else 2.0 * lo
            f = min(max(guess, lo * 1.001), lo * 4.0, f_max)
            if f <= lo * (1.0 + 1e-12):
                break
        else:
            width = hi - lo
            if width <= 1e-9 * hi:
                break
            v_hi = value_hi if value_hi is not None else target
            if v_hi > value_lo:
                f = lo + (goal - value_lo) * width / (v_hi - value_lo)
            else:
                f = lo + 0.5 * width
            f = min(max(f, lo + 0.05 * width), hi - 0.05 * width)
        value, passed, payload = evaluate(f)
        if passed:
            previous = (lo, value_lo)
            lo, value_lo = f, value
            best = (f, value, payload)
            if f >= f_max:
                break
        else:
            hi, value_hi = f, value
    factor, value, best_payload = best
    if best_payload is None:
        value, _, payload = evaluate(factor)
        return factor, value, payload
    return factor, value, best_payload


__all__ = [
    "DEFAULT_ANGLE_BOUNDS", "DEFAULT_LENGTH_BOUNDS", "FIT_MAXITER", "FIT_REL", "STUDY_LIMIT",
    "AllocationError", "check_tolerances", "encoder_resolution", "fit_factor", "parameter_bounds",
    "parameter_groups",
]
