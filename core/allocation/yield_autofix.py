"""Auto-fix to a yield target: narrow a given set until every pose's Monte Carlo yield is ≥ Y.

The worst-case auto-fix (:mod:`robotol.core.allocation.auto_fix`, serial paper §VI.IV) narrows
the tolerances of a failing set until the exact check finds no combination outside r. With a
yield target (issue 28) the criterion is statistical instead: the fraction of robots inside r
(and inside the orientation limit, if set), estimated by a Monte Carlo through exact forward
kinematics (:func:`robotol.core.serial.yield_analysis.study_yield`, independent deviations with
the laws of :class:`robotol.core.distributions.StatisticalSettings`), must be at least ``Y`` at
every survey pose.

Each step samples every pose with ``step_samples`` robots (the same seed every step: common
random numbers, so a narrower set is compared with the same robots); once that estimate reaches
Y, an independent verification of ``samples`` robots per pose (another seed) must reach it too,
else the fix goes on from the verification's worst pose. The step takes the pose of the lowest
yield and ranks the
parameters by their share of the linearised error variance there,

    c_i = h_i² Var(u_i) (‖J_p,i‖² / r² + ‖J_o,i‖² / θ_max²)

(J_p, J_o the position and orientation columns of parameter i, h_i its half-width, u_i its
standardised deviation; the orientation term only with a limit θ_max). The largest contributors
that together make up ``share`` of Σ c_i are narrowed about their middles by ``factor``; the
others are kept. A set that already meets Y is returned unchanged (no loosening: the given set
is the designer's). The criterion is the verification's point estimate; the 95 % interval of every pose is
reported beside it with :meth:`YieldStudy.meets` (``verified``, ``consistent`` or ``below``).
Encoder resolutions are not re-imposed on narrowed joint tolerances.
Units: mm and rad.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from robotol.core.allocation.cost import cost_of
from robotol.core.allocation.yield_allocation import VERIFY_SEED
from robotol.core.distributions import StatisticalSettings, parameter_kind
from robotol.core.model import AllocationSettings, RobotStudy, Tolerance, tolerances_to_dict
from robotol.core.progress import ProgressCallback, report
from robotol.core.serial.yield_analysis import LinearYieldModel, YieldStudy, study_yield, toleranced

#: Seed of the auto-fix's Monte Carlo (pose k uses seed + k).
AUTOFIX_SEED = 2_000_003


@dataclass(frozen=True)
class YieldFixStep:
    """One Monte Carlo of the set and what was narrowed after it."""

    index: int
    min_yield: float
    worst_pose: int
    cost: float
    changed: tuple[str, ...]
    verified: bool = False

    def to_dict(self) -> dict[str, object]:
        """JSON entry of ``"steps"`` (``verified``: the yield is the verification's, else the step's)."""
        return {"index": self.index, "min_predicted": self.min_yield, "worst_pose": self.worst_pose,
                "cost": self.cost, "changed": list(self.changed), "verified": self.verified}


@dataclass(frozen=True)
class YieldAutofixResult:
    """The set after the yield auto-fix, its Monte Carlo at every pose and the steps taken.

    ``verification`` is the Monte Carlo of the final set (the one the last step judged).
    """

    study: RobotStudy
    tolerances: dict[str, Tolerance]
    target: float
    statistics: StatisticalSettings
    verification: YieldStudy
    steps: tuple[YieldFixStep, ...]
    cost_before: float
    cost_after: float
    notes: tuple[str, ...] = field(default=())

    @property
    def reached(self) -> bool:
        """True when every pose's estimated yield is ≥ the target."""
        return self.verification.min_yield >= self.target

    @property
    def verdict(self) -> str:
        """``"verified"``, ``"consistent"`` or ``"below"`` of the intervals against the target."""
        return self.verification.meets(self.target)

    @property
    def passed(self) -> bool:
        """True when the target is reached (point estimate ≥ Y at every pose)."""
        return self.reached

    def yield_dict(self) -> dict[str, object]:
        """The JSON ``"yield"`` object of the CLI contract (plus the steps)."""
        stats = self.statistics
        same = stats.link.shape == stats.joint.shape
        return {
            "target": self.target,
            "distribution": stats.link.shape if same else
            f"links {stats.link.shape}, joints {stats.joint.shape}",
            "sigmas": stats.link.sigmas if stats.link.shape == "normal" else None,
            "distributions": stats.to_dict(),
            "independent": True,
            "verdict": self.verdict,
            "reached": self.reached,
            "min_predicted": self.verification.min_yield,
            "worst_pose": self.verification.worst_pose,
            "samples": self.verification.samples,
            "poses": [p.to_dict() for p in self.verification.poses],
            "steps": [s.to_dict() for s in self.steps],
            "cost_before": self.cost_before,
            "cost_after": self.cost_after,
            "notes": list(self.notes),
        }

    def to_dict(self) -> dict[str, object]:
        """``autofix --yield Y --json``: the tolerances, cost and ``"yield"``."""
        return {"tolerances": tolerances_to_dict(self.tolerances), "cost": self.cost_after,
                "passed": self.passed, "yield": self.yield_dict()}


