"""First allocation of link and joint tolerances, and the auto-fix (serial paper §III.II).

First allocation (Eqs. 3–4)
---------------------------
The tolerances are split into two groups that are solved separately:

* the **link group**: every ``d_i`` and ``a_i`` with a non-zero nominal value or
  an existing tolerance, and any ``theta``/``alpha``/``beta`` that already
  carries a tolerance;
* the **joint group**: the ``q_i`` of every joint.

The radius r is split into ``link_share · r`` for the links (Eq. 3) and the
rest for the joints (Eq. 4). In each group the symmetric half-widths ``h``
minimise the reciprocal-power cost of :mod:`robotol.core.allocation.cost` subject to the
linearised worst case at every survey pose staying within the group's share,
solved with the GRG method (:func:`robotol.core.optimize.grg.minimize_grg`).

The constraint at pose k is the **per-axis bound**

    g_k(h) = ‖ |J_k| h ‖₂ ≤ share,

with ``J_k`` the (3, n) parameter Jacobian at the pose and ``|J_k|`` its
element-wise absolute value. Why this one:

* it is conservative: for every deviation δ in the box ``|δ_i| ≤ h_i`` each
  coordinate obeys ``|(J_k δ)_a| ≤ (|J_k| h)_a`` (the right side is the exact
  maximum of that coordinate over the box, reached at a corner), hence
  ``‖J_k δ‖ ≤ g_k(h)``: it bounds the linear corner maximum from above;
* it is never looser than the triangle bound ``Σ_i ‖J_k[:, i]‖ h_i``
  (Minkowski's inequality), and it overestimates the linear corner maximum by
  at most √3 (robot A, Table 2 set: 0.72 mm against a corner maximum of
  0.67 mm and a triangle bound of 0.94 mm at the first survey pose);
* it is convex and smooth for ``h > 0`` (a Euclidean norm of a non-negative
  linear map), so with the convex cost the problem has one optimum, which GRG
  and SLSQP must both find.

With an orientation limit (``study.max_angle``, rad) each pose adds the same bound of the
tool frame's rotation angle, ``g_k^ω(h) = ‖ |J_ω,k| h ‖₂ ≤ angle share`` (``J_ω,k`` the
orientation Jacobian, :func:`robotol.core.serial.kinematics.orientation_jacobian`), and the limit
is split between the groups as r is (``link_share`` of it for the links, the rest for the
joints), except that a group none of whose parameters turns the tool (lengths, prismatic
joints: the rotation error does not depend on them at all) leaves the whole limit to the
other. Every exact check below then judges both figures.

The exact combination check (:func:`robotol.core.serial.check.check_study`) is then the
verdict: each group is checked alone (only its own parameters toleranced) and,
if its exact worst case exceeds its share, all its half-widths are scaled down
by a common factor found by bisection. Then come the optional roundings
(joints: encoder resolutions ±2π/N; links: a grid or ISO 286 IT grades, always
toward tighter) and finally the combined exact check of both groups together.

Auto-fix (Eq. 7, Fig. 2, §VI.IV)
--------------------------------
:func:`autofix` and its results live in :mod:`robotol.core.allocation.auto_fix`, the surrogate
optimisation of one group in :mod:`robotol.core.allocation.group_optimisation`, and the
groups, bounds and common-factor search in :mod:`robotol.core.allocation.problem`;
they are re-exported here, so ``from robotol.core.allocation.first_allocation import autofix`` works.

Units: mm and rad; tolerances are half-widths ``h`` (``±h``) unless named widths.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robotol.core.allocation.auto_fix import LOOSEN_REL, AutofixResult, AutofixStep, autofix
from robotol.core.allocation.cost import DEFAULT_SETTINGS, cost_coefficients, cost_of, tolerance_cost
from robotol.core.allocation.group_optimisation import GroupOptimum, optimise_group, surrogate_worst_case
from robotol.core.allocation.iso286 import round_down_to_grade
from robotol.core.allocation.problem import (
    DEFAULT_ANGLE_BOUNDS,
    DEFAULT_LENGTH_BOUNDS,
    FIT_MAXITER,
    FIT_REL,
    AllocationError,
    check_tolerances,
    encoder_resolution,
    fit_factor,
    parameter_bounds,
    parameter_groups,
)
from robotol.core.model import (
    AllocationSettings,
    RobotStudy,
    SerialRobot,
    Tolerance,
    is_angular,
    tolerances_to_dict,
)
from robotol.core.optimize.grg import GRGResult
from robotol.core.progress import ProgressCallback, report, wrap_progress
from robotol.core.serial.check import DEFAULT_MAX_COMBINATIONS, CheckResult, check_study
from robotol.core.serial.kinematics import orientation_jacobian, parameter_jacobian

Array = NDArray[np.float64]


# ---- Results


@dataclass(frozen=True)
class GroupAllocation:
    """How one group's tolerances were found.

    Attributes
    ----------
    name : {"link", "joint"}
    parameters : tuple of str
    share : float
        The group's share of r, mm.
    optimum : GroupOptimum
        The GRG optimum of the surrogate problem.
    factor : float
        Common scale-down factor applied so that the group alone passes its share (1: none).
    half_widths : dict
        Final half-widths (after scaling and rounding), mm / rad.
    rounding : dict
        How each value was rounded (``"IT8"``, ``"2pi/16000"``, ``"grid 0.01"``) if it was.
    max_distance : float
        Exact worst case of the group alone at the final values, mm.
    check : CheckResult
        Exact check of the group alone against its share.
    notes : tuple of str
    angle_share : float or None
        The group's share of the orientation limit, rad (None: no limit, or the group does
        not turn the tool).
    max_angle : float or None
        Exact largest rotation angle of the group alone at the final values, rad (with an
        angle share).
    """

    name: str
    parameters: tuple[str, ...]
    share: float
    optimum: GroupOptimum
    factor: float
    half_widths: dict[str, float]
    rounding: dict[str, str]
    max_distance: float
    check: CheckResult
    notes: tuple[str, ...] = ()
    angle_share: float | None = None
    max_angle: float | None = None

    def to_dict(self) -> dict[str, object]:
        """Plain data of this group (JSON types): parameters, share (mm), solver outcome, tolerances."""
        res = self.optimum.result
        return {
            "parameters": list(self.parameters),
            "share": self.share,
            "solver": {"method": self.optimum.method, "success": bool(res.success),
                       "message": res.message, "nit": int(res.nit),
                       "max_violation": float(res.max_violation)},
            "optimum": dict(zip(self.parameters, map(float, self.optimum.half_widths), strict=True)),
            "surrogate_max": float(np.max(self.optimum.constraint, initial=0.0)),
            "factor": self.factor,
            "half_widths": dict(self.half_widths),
            "rounding": dict(self.rounding),
            "max_distance": self.max_distance,
            "notes": list(self.notes),
            "angle_share": self.angle_share,
            "max_angle": self.max_angle,
            "surrogate_angle_max": None if self.optimum.angle_constraint is None else
            float(np.max(self.optimum.angle_constraint, initial=0.0)),
        }


@dataclass(frozen=True)
class AllocationResult:
    """The first allocation (Eqs. 3–4) and its combined exact check.

    Attributes
    ----------
    robot : SerialRobot
        The study's robot with exactly the allocated tolerances.
    tolerances : dict of str to Tolerance
    cost : float
        Reciprocal-power cost of :mod:`robotol.core.allocation.cost`.
    link, joint : GRGResult or None
        The GRG report of each group (None for an empty group).
    check : CheckResult
        Combined exact check of both groups together at r.
    link_group, joint_group : GroupAllocation or None
        Details of each group.
    """

    robot: SerialRobot
    tolerances: dict[str, Tolerance]
    cost: float
    link: GRGResult | None
    joint: GRGResult | None
    check: CheckResult
    link_group: GroupAllocation | None = None
    joint_group: GroupAllocation | None = None

    @property
    def passed(self) -> bool:
        """True if the combined exact check (Eqs. 5–6) finds no combination outside r."""
        return self.check.passed

    def to_dict(self) -> dict[str, object]:
        """``robotol allocate --json``: tolerances, the combined check, cost and the groups."""
        return {
            "tolerances": tolerances_to_dict(self.tolerances),
            "check": self.check.to_dict(),
            "cost": self.cost,
            "passed": self.passed,
            "max_distance": self.check.max_distance,
            "max_angle": self.check.max_angle,
            "angle_limit": self.check.angle_limit,
            "groups": {
                name: group.to_dict()
                for name, group in (("link", self.link_group), ("joint", self.joint_group))
                if group is not None
            },
        }


# ---- Public API


def allocate(
    study: RobotStudy,
    settings: AllocationSettings = DEFAULT_SETTINGS,
    *,
    levels: int = 3,
    max_combinations: int = DEFAULT_MAX_COMBINATIONS,
    progress: ProgressCallback | None = None,
) -> AllocationResult:
    """First allocation of link and joint tolerances (serial paper §III.II, Eqs. 3–4).

    Parameters
    ----------
    study : RobotStudy
        Robot (its existing tolerances only decide which link parameters are
        allocated), radius r (mm) and survey poses (at least one).
    settings : AllocationSettings
        Share of r for the links, cost model, bounds, encoder resolutions, roundings.
    levels : int
        Levels per parameter of the exact checks (3 = the paper's).
    max_combinations : int
        Budget of the exact check per pose.
    progress : callable, optional
        ``progress(done, total) -> bool`` over the whole job; False raises ``core.Cancelled``.

    Returns
    -------
    AllocationResult
    """
    if not study.poses:
        raise AllocationError(f"robot {study.robot.name!r} has no survey poses to allocate against")
    robot = study.robot
    poses = np.array(study.poses, dtype=float)
    link_ids, joint_ids = parameter_groups(robot)
    link_share = study.radius * settings.link_share
    shares = {"link": link_share, "joint": study.radius - link_share}
    angle_shares = _angle_shares(study, link_ids, joint_ids, settings)
    phases = {"link": (0.0, 0.35), "joint": (0.35, 0.6)}
    groups: dict[str, GroupAllocation | None] = {"link": None, "joint": None}
    for name, ids in (("link", link_ids), ("joint", joint_ids)):
        if not ids:
            continue
        start, end = phases[name]
        groups[name] = _allocate_group(
            study, name, ids, shares[name], settings, poses, levels=levels,
            max_combinations=max_combinations, progress=wrap_progress(progress, start, end),
            angle_share=angle_shares[name])
    half = {pid: h for g in groups.values() if g is not None for pid, h in g.half_widths.items()}
    tolerances = {pid: Tolerance.symmetric(h) for pid, h in half.items()}
    allocated = robot.with_tolerances(tolerances, clear=True)
    check = check_study(study.with_robot(allocated), levels=levels, max_combinations=max_combinations,
                        progress=wrap_progress(progress, 0.6, 1.0))
    report(progress, 1000, 1000)
    link, joint = groups["link"], groups["joint"]
    return AllocationResult(
        robot=allocated, tolerances=allocated.tolerances(), cost=cost_of(robot, tolerances, settings),
        link=link.optimum.result if link else None, joint=joint.optimum.result if joint else None,
        check=check, link_group=link, joint_group=joint,
    )


# ---- Private API


def _angle_shares(study: RobotStudy, link_ids: Sequence[str], joint_ids: Sequence[str],
                  settings: AllocationSettings) -> dict[str, float | None]:
    """Each group's share of the orientation limit, rad (None: no limit, or the group cannot turn the tool).

    Split as r is (``link_share`` for the links); a group without an angular parameter
    leaves the whole limit to the other.
    """
    if study.max_angle is None:
        return {"link": None, "joint": None}
    robot = study.robot
    turns = {name: any(is_angular(robot, pid) for pid in ids)
             for name, ids in (("link", link_ids), ("joint", joint_ids))}
    if turns["link"] and turns["joint"]:
        link = study.max_angle * settings.link_share
        return {"link": link, "joint": study.max_angle - link}
    return {name: study.max_angle if turns[name] else None for name in turns}


def _allocate_group(
    study: RobotStudy,
    name: str,
    ids: Sequence[str],
    share: float,
    settings: AllocationSettings,
    poses: Array,
    *,
    levels: int,
    max_combinations: int,
    progress: ProgressCallback | None,
    angle_share: float | None = None,
) -> GroupAllocation:
    robot = study.robot
    ids = list(ids)
    bounds = [parameter_bounds(robot, pid, settings) for pid in ids]
    jac = parameter_jacobian(robot, poses, ids)
    turn = None if angle_share is None else orientation_jacobian(robot, poses, ids)
    coefficients = cost_coefficients(robot, ids, settings)
    try:
        optimum = optimise_group(jac, coefficients, bounds, share,
                                 progress=wrap_progress(progress, 0.0, 0.3),
                                 angle_jacobians=turn, angle_share=angle_share)
    except AllocationError as exc:
        raise AllocationError(f"{name} group ({', '.join(ids)}): {exc}") from None
    lo = dict(zip(ids, (b[0] for b in bounds), strict=True))
    hi = dict(zip(ids, (b[1] for b in bounds), strict=True))
    continuous = dict(zip(ids, map(float, optimum.half_widths), strict=True))
    notes: list[str] = []
    group = _GroupFit(study, share, lo, levels=levels, max_combinations=max_combinations,
                      progress=progress, angle_share=angle_share)
    factor, half, rounding, result = group.fit(continuous, _not_rounded)
    if factor < 1.0:
        notes.append(f"scaled down by {factor:.6g}: the exact worst case exceeded the share")
    if name == "joint" and settings.encoder_counts:
        effect = _linear_effect(jac, share, turn, angle_share)
        half, result, rounding = _round_encoders(half, settings, lo, hi, group.check, effect, ids, notes)
    elif name == "link" and (settings.iso_grades or settings.link_grid):
        extra, half, rounding, result = group.fit(
            half, functools.partial(_round_links, robot, settings=settings, lo=lo))
        if extra < 1.0:
            notes.append(f"scaled by {extra:.6g} before rounding so that the rounded set passes")
        unrounded = [pid for pid in ids if pid not in rounding and not is_angular(robot, pid)]
        if unrounded:
            notes.append("not rounded (outside the table or tighter than its finest step): "
                         + ", ".join(unrounded))
    if not result.passed:
        if result.max_distance > share or angle_share is None:
            notes.append(f"the group alone still exceeds its share ({result.max_distance:.6g} mm > "
                         f"{share:.6g} mm) at its tightest values")
        else:
            notes.append(f"the group alone still exceeds its share of the orientation limit "
                         f"({result.max_angle:.6g} rad > {angle_share:.6g} rad) at its tightest values")
    report(progress, 1, 1)
    return GroupAllocation(
        name=name, parameters=tuple(ids), share=share, optimum=optimum, factor=factor,
        half_widths=half, rounding=rounding, max_distance=result.max_distance, check=result,
        notes=tuple(notes), angle_share=angle_share, max_angle=result.max_angle,
    )


def _linear_effect(jac: Array, share: float, turn: Array | None, angle_share: float | None) -> Array:
    """Each parameter's largest first-order effect over the poses.

    ‖J_k‖ (mm), or with an angle share the larger of ‖J_k‖/share and ‖J_ω,k‖/angle share
    (fractions of the shares).
    """
    col = np.linalg.norm(jac, axis=1).max(axis=0)
    if turn is None or angle_share is None:
        return col
    return np.maximum(col / share, np.linalg.norm(turn, axis=1).max(axis=0) / angle_share)


#: Half-widths and their rounding labels (``"IT8"``, ``"grid 0.01"``) by parameter id.
_Rounded = tuple[dict[str, float], dict[str, str]]


class _GroupFit:
    """Exact checks of one group alone against its share, and its common scale-down factor.

    Check number k reports progress as the k-th of ``2 * FIT_MAXITER`` equal phases
    of the group's last 70 %. With an angle share the checks judge the rotation angle
    too, and the factor search follows ``max(distance, angle · share / angle share)``
    (mm): the worse of the two figures, as a fraction of its share, times the share.
    """

    def __init__(self, study: RobotStudy, share: float, lo: Mapping[str, float], *, levels: int,
                 max_combinations: int, progress: ProgressCallback | None,
                 angle_share: float | None = None) -> None:
        self.study, self.share, self.lo = study, share, lo
        self.levels, self.max_combinations, self.progress = levels, max_combinations, progress
        self.angle_share = angle_share
        self.count = 0

    def value(self, result: CheckResult) -> float:
        """The figure the factor search drives to the share, mm (the distance without an angle share)."""
        if self.angle_share is None or result.max_angle is None:
            return result.max_distance
        return max(result.max_distance, result.max_angle * self.share / self.angle_share)

    def check(self, half: Mapping[str, float]) -> CheckResult:
        """Exact check of the symmetric half-widths ``half`` (mm / rad) against the share."""
        self.count += 1
        k = min(self.count, 2 * FIT_MAXITER)
        phase = wrap_progress(self.progress, 0.3 + 0.7 * (k - 1) / (2 * FIT_MAXITER),
                              0.3 + 0.7 * k / (2 * FIT_MAXITER))
        tolerances = {pid: Tolerance.symmetric(h) for pid, h in half.items()}
        return check_tolerances(self.study, tolerances, self.share, levels=self.levels,
                                max_combinations=self.max_combinations, progress=phase,
                                max_angle=self.angle_share)

    def fit(self, base: Mapping[str, float], transform: Callable[[dict[str, float]], _Rounded]
            ) -> tuple[float, dict[str, float], dict[str, str], CheckResult]:
        """``transform`` of ``base`` scaled by the largest factor <= 1 whose group check passes.

        Returns the factor, the half-widths, their rounding labels and their check.
        """
        half, labels = transform(dict(base))
        result = self.check(half)
        if result.passed:
            return 1.0, half, labels, result
        evaluate = functools.partial(self._scaled_trial, base, transform)
        f, _, (half, labels, result) = fit_factor(evaluate, self.share, 0.0, 0.0, None, hi=1.0,
                                                  value_hi=self.value(result))
        return f, half, labels, result

    def _scaled_trial(self, base: Mapping[str, float], transform: Callable[[dict[str, float]], _Rounded],
                      f: float) -> tuple[float, bool, tuple[dict[str, float], dict[str, str], CheckResult]]:
        trial, trial_labels = transform({pid: max(f * h, self.lo[pid]) for pid, h in base.items()})
        res = self.check(trial)
        return self.value(res), res.passed, (trial, trial_labels, res)


def _not_rounded(half: dict[str, float]) -> _Rounded:
    return half, {}


def _round_links(
    robot: SerialRobot, half: Mapping[str, float], settings: AllocationSettings, lo: Mapping[str, float]
) -> tuple[dict[str, float], dict[str, str]]:
    """Round length half-widths down to ISO 286 grades or to the grid (angles untouched)."""
    out = dict(half)
    labels: dict[str, str] = {}
    for pid, h in half.items():
        if is_angular(robot, pid):
            continue
        if settings.iso_grades:
            graded = round_down_to_grade(h, robot.nominal(pid))
            if graded is not None and graded[1] >= lo[pid]:
                out[pid] = graded[1]
                labels[pid] = f"IT{graded[0]}"
                continue
        if settings.link_grid:
            grid = float(settings.link_grid)
            value = math.floor(h / grid * (1 + 1e-12)) * grid
            if value >= lo[pid] and value > 0:
                out[pid] = value
                labels[pid] = f"grid {grid:g}"
    return out, labels


def _round_encoders(
    half: dict[str, float],
    settings: AllocationSettings,
    lo: Mapping[str, float],
    hi: Mapping[str, float],
    group_check: Callable[[Mapping[str, float]], CheckResult],
    effects: Array,
    ids: Sequence[str],
    notes: list[str],
) -> tuple[dict[str, float], CheckResult, dict[str, str]]:
    """Joint half-widths on encoder resolutions ±2π/N: the loosest that keep the group in its share.

    Each joint first takes the loosest resolution not looser than its allocated
    value (round toward tighter). While the group's exact worst case exceeds the
    share, the joint with the largest linear effect moves one resolution finer.
    Then, greedily by cost saved, a joint moves one resolution looser whenever the
    group still passes.
    """
    counts = sorted(set(settings.encoder_counts), reverse=True)  # fine → coarse
    resolution = {n: encoder_resolution(n) for n in counts}
    allowed = {pid: [n for n in counts if lo[pid] * (1 - 1e-12) <= resolution[n] <= hi[pid] * (1 + 1e-12)]
               for pid in half}
    for pid, options in allowed.items():
        if not options:
            raise AllocationError(
                f"{pid}: no encoder resolution among {counts} lies within its bounds "
                f"({lo[pid]:.6g}, {hi[pid]:.6g}) rad")
    index: dict[str, int] = {}
    for pid, h in half.items():
        fitting = [i for i, n in enumerate(allowed[pid]) if resolution[n] <= h * (1 + 1e-12)]
        index[pid] = max(fitting) if fitting else 0
        if not fitting:
            notes.append(f"{pid}: the finest encoder 2pi/{allowed[pid][0]} is looser than the allocation")

    def values() -> dict[str, float]:
        return {pid: resolution[allowed[pid][index[pid]]] for pid in half}

    result = group_check(values())
    effect = dict(zip(ids, effects, strict=True))
    while not result.passed:
        finer = [pid for pid in half if index[pid] > 0]
        if not finer:
            notes.append("every joint is at its finest encoder resolution and the group still "
                         "exceeds its share")
            break
        pid = max(finer, key=lambda p: effect[p] * values()[p])
        index[pid] -= 1
        result = group_check(values())
    improved = result.passed
    while improved:
        improved = False
        looser = [pid for pid in half if index[pid] + 1 < len(allowed[pid])]
        looser.sort(key=lambda p: values()[p], reverse=False)
        for pid in looser:
            index[pid] += 1
            trial = group_check(values())
            if trial.passed:
                result, improved = trial, True
                break
            index[pid] -= 1
    labels = {pid: f"2pi/{allowed[pid][index[pid]]}" for pid in half}
    return values(), result, labels


__all__ = [
    "DEFAULT_ANGLE_BOUNDS", "DEFAULT_LENGTH_BOUNDS", "FIT_REL", "LOOSEN_REL", "AllocationError",
    "AllocationResult", "AutofixResult", "AutofixStep", "GroupAllocation", "GroupOptimum", "allocate",
    "autofix", "check_tolerances", "encoder_resolution", "optimise_group", "parameter_bounds",
    "parameter_groups", "surrogate_worst_case", "tolerance_cost", "tolerances_to_dict",
]
