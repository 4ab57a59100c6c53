"""The delta robot over its work region: the worst-f search and the design over it.

The design of Eqs. 20–21 (delta paper) constrains ``f = |σ_XE| <= f_max`` at the
survey poses only. :func:`find_worst_f` samples the work region (the workspace
within ``theta_limits``, cut by :class:`~robotol.core.delta.model.DeltaWorkRegion`'s
cylinder) and its boundary (the two rims, the side and the two discs, where the maxima
of ``f`` usually lie), evaluates ``f`` of the current widths at every sample and polishes
the worst one with :func:`robotol.core.optimize.polish.polish_maximum`.

:func:`design_over_region` designs on the survey poses plus the worst poses found
(cutting planes), to ``f_max (1 − margin)``, and ends with the proof of
:func:`robotol.core.delta.region_certificate.certify_region`: CERTIFIED, FAILS (a pose
above ``f_max``) or NOT PROVEN (``"undecided"``, its bound and gap stated). Poses above the
design's target that the certificate's search finds are added and the design repeated,
until it certifies or a stated reason stops it (the rounds are spent, or the certificate's
worst poses already meet the target so that no cut can help).

A search alone is a lower bound: the poses it finds are real, the absence of a worse
one is not proven (verdict ``"searched"``, not ``"certified"``).

Units: millimetres and radians.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from robotol.core.delta.design import DeltaDesignResult

import numpy as np

from robotol.core.delta.deviation import deviation_jacobians, variance_weights
from robotol.core.delta.kinematics import in_workspace, sample_workspace
from robotol.core.delta.model import DeltaRobot, DeltaWorkRegion
from robotol.core.delta.region_certificate import (
    DEFAULT_REGION_BUDGET,
    RegionCertificate,
    certify_region,
    region_cylinder,
    region_f,
)
from robotol.core.progress import ProgressCallback, report, wrap_progress

__all__ = ["DEFAULT_DESIGN_MARGIN", "DEFAULT_REGION_SAMPLES", "DeltaRegionDesign", "DeltaRegionSearch",
           "boundary_points", "design_over_region", "find_worst_f", "region_of"]

#: Poses of the work region sampled by :func:`find_worst_f`.
DEFAULT_REGION_SAMPLES = 2000
#: Relative slack of ``f <= f_max`` (as the survey check's).
_SLACK = 1e-9
#: The region design aims at ``f_max (1 − margin)`` at its cut poses, so that the certificate's
#: bound (which exceeds the true maximum by a little on every cell) can close below ``f_max``.
DEFAULT_DESIGN_MARGIN = 2e-3
#: Boundary poses per rim (and per side/disc ring) added to the samples.
_RIM_POINTS = 720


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


def boundary_points(robot: DeltaRobot, per_rim: int = _RIM_POINTS) -> np.ndarray:
    """Poses on the region's boundary: both rims, three rings of the side, rings of both discs.

    Deterministic (evenly spaced azimuths, half a step apart from ring to ring), filtered to
    the θ-limited workspace; shape (m, 3), mm.
    """
    radius, zlo, zhi = region_cylinder(robot)
    az = np.linspace(-np.pi, np.pi, int(per_rim), endpoint=False)
    rings = [(radius, zlo), (radius, zhi)] + [(radius, zlo + f * (zhi - zlo)) for f in (0.25, 0.5, 0.75)]
    rings += [(f * radius, z) for f in (0.25, 0.5, 0.75) for z in (zlo, zhi)]
    pts = []
    for k, (r, z) in enumerate(rings):
        a = az + (0.5 * (k % 2)) * (2 * np.pi / per_rim)
        pts.append(np.stack([r * np.cos(a), r * np.sin(a), np.full_like(a, z)], axis=1))
    p = np.concatenate(pts)
    return p[in_workspace(robot.geometry, p, robot.theta_limits)]


def _polish(robot: DeltaRobot, region: DeltaWorkRegion, x0: np.ndarray, widths: np.ndarray,
            model: str) -> tuple[np.ndarray, float]:
    """Bounded local ascent of ``f`` from ``x0`` (±10 mm) inside the region (outside counts as −1)."""
    from robotol.core.optimize.polish import polish_maximum

    def objective(x: np.ndarray) -> float:
        if not _inside(robot, region, x):
            return -1.0
        return float(region_f(robot, x[None], widths=widths, model=model)[0])

    res = polish_maximum(objective, x0, x0 - 10.0, x0 + 10.0, max_evaluations=200)
    return res.x, float(res.value)


def find_worst_f(robot: DeltaRobot, *, samples: int = DEFAULT_REGION_SAMPLES, seed: int = 0,
                 model: str | None = None, polish: bool = True,
                 progress: ProgressCallback | None = None) -> DeltaRegionSearch:
    """Search the work region for the pose of largest ``f = |σ|`` (Eq. 21) of the robot's widths.

    Parameters
    ----------
    robot : DeltaRobot
        Its tolerances, ``theta_limits`` and ``work_region`` (None: the θ-limited workspace).
    samples : int
        Uniform random poses of the region (rejection sampling in its cylinder); the
        boundary poses of :func:`boundary_points` are searched too.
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
    points = np.concatenate([points, boundary_points(robot)])
    report(progress, 1, 2)
    widths = robot.widths
    f = region_f(robot, points, widths=widths, model=model)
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
    """The design over the work region: the cutting-plane rounds and the certificate.

    Attributes
    ----------
    robot : DeltaRobot
        With the final tolerances and the *original* survey poses.
    design : DeltaDesignResult
        The last round's design (its robot carries the added poses).
    certificate : RegionCertificate
        The verdict of the final widths over the region (CERTIFIED, FAILS or NOT PROVEN).
    rounds : tuple of dict
        ``{"round", "poses", "max_f", "certificate", "added", "passed"}`` per round.
    added_poses : tuple of (x, y, z)
    margin : float
        The design aimed at ``f_max (1 − margin)`` at its poses.
    reason : str
        Why the loop stopped, in words.
    """

    robot: DeltaRobot
    design: DeltaDesignResult
    certificate: RegionCertificate
    rounds: tuple[dict[str, object], ...]
    added_poses: tuple[tuple[float, float, float], ...]
    margin: float
    reason: str

    @property
    def verdict(self) -> str:
        """The certificate's verdict: ``"certified"``, ``"fails"`` or ``"undecided"`` (not proven)."""
        return self.certificate.verdict

    @property
    def passed(self) -> bool:
        """The region is CERTIFIED and the design meets ``f_max`` at its poses."""
        return self.certificate.passed and all(self.design.f <= self.robot.f_max * (1 + 1e-6))

    def to_dict(self) -> dict[str, object]:
        """The ``delta-design --json`` document in workspace scope: the design, then the region.

        Adds to :meth:`DeltaDesignResult.to_dict` ``"scope"``, ``"workspace"`` (the certificate),
        ``"rounds"``, ``"added_poses"``, ``"survey_poses"``, ``"margin"``, ``"reason"``,
        ``"verdict"`` (``"pass"``, ``"fail"`` or ``"not_proven"``) and ``"passed"``.
        """
        doc = self.design.to_dict()
        check = doc["check"]  # DeltaCheck.to_dict(): always a dict
        survey_passed = isinstance(check, dict) and bool(check["passed"])
        verdict = {"certified": "pass", "fails": "fail"}.get(self.verdict, "not_proven")
        doc.update({
            "robot": self.robot.name, "scope": "workspace", "workspace": self.certificate.to_dict(),
            "rounds": list(self.rounds), "added_poses": [list(p) for p in self.added_poses],
            "survey_poses": len(self.robot.poses), "margin": self.margin, "reason": self.reason,
            "verdict": verdict if survey_passed else "fail",
            "passed": bool(survey_passed and self.certificate.passed),
        })
        return doc