def contributions(study: RobotStudy, statistics: StatisticalSettings, q: Sequence[float]) -> dict[str, float]:
    """``c_i`` of the module docstring at pose ``q`` for every toleranced parameter (dimensionless)."""
    tols = toleranced(study.robot)
    ids = list(tols)
    if not ids:
        return {}
    model = LinearYieldModel.at(study.robot, q, ids)
    var = np.array([statistics.of(p).variance * tols[p].half_width ** 2 for p in ids])
    weight = np.sum(model.position**2, axis=0) / study.radius**2
    if study.max_angle is not None:
        weight = weight + np.sum(model.orientation**2, axis=0) / study.max_angle**2
    return {p: float(c) for p, c in zip(ids, weight * var, strict=True)}


def _largest(contrib: dict[str, float], share: float) -> tuple[str, ...]:
    """The fewest parameters, largest first, whose contributions make up ``share`` of the total."""
    total = sum(contrib.values())
    chosen: list[str] = []
    running = 0.0
    for pid, value in sorted(contrib.items(), key=lambda kv: -kv[1]):
        chosen.append(pid)
        running += value
        if running >= share * total:
            break
    return tuple(chosen)


def autofix_for_yield(
    study: RobotStudy,
    settings: AllocationSettings,
    statistics: StatisticalSettings,
    target: float,
    *,
    samples: int = 200_000,
    step_samples: int | None = None,
    seed: int = AUTOFIX_SEED,
    verify_seed: int = VERIFY_SEED,
    factor: float = 0.85,
    share: float = 0.5,
    max_steps: int = 60,
    progress: ProgressCallback | None = None,
) -> YieldAutofixResult:
    """Narrow ``study``'s tolerances until every pose's yield is ≥ ``target`` (module docstring).

    Parameters
    ----------
    study : RobotStudy
        The robot with the set to fix, r (mm), the orientation limit (rad) and survey poses.
    settings : AllocationSettings
        The cost model (the cost before and after is reported).
    statistics : StatisticalSettings
        The law of each parameter.
    target : float
        Y, 0.5 ≤ Y < 1.
    samples : int
        Robots per pose of the verification Monte Carlo (seed ``verify_seed + k`` at pose k).
    step_samples : int or None
        Robots per pose of each narrowing step's Monte Carlo (seed ``seed + k``; default
        ``samples // 10``, at least 1000).
    factor : float
        Each narrowing multiplies the chosen half-widths by this, 0 < factor < 1.
    share : float
        The narrowed parameters make up this share of the worst pose's error variance.
    max_steps : int
        Narrowings at most; the result says when the target is not reached.
    """
    if not 0.5 <= target < 1.0:
        raise ValueError(f"yield target must be at least 0.5 and below 1, got {target:g}")
    if not 0.0 < factor < 1.0:
        raise ValueError(f"narrowing factor must be between 0 and 1, got {factor:g}")
    if not 0.0 < share <= 1.0:
        raise ValueError(f"share must be in (0, 1], got {share:g}")
    if not study.poses:
        raise ValueError(f"robot {study.robot.name!r} has no survey pose to sample")
    if not toleranced(study.robot):
        raise ValueError(f"robot {study.robot.name!r} has no toleranced parameter to fix")
    step_samples = max(1000, samples // 10) if step_samples is None else step_samples
    current = study
    cost_before = cost_of(study.robot, study.robot.tolerances(), settings)
    steps: list[YieldFixStep] = []
    notes: list[str] = []
    verification: YieldStudy | None = None
    for index in range(max_steps + 1):
        report(progress, index, max_steps + 2)
        cost = cost_of(current.robot, current.robot.tolerances(), settings)
        judged = study_yield(current, statistics, samples=step_samples, seed=seed)
        verification = None
        if judged.min_yield >= target:
            verification = study_yield(current, statistics, samples=samples, seed=verify_seed)
            judged = verification
            if verification.min_yield >= target:
                steps.append(YieldFixStep(index, judged.min_yield, judged.worst_pose, cost, (), True))
                break
        worst = judged.worst_pose
        if index == max_steps:
            steps.append(YieldFixStep(index, judged.min_yield, worst, cost, (), verification is not None))
            notes.append(f"target {target:g} not reached after {max_steps} narrowings "
                         f"(lowest yield {judged.min_yield:.6g} at pose {worst + 1})")
            break
        chosen = _largest(contributions(current, statistics, current.poses[worst]), share)
        tols = current.robot.tolerances()
        narrowed = {p: Tolerance(tols[p].center - factor * tols[p].half_width,
                                 tols[p].center + factor * tols[p].half_width) for p in chosen}
        steps.append(YieldFixStep(index, judged.min_yield, worst, cost, chosen, verification is not None))
        current = current.with_robot(current.robot.with_tolerances(narrowed))
    if verification is None:  # the last step did not reach the verification: verify what is returned
        verification = study_yield(current, statistics, samples=samples, seed=verify_seed)
    report(progress, 1, 1)
    narrowed_joints = {p for step in steps for p in step.changed if parameter_kind(p) == "joint"}
    if settings.encoder_counts and narrowed_joints:
        notes.append("joint tolerances narrowed here are not rounded to the encoder resolutions")
    return YieldAutofixResult(
        study=current, tolerances=current.robot.tolerances(), target=float(target), statistics=statistics,
        verification=verification, steps=tuple(steps), cost_before=cost_before,
        cost_after=cost_of(current.robot, current.robot.tolerances(), settings), notes=tuple(notes))


__all__ = ["AUTOFIX_SEED", "YieldAutofixResult", "YieldFixStep", "autofix_for_yield", "contributions"]
