"""The delta robot over its work region: the worst-f search and the design over it.

The design of Eqs. 20–21 (delta paper) constrains ``f = |σ_XE| <= f_max`` at the
survey poses only. :func:`find_worst_f` samples the work region (the workspace
within ``theta_limits``, cut by :class:`~robotol.core.delta.model.DeltaWorkRegion`'s
cylinder), evaluates ``f`` of the current widths at every sample and polishes the
worst one; :func:`design_over_region` adds the worst poses found as survey poses
and designs again (cutting planes) until a fresh search finds none above ``f_max``.

A search is a lower bound: the poses it finds are real, the absence of a worse
one is not proven (verdict ``"searched"``, not ``"certified"``).

Units: millimetres and radians.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from robotol.core.delta.design import DeltaDesignResult

import numpy as np

from robotol.core.delta.deviation import deviation_jacobians, variance_weights
from robotol.core.delta.kinematics import in_workspace, sample_workspace
from robotol.core.delta.model import DeltaRobot, DeltaWorkRegion
from robotol.core.progress import ProgressCallback, report, wrap_progress

__all__ = ["DEFAULT_REGION_SAMPLES", "DeltaRegionDesign", "DeltaRegionSearch", "design_over_region",
           "find_worst_f", "region_of"]

#: Poses of the work region sampled by :func:`find_worst_f`.
DEFAULT_REGION_SAMPLES = 2000
#: Relative slack of ``f <= f_max`` (as the survey check's).
_SLACK = 1e-9


def region_of(robot: DeltaRobot) -> DeltaWorkRegion:
    """The robot's work region (the whole θ-limited workspace when none is given)."""
    return robot.work_region if robot.work_region is not None else DeltaWorkRegion()


@dataclass(frozen=True)
class DeltaRegionSearch:
    """The worst ``f`` found over the work region.

    Attributes
    ----------
    worst_xyz : tuple of float
        The pose with the largest ``f`` found, mm.
    max_f : float
        Its ``f`` (governing model), mm.
    f_max : float
    screened : int
        Poses sampled.
    exceeding : int
        Sampled poses with ``f > f_max``.
    failing : tuple of tuple of float
        Sampled poses above ``f_max``, worst first (at most 50).
    model : str
    seed : int
    """

    worst_xyz: tuple[float, float, float]
    max_f: float
    f_max: float
    screened: int
    exceeding: int
    failing: tuple[tuple[float, float, float], ...]
    model: str
    seed: int
    region: DeltaWorkRegion

    @property
    def passed(self) -> bool:
        """No pose found with f above f_max (mm); a search, not a proof."""
        return self.max_f <= self.f_max * (1 + _SLACK)

    @property
    def verdict(self) -> str:
        """``"fails"`` (a real pose above f_max) or ``"searched"`` (none found; not a proof)."""
        return "searched" if self.passed else "fails"

    def to_dict(self) -> dict[str, object]:
        """The JSON ``"workspace"`` entry of a delta robot (the CLI contract's keys)."""
        return {
            "verdict": self.verdict, "passed": self.passed, "upper_bound": None,
            "worst": {"xyz": list(self.worst_xyz), "f": self.max_f},
            "f_max": self.f_max, "screened": self.screened, "exceeding": self.exceeding,
            "model": self.model, "seed": self.seed, "region": self.region.to_dict(),
        }


def _weights(robot: DeltaRobot, points: np.ndarray, model: str,
             progress: ProgressCallback | None = None) -> np.ndarray:
    """``W[p, i]`` with ``f_p² = Σ_i W[p, i] t_i²``, shape (n, 7)."""
    spw = robot.sigma_per_width()
    out = np.empty((len(points), 7))
    for k, x in enumerate(points):
        jac = deviation_jacobians(robot.geometry, x, axial_a=robot.axial_a, axial_b=robot.axial_b)
        out[k] = variance_weights(jac, spw, model).sum(axis=0)
        if k % 50 == 0:
            report(progress, k + 1, len(points))
    report(progress, len(points), len(points))
    return out


def _inside(robot: DeltaRobot, region: DeltaWorkRegion, x: np.ndarray) -> bool:
    return bool(in_workspace(robot.geometry, x[None], robot.theta_limits)[0] and region.contains(x))


def _polish(robot: DeltaRobot, region: DeltaWorkRegion, x0: np.ndarray, widths: np.ndarray,
            model: str) -> tuple[np.ndarray, float]:
    """Nelder–Mead ascent of ``f`` from ``x0`` inside the region (outside counts as −∞)."""
    from scipy.optimize import minimize

    t2 = widths**2

    def negative(x: np.ndarray) -> float:
        if not _inside(robot, region, x):
            return 1e9
        return -float(np.sqrt(_weights(robot, x[None], model)[0] @ t2))

    res = minimize(negative, x0, method="Nelder-Mead",
                   options={"maxfev": 200, "xatol": 1e-3, "fatol": 1e-9, "initial_simplex":
                            x0 + np.vstack([np.zeros(3), 2.0 * np.eye(3)])})
    best = res.x if res.fun < negative(x0) else x0
    return best, -negative(best)


