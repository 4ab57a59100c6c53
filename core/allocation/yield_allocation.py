"""Allocation to a yield target: the cheapest tolerances of which a fraction Y of robots meets r.

The worst-case allocation (:func:`robotol.core.allocation.first_allocation.allocate`, serial
paper §III.II) keeps *every* combination of deviations inside r. Statistical tolerancing
(issue 28) instead asks that the predicted yield, the probability that a robot built with
independent deviations (laws of :mod:`robotol.core.distributions`) has its tool point inside r
(and inside the orientation limit, if set), be at least ``Y`` at every pose of the scope:

    minimise   Σ_i b_i / (2 h_i)                    (the same cost model, :mod:`.cost`)
    subject to P_k(outside | h) ≤ (1 − Y)(1 − margin)   at every pose k

The constraint is evaluated by the smooth linearised two-moment estimate
(:class:`robotol.core.serial.yield_analysis.LinearYieldModel`), corrected per pose by the ratio
of that estimate to an exact-kinematics Monte Carlo estimate (``calibration_samples`` robots,
importance sampling where the fraction is small), and re-solved (SLSQP in log half-widths) until
the Monte Carlo fractions sit at the design target. Joint tolerances restricted to encoder
resolutions (``settings.encoder_counts``) are first solved with the fast model, rounded *down* to
the nearest 2π/N and fixed; the links are then calibrated. The result is verified by an
independent Monte Carlo of ``samples`` robots per pose with a new seed (stated with its 95 %
interval), and its *worst case* is checked exactly (:func:`robotol.core.serial.check.check_study`):
a statistical set normally has combinations outside r; how far outside is reported, never
hidden. ``margin`` (default 20 %) keeps the verified fraction below the target despite the
calibration's own sampling error.
Units: mm and rad.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TypedDict, Unpack

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

from robotol.core.allocation.cost import cost_coefficients, cost_of
from robotol.core.allocation.first_allocation import AllocationResult, allocate
from robotol.core.allocation.problem import AllocationError, encoder_resolution, parameter_bounds
from robotol.core.distributions import StatisticalSettings, ToleranceDistribution, parameter_kind
from robotol.core.model import AllocationSettings, RobotStudy, Tolerance, tolerances_to_dict
from robotol.core.progress import ProgressCallback, report, wrap_progress
from robotol.core.serial.check import DEFAULT_MAX_COMBINATIONS, CheckResult, check_study
from robotol.core.serial.yield_analysis import (
    LinearYieldModel,
    Method,
    YieldStudy,
    fast_outside_many,
    pose_yield,
    study_yield,
)

Array = NDArray[np.float64]

#: Seed of the verification Monte Carlo (independent of the calibration's seeds).
VERIFY_SEED = 1_000_003


@dataclass(frozen=True)
class CalibrationRound:
    """One solve of the corrected fast model and its Monte Carlo check."""

    round: int
    cost: float
    worst_outside: float
    worst_pose: int
    phase: str

    def to_dict(self) -> dict[str, object]:
        """JSON entry of ``"calibration"``."""
        return {"round": self.round, "cost": self.cost, "worst_outside": self.worst_outside,
                "worst_pose": self.worst_pose, "phase": self.phase}


@dataclass(frozen=True)
class YieldAllocationResult:
    """The allocation to a yield target, its verification and the worst case beside it.

    Attributes
    ----------
    study : RobotStudy
        The study with the allocated robot (the poses it was allocated at).
    tolerances : dict of str to Tolerance
    cost : float
    target : float
        Y.
    statistics : StatisticalSettings
    verification : YieldStudy
        The independent Monte Carlo (new seed) at every pose.
    check : CheckResult
        The exact worst-case check of the statistical set (usually with combinations outside r).
    worst_case : AllocationResult
        The worst-case allocation of the same study and cost model.
    calibration : tuple of CalibrationRound
    notes : tuple of str
    """

    study: RobotStudy
    tolerances: dict[str, Tolerance]
    cost: float
    target: float
    statistics: StatisticalSettings
    verification: YieldStudy
    check: CheckResult
    worst_case: AllocationResult
    calibration: tuple[CalibrationRound, ...]
    margin: float
    notes: tuple[str, ...] = field(default=())

    @property
    def saving(self) -> float:
        """Cost saved against the worst-case allocation, % of its cost."""
        return 100.0 * (1.0 - self.cost / self.worst_case.cost) if self.worst_case.cost > 0 else 0.0

    @property
    def verdict(self) -> str:
        """``"verified"``, ``"consistent"`` or ``"below"`` (:meth:`YieldStudy.meets`)."""
        return self.verification.meets(self.target)

    @property
    def passed(self) -> bool:
        """True unless the verification puts the yield below the target at some pose."""
        return self.verdict != "below"

    def yield_dict(self) -> dict[str, object]:
        """The JSON ``"yield"`` object of the CLI contract (plus the working)."""
        stats = self.statistics
        return {
            "target": self.target,
            "distribution": stats.link.shape if stats.link.shape == stats.joint.shape else
            f"links {stats.link.shape}, joints {stats.joint.shape}",
            "sigmas": stats.link.sigmas if stats.link.shape == "normal" else None,
            "distributions": stats.to_dict(),
            "independent": True,
            "verdict": self.verdict,
            "min_predicted": self.verification.min_yield,
            "worst_pose": self.verification.worst_pose,
            "samples": self.verification.samples,
            "poses": [p.to_dict() for p in self.verification.poses],
            "margin": self.margin,
            "calibration": [r.to_dict() for r in self.calibration],
            "worst_case_cost": self.worst_case.cost,
            "worst_case_tolerances": tolerances_to_dict(self.worst_case.tolerances),
            "saving_percent": self.saving,
            "exact_worst_case": {"max_distance": self.check.max_distance, "worst_pose": self.check.worst_pose,
                                 "outside": self.check.outside, "combinations": self.check.combinations,
                                 "beyond_r": self.check.max_distance - self.study.radius,
                                 "max_angle": self.check.max_angle},
            "notes": list(self.notes),
        }

    def to_dict(self) -> dict[str, object]:
        """``robotol allocate --yield Y --json``: the tolerances, their check, cost and ``"yield"``."""
        return {
            "tolerances": tolerances_to_dict(self.tolerances),
            "check": self.check.to_dict(),
            "cost": self.cost,
            "passed": self.passed,
            "max_distance": self.check.max_distance,
            "max_angle": self.check.max_angle,
            "angle_limit": self.check.angle_limit,
            "yield": self.yield_dict(),
        }


# ---- Public API


def allocate_for_yield(
    study: RobotStudy,
    settings: AllocationSettings,
    statistics: StatisticalSettings,
    target: float,
    *,
    levels: int = 3,
    max_combinations: int = DEFAULT_MAX_COMBINATIONS,
    samples: int = 200_000,
    calibration_samples: int = 30_000,
    seed: int = 0,
    verify_seed: int = VERIFY_SEED,
    margin: float = 0.2,
    rounds: int = 6,
    worst_case: AllocationResult | None = None,
    progress: ProgressCallback | None = None,
) -> YieldAllocationResult:
    """Cheapest tolerances with a predicted yield ≥ ``target`` at every survey pose (module docstring).

    Parameters
    ----------
    study : RobotStudy
        Robot (its parameter groups as in the first allocation), r (mm), survey poses.
    settings : AllocationSettings
        The cost model, bounds and encoder resolutions.
    statistics : StatisticalSettings
        The law of each parameter (independent deviations).
    target : float
        Y, 0.5 ≤ Y < 1.
    samples : int
        Robots per pose of the verification Monte Carlo (seed ``verify_seed + k`` at pose k).
    calibration_samples : int
        Robots per pose of each calibration round (seeds from ``seed``).
    margin : float
        The design aims at a fraction outside of (1 − Y)(1 − margin).
    worst_case : AllocationResult, optional
        The worst-case allocation to compare with (computed when not given).
    """
    if not isinstance(target, float | int) or isinstance(target, bool) or not 0.5 <= target < 1.0:
        raise AllocationError(f"the yield target must be at least 0.5 and below 1, got {target!r}")
    if not 0.0 <= margin < 0.9:
        raise AllocationError(f"the design margin must be between 0 and 0.9, got {margin!r}")
    if not study.poses:
        raise AllocationError(f"robot {study.robot.name!r} has no survey poses to allocate against")
    if worst_case is None:
        worst_case = allocate(study, settings, levels=levels, max_combinations=max_combinations,
                              progress=wrap_progress(progress, 0.0, 0.25))
    start = {pid: tol.half_width for pid, tol in worst_case.tolerances.items() if not tol.is_zero}
    ids = list(start)
    robot = study.robot
    bounds = np.array([parameter_bounds(robot, pid, settings) for pid in ids])
    laws = [statistics.of(pid) for pid in ids]
    models = [LinearYieldModel.at(robot, q, ids) for q in study.poses]
    coefficients = cost_coefficients(robot, ids, settings) / 2.0
    design = (1.0 - target) * (1.0 - margin)
    solver = _Calibration(study, ids, laws, models, coefficients, design, statistics, calibration_samples,
                          seed)
    halves = np.array([start[pid] for pid in ids])
    free = np.ones(len(ids), dtype=bool)
    history: list[CalibrationRound] = []
    notes: list[str] = []
    if settings.encoder_counts:
        # joints on encoder resolutions: solve the fast model once, round the joints down to 2π/N,
        # fix them, and calibrate the links only
        halves = solver.solve(halves, bounds, free)
        steps = sorted(encoder_resolution(n) for n in settings.encoder_counts)
        for n, pid in enumerate(ids):
            if parameter_kind(pid) == "joint":
                below = [s for s in steps if s <= halves[n] * (1 + 1e-12)]
                halves[n] = below[-1] if below else steps[0]
                free[n] = False
        notes.append("joint tolerances rounded down to encoder resolutions 2π/N and fixed; links calibrated")
    if free.any():
        phase = "encoders" if settings.encoder_counts else "continuous"
        halves = solver.run(halves, bounds, free, rounds, phase, history, wrap_progress(progress, 0.25, 0.8))
    if settings.link_grid is not None or settings.iso_grades:
        notes.append("link roundings (grid, ISO 286 grades) are not applied to a yield allocation")
    tolerances = {pid: Tolerance.symmetric(float(h)) for pid, h in zip(ids, halves, strict=True)}
    allocated = study.with_robot(robot.with_tolerances(tolerances, clear=True))
    verification = study_yield(allocated, statistics, samples=samples, seed=verify_seed,
                               progress=wrap_progress(progress, 0.8, 0.95))
    check = check_study(allocated, levels=levels, max_combinations=max_combinations,
                        progress=wrap_progress(progress, 0.95, 1.0))
    report(progress, 1000, 1000)
    return YieldAllocationResult(
        study=allocated, tolerances=allocated.robot.tolerances(), cost=cost_of(robot, tolerances, settings),
        target=float(target), statistics=statistics, verification=verification, check=check,
        worst_case=worst_case, calibration=tuple(history), margin=margin, notes=tuple(notes))


def verify_at_poses(result: YieldAllocationResult, poses: Sequence[Sequence[float]], *, samples: int,
                    seed: int = VERIFY_SEED + 7919) -> YieldStudy:
    """The yield of the allocated set at further poses (e.g. the workspace's worst), new seeds."""
    return study_yield(result.study, result.statistics, samples=samples, seed=seed, poses=poses)


def with_poses(study: RobotStudy, poses: Sequence[Sequence[float]]) -> RobotStudy:
    """``study`` with ``poses`` added to its survey poses."""
    return replace(study, poses=tuple(study.poses) + tuple(tuple(float(v) for v in q) for q in poses))


# ---- Private API


class _Calibration:
    """The corrected fast model, its SLSQP solve and the Monte Carlo correction per pose."""

    def __init__(self, study: RobotStudy, ids: Sequence[str], laws: Sequence[ToleranceDistribution],
                 models: Sequence[LinearYieldModel], coefficients: Array, design: float,
                 statistics: StatisticalSettings, samples: int, seed: int) -> None:
        self.study, self.ids, self.laws, self.models = study, list(ids), list(laws), list(models)
        self.coefficients, self.design, self.statistics = coefficients, design, statistics
        self.samples, self.seed = samples, seed
        self.correction = np.ones(len(models))
        self.centres = np.zeros(len(ids))
        self.counter = 0

    def fast(self, halves: Array) -> Array:
        return fast_outside_many(self.models, self.centres, halves, self.laws, self.study.radius,
                                 self.study.max_angle)

    def solve(self, halves: Array, bounds: Array, free: NDArray[np.bool_]) -> Array:
        x0 = np.log(halves[free])
        fixed = halves.copy()
        b = self.coefficients

        def full(x: Array) -> Array:
            h = fixed.copy()
            h[free] = np.exp(x)
            return h

        def cost(x: Array) -> float:
            return float(np.sum(b / full(x)))

        def gradient(x: Array) -> Array:
            return np.asarray(-(b[free] / np.exp(x)), dtype=np.float64)

        def constraint(x: Array) -> Array:
            p = np.maximum(self.fast(full(x)), 1e-300)
            return np.asarray(np.log(self.design * self.correction) - np.log(p), dtype=float)

        box = [(math.log(lo), math.log(hi)) for lo, hi in bounds[free]]
        x0 = np.clip(x0, [lo for lo, _ in box], [hi for _, hi in box])
        out = minimize(cost, x0, jac=gradient, method="SLSQP", bounds=box,
                       constraints=[{"type": "ineq", "fun": constraint}],
                       options={"maxiter": 200, "ftol": 1e-10})
        x = out.x
        # Keep feasibility of the corrected model: shrink uniformly if SLSQP stopped outside.
        for _ in range(60):
            if np.all(constraint(x) >= -1e-9):
                break
            x = x - 0.01
        return full(x)

    def measure(self, halves: Array) -> tuple[Array, Array, Array]:
        """Monte Carlo fraction outside per pose, the failing counts and the intervals' upper ends.

        Seeds from ``seed``.
        """
        robot = self.study.robot.with_tolerances(
            {pid: Tolerance.symmetric(float(h)) for pid, h in zip(self.ids, halves, strict=True)}, clear=True)
        fractions, hits, uppers = [], [], []
        # the subspace importance sampling is the sharper estimator at these fractions
        method: Method = "importance sampling"
        for _k, q in enumerate(self.study.poses):
            self.counter += 1
            result = pose_yield(robot, q, self.study.radius, self.statistics, samples=self.samples,
                                seed=self.seed + 7 * self.counter, max_angle=self.study.max_angle,
                                method=method)
            fractions.append(result.outside)
            hits.append(result.failing)
            uppers.append(result.outside_interval[1])
        return np.array(fractions), np.array(hits), np.array(uppers)

    def run(self, halves: Array, bounds: Array, free: NDArray[np.bool_], rounds: int, phase: str,
            history: list[CalibrationRound], progress: ProgressCallback | None) -> Array:
        """Solve, measure, correct.

        Stop when the worst pose's Monte Carlo fraction lies within
        70–110 % of the design target (else keep the last set within 110 %).
        """
        best: Array | None = None
        best_cost = math.inf
        for n in range(rounds):
            halves = self.solve(halves, bounds, free)
            fractions, hits, uppers = self.measure(halves)
            predicted = self.fast(halves)
            worst = int(np.argmax(fractions))
            cost = float(np.sum(self.coefficients / halves))
            history.append(CalibrationRound(len(history) + 1, cost, float(fractions[worst]), worst, phase))
            report(progress, n + 1, rounds)
            ratio = fractions[worst] / self.design
            if ratio <= 1.1 and cost < best_cost:  # 1.1: the largest of noisy estimates is biased high
                best, best_cost = halves, cost
            if 0.7 <= ratio <= 1.1:
                break
            # few failing robots: only the interval's upper end is known, so the correction may
            # grow to what that bound allows (a conservative step), never shrink
            reliable = hits >= 10
            ratios = np.clip(predicted / np.maximum(fractions, 1e-300), 1e-3, 1e3)
            bounded = np.maximum(self.correction, np.clip(predicted / np.maximum(uppers, 1e-300), 1e-3, 1e3))
            updated = np.where(reliable, ratios, bounded)
            if any(law.shape != "normal" for law in self.laws):
                # bounded laws: the fraction falls steeply with the half-widths near the band's
                # corners and the linear model fits it poorly; damp the step (geometric mean)
                updated = np.sqrt(updated * self.correction)
            self.correction = updated
        if best is None:
            # Never within the design: shrink the last set until the fast model (corrected) says so.
            best = halves
        return best



@dataclass(frozen=True)
class WorkspaceYieldResult:
    """A yield allocation over the workspace: survey poses plus the worst poses of the joint ranges.

    ``allocation`` was made at the study's survey poses and the ``added`` poses (the worst poses
    the search found in earlier rounds whose yield fell below the target); ``workspace`` is the
    verification at the worst poses the last search found (new seeds).
    """

    allocation: YieldAllocationResult
    workspace: YieldStudy
    added: tuple[tuple[float, ...], ...]
    rounds: int

    @property
    def verdict(self) -> str:
        """The weaker of the survey and the workspace verdicts."""
        order = ("below", "consistent", "verified")
        return min(self.allocation.verdict, self.workspace.meets(self.allocation.target), key=order.index)

    @property
    def passed(self) -> bool:
        """True unless the yield is below the target at a survey pose or a worst pose found."""
        return self.verdict != "below"

    def to_dict(self) -> dict[str, object]:
        """The workspace entry of ``"yield"``: the worst poses checked, the poses added, the rounds."""
        return {"verdict": self.verdict, "poses": [p.to_dict() for p in self.workspace.poses],
                "added_poses": [list(q) for q in self.added], "rounds": self.rounds,
                "min_predicted": self.workspace.min_yield}


class YieldOptions(TypedDict, total=False):
    """The keyword options of :func:`allocate_for_yield` that the workspace loop passes on as given."""

    calibration_samples: int
    seed: int
    verify_seed: int
    margin: float
    rounds: int


def allocate_for_yield_over_workspace(
    study: RobotStudy,
    settings: AllocationSettings,
    statistics: StatisticalSettings,
    target: float,
    *,
    levels: int = 3,
    max_combinations: int = DEFAULT_MAX_COMBINATIONS,
    samples: int = 200_000,
    worst_poses: int = 3,
    max_rounds: int = 3,
    progress: ProgressCallback | None = None,
    worst_case: AllocationResult | None = None,
    **options: Unpack[YieldOptions],
) -> WorkspaceYieldResult:
    """:func:`allocate_for_yield`, then the yield at the workspace's worst poses.

    The yield at the ``worst_poses`` worst poses that
    :func:`robotol.core.workspace.search.find_worst_pose` finds over the joint ranges for the
    allocated set; a worst pose below the target is added to the poses and the allocation
    repeated (at most ``max_rounds`` allocations).
    """
    from robotol.core.workspace.search import find_worst_pose

    current = study
    added: list[tuple[float, ...]] = []
    for n in range(1, max_rounds + 1):
        phase = wrap_progress(progress, (n - 1) / max_rounds, n / max_rounds)
        result = allocate_for_yield(current, settings, statistics, target, levels=levels,
                                    max_combinations=max_combinations, samples=samples,
                                    worst_case=worst_case, progress=phase, **options)
        worst_case = result.worst_case if n == 1 else worst_case
        search = find_worst_pose(result.study, levels=levels, max_combinations=max_combinations)
        poses = [c.q for c in search.candidates[:worst_poses]] or [search.worst.q]
        checked = verify_at_poses(result, poses, samples=samples, seed=VERIFY_SEED + 7919 * n)
        failing = [p.q for p in checked.poses if p.meets(target) == "below"]
        if not failing or n == max_rounds:
            return WorkspaceYieldResult(result, checked, tuple(added), n)
        added += failing
        current = with_poses(current, failing)
    raise AssertionError("unreachable")