def design_over_region(robot: DeltaRobot, *, rounds: int = 8, samples: int = DEFAULT_REGION_SAMPLES,
                       add_per_round: int = 3, seed: int = 0, model: str | None = None,
                       budget: int = DEFAULT_REGION_BUDGET, margin: float = DEFAULT_DESIGN_MARGIN,
                       progress: ProgressCallback | None = None) -> DeltaRegionDesign:
    """Design the tolerances (Eqs. 20–21) so that ``f <= f_max`` over the work region, and prove it.

    Each round designs on the survey poses plus the poses added so far, to the target
    ``f_max (1 − margin)``, and screens the region's samples and boundary poses
    (:func:`boundary_points`); the ``add_per_round`` worst poses above the target are added.
    When the screen finds none, :func:`~robotol.core.delta.region_certificate.certify_region`
    decides: CERTIFIED ends the loop; otherwise its polished worst poses (one per first cell,
    on the rims and faces where they lie) that exceed the target are added and the loop goes
    on. It stops with a stated reason when the rounds are spent or no pose above the target is
    left to add (the certificate then says NOT PROVEN with its bound, or FAILS).

    Parameters
    ----------
    robot : DeltaRobot
    rounds : int
        Most designs.
    samples : int
        Random poses of the region screened each round (drawn once, ``seed``).
    add_per_round : int
    seed : int
    model : {"closed_loop", "centroid"}, optional
    budget : int
        Cells per certificate (see :func:`~robotol.core.delta.region_certificate.certify_region`).
    margin : float
        Relative design margin below ``f_max`` (0 <= margin < 1).
    progress : callable, optional

    Returns
    -------
    DeltaRegionDesign
    """
    from robotol.core.delta.design import design_tolerances

    if not 0.0 <= margin < 1.0:
        raise ValueError(f"margin: expected 0 <= margin < 1, got {margin}")
    model = robot.model if model is None else model
    region = region_of(robot)
    points = sample_workspace(robot.geometry, int(samples), seed=seed, theta_limits=robot.theta_limits,
                              radius=region.radius, z_range=region.z_range)
    points = np.concatenate([points, boundary_points(robot)])
    report(progress, 1, 10)
    target_robot = replace(robot, f_max=robot.f_max * (1.0 - margin))
    target = target_robot.f_max * (1 + 1e-6)
    added: list[tuple[float, float, float]] = []
    history: list[dict[str, object]] = []
    design = None
    certificate: RegionCertificate | None = None
    reason = f"the budget of {int(rounds)} rounds was spent"
    for k in range(int(rounds)):
        current = replace(target_robot, poses=robot.poses + tuple(added))
        design = design_tolerances(current, model=model,
                                   progress=wrap_progress(progress, 0.1 + 0.8 * k / rounds,
                                                          0.1 + 0.8 * (k + 0.5) / rounds))
        f = region_f(robot, points, widths=design.widths, model=model)
        order = np.argsort(-f, kind="stable")
        new: list[tuple[float, float, float]] = [
            (float(points[i][0]), float(points[i][1]), float(points[i][2]))
            for i in order[:add_per_round] if f[i] > target]
        certificate = None
        if not new:
            certificate = certify_region(robot, widths=design.widths, model=model, budget=budget)
            if certificate.verdict != "certified":
                new = [p for p, fp in zip(certificate.candidates, certificate.candidate_f, strict=True)
                       if fp > target and p not in added][:add_per_round]
        history.append({"round": k + 1, "poses": len(current.poses), "max_f": float(f.max()),
                        "certificate": None if certificate is None else certificate.verdict,
                        "added": len(new), "passed": certificate is not None and certificate.passed})
        if certificate is not None and certificate.passed:
            reason = "the certificate proves f <= f_max over the region"
            break
        if not new:
            assert certificate is not None
            reason = ("no pose above the design target is left to add; " + certificate.reason)
            break
        added += [q for q in new if q not in added]
    assert design is not None
    if certificate is None:
        certificate = certify_region(robot, widths=design.widths, model=model, budget=budget)
    report(progress, 1, 1)
    final = replace(robot, features=design.robot.features)
    # the design was made to the target; its check is against the requirement itself
    design = replace(design, robot=replace(design.robot, f_max=robot.f_max))
    return DeltaRegionDesign(robot=final, design=design, certificate=certificate, rounds=tuple(history),
                             added_poses=tuple(added), margin=float(margin), reason=reason)