def find_worst_f(robot: DeltaRobot, *, samples: int = DEFAULT_REGION_SAMPLES, seed: int = 0,
                 model: str | None = None, polish: bool = True,
                 progress: ProgressCallback | None = None) -> DeltaRegionSearch:
    """Search the work region for the pose of largest ``f = |σ|`` (Eq. 21) of the robot's widths.

    Parameters
    ----------
    robot : DeltaRobot
        Its tolerances, ``theta_limits`` and ``work_region`` (None: the θ-limited workspace).
    samples : int
        Uniform random poses of the region (rejection sampling in its cylinder).
    seed : int
    model : {"closed_loop", "centroid"}, optional
        Governing σ model (default ``robot.model``).
    polish : bool
        Refine the worst sample by a local search.

    Returns
    -------
    DeltaRegionSearch
    """
    model = robot.model if model is None else model
    region = region_of(robot)
    points = sample_workspace(robot.geometry, int(samples), seed=seed, theta_limits=robot.theta_limits,
                              radius=region.radius, z_range=region.z_range)
    weights = _weights(robot, points, model, wrap_progress(progress, 0.0, 0.9))
    widths = robot.widths
    f = np.sqrt(weights @ widths**2)
    order = np.argsort(-f)
    worst, max_f = points[order[0]], float(f[order[0]])
    if polish:
        worst, max_f = _polish(robot, region, worst, widths, model)
    limit = robot.f_max * (1 + _SLACK)
    failing = [tuple(float(v) for v in points[i]) for i in order[:50] if f[i] > limit]
    if max_f > limit and tuple(worst) not in failing:
        failing.insert(0, tuple(float(v) for v in worst))
    report(progress, 1, 1)
    return DeltaRegionSearch(
        worst_xyz=tuple(float(v) for v in worst), max_f=max_f, f_max=robot.f_max,  # type: ignore[arg-type]
        screened=len(points), exceeding=int(np.sum(f > limit)), failing=tuple(failing),  # type: ignore[arg-type]
        model=model, seed=seed, region=region)


@dataclass(frozen=True)
class DeltaRegionDesign:
    """The design over the work region: the cutting-plane rounds and the last search.

    Attributes
    ----------
    robot : DeltaRobot
        With the final tolerances and the *original* survey poses.
    design : DeltaDesignResult
        The last round's design (its robot carries the added poses).
    search : DeltaRegionSearch
        A fresh search (another seed) of the final widths.
    rounds : tuple of dict
        ``{"round", "poses", "max_f", "passed"}`` per round.
    added_poses : tuple of (x, y, z)
    """

    robot: DeltaRobot
    design: DeltaDesignResult
    search: DeltaRegionSearch
    rounds: tuple[dict[str, Any], ...]
    added_poses: tuple[tuple[float, float, float], ...]

    @property
    def passed(self) -> bool:
        """The search over the region found nothing above f_max and the design meets it."""
        return self.search.passed and all(self.design.f <= self.robot.f_max * (1 + 1e-6))


def design_over_region(robot: DeltaRobot, *, rounds: int = 8, samples: int = DEFAULT_REGION_SAMPLES,
                       add_per_round: int = 3, seed: int = 0, model: str | None = None,
                       progress: ProgressCallback | None = None) -> DeltaRegionDesign:
    """Design the tolerances (Eqs. 20–21) so that ``f <= f_max`` over the work region.

    Each round designs on the survey poses plus the poses added so far, searches the
    region's samples (the variance weights are computed once) and adds the
    ``add_per_round`` worst poses above ``f_max``; when none is left a fresh search
    with seed ``seed + 1`` and its local polish decides (its worst pose is added and
    the loop goes on if it fails).
    """
    from robotol.core.delta.design import design_tolerances

    model = robot.model if model is None else model
    region = region_of(robot)
    points = sample_workspace(robot.geometry, int(samples), seed=seed, theta_limits=robot.theta_limits,
                              radius=region.radius, z_range=region.z_range)
    weights = _weights(robot, points, model, wrap_progress(progress, 0.0, 0.4))
    added: list[tuple[float, float, float]] = []
    history: list[dict[str, Any]] = []
    limit = robot.f_max * (1 + _SLACK)
    design = None
    search = None
    for k in range(int(rounds)):
        current = replace(robot, poses=robot.poses + tuple(added))
        design = design_tolerances(current, model=model,
                                   progress=wrap_progress(progress, 0.4 + 0.5 * k / rounds,
                                                          0.4 + 0.5 * (k + 1) / rounds))
        f = np.sqrt(weights @ design.widths**2)
        order = np.argsort(-f)
        new = [tuple(float(v) for v in points[i]) for i in order[:add_per_round] if f[i] > limit]
        if not new:
            search = find_worst_f(replace(robot, features=design.robot.features), samples=samples,
                                  seed=seed + 1, model=model)
            if not search.passed:
                new = [search.worst_xyz]
        history.append({"round": k + 1, "poses": len(current.poses), "max_f": float(f.max()),
                        "search_max_f": None if search is None or new else search.max_f,
                        "added": len(new), "passed": not new})
        if not new:
            break
        search = None
        added += [q for q in new if q not in added]  # type: ignore[misc]
    assert design is not None
    if search is None:
        search = find_worst_f(replace(robot, features=design.robot.features), samples=samples,
                              seed=seed + 1, model=model)
    report(progress, 1, 1)
    final = replace(robot, features=design.robot.features)
    return DeltaRegionDesign(robot=final, design=design, search=search, rounds=tuple(history),
                             added_poses=tuple(added))
