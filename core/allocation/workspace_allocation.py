"""Allocation that holds over the whole workspace: a cutting-plane loop.

:func:`allocate_over_workspace` runs the allocation or the auto-fix of
:mod:`robotol.core.allocation.first_allocation` (serial paper §III.II, §VI.IV) on the survey
poses, searches the joint ranges for the worst pose
(:func:`robotol.core.workspace.search.find_worst_pose`) and, while a pose fails,
adds the worst failing poses found to the survey poses and solves again.
With ``certify=True`` a round whose search finds no failing pose is then
certified (:func:`robotol.core.workspace.certificate.certify_workspace`); a FAILS certificate's
pose is added as a cut like a searched one, and so is an UNDECIDED certificate's worst pose.
The loop ends decided — CERTIFIED — or with a stated reason (:attr:`WorkspaceAllocationResult.reason`):
the budget of rounds is spent, no new pose is left to add, or a cut leaves the tolerances
unchanged so that the certificate would only repeat itself (NOT PROVEN, with its bound and gap).

Units: mm and rad (prismatic joint values in mm).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, TypedDict, Unpack

import robotol.core.allocation.first_allocation
from robotol.core.model import AllocationSettings, RobotStudy, SerialRobot, Tolerance, tolerances_to_dict
from robotol.core.progress import ProgressCallback, report, wrap_progress
from robotol.core.serial.check import check_study
from robotol.core.workspace.search import (
    DEFAULT_SAMPLES,
    DEFAULT_SEED,
    BoundKind,
    WorkspaceResult,
    find_worst_pose,
)

if TYPE_CHECKING:
    from robotol.core.workspace.certificate import WorkspaceCertificate

# ---- Results


@dataclass(frozen=True)
class WorkspaceRound:
    """One round of :func:`allocate_over_workspace`."""

    round: int
    poses_added: int
    survey_poses: int
    worst_q: tuple[float, ...]
    worst_distance: float
    passed: bool
    survey_passed: bool
    tolerances: dict[str, Tolerance]
    certificate: str | None = None
    cost: float | None = None
    #: Largest rotation angle the round's search found, rad (None without an orientation limit).
    worst_angle: float | None = None

    def to_dict(self) -> dict[str, object]:
        """Plain data (JSON types) of the round: poses, worst distance (mm) and angle (rad), tolerances."""
        return {
            "round": self.round, "poses_added": self.poses_added, "survey_poses": self.survey_poses,
            "worst_q": list(self.worst_q), "worst_distance": self.worst_distance,
            "passed": self.passed, "survey_passed": self.survey_passed,
            "tolerances": tolerances_to_dict(self.tolerances),
            "certificate": self.certificate, "cost": self.cost, "worst_angle": self.worst_angle,
        }


@dataclass(frozen=True)
class WorkspaceAllocationResult:
    """Allocation or auto-fix repeated until the workspace search finds no failing pose.

    Attributes
    ----------
    robot : SerialRobot
        With the tolerances of the last round.
    study : RobotStudy
        The original study with the added survey poses and the last robot.
    rounds : tuple of WorkspaceRound
    allocation : object
        The last round's ``AllocationResult`` / ``AutofixResult``.
    workspace : WorkspaceResult
        The last round's search.
    certificate : WorkspaceCertificate or None
        The last round's certificate (``certify=True`` and the search passed).
    """

    robot: SerialRobot
    study: RobotStudy
    rounds: tuple[WorkspaceRound, ...]
    allocation: Any
    workspace: WorkspaceResult
    method: str
    certificate: WorkspaceCertificate | None = None
    #: Why the loop stopped, in words (the verdict with its numbers).
    reason: str = ""

    @property
    def verdict(self) -> str:
        """The loop's verdict: certified, fails, not_proven (undecided certificate) or pass.

        ``"pass"``: the search found no failing pose and no certificate was asked for.
        """
        if not self.rounds or not self.rounds[-1].passed:
            return "fails"
        if self.certificate is None:
            return "pass"
        return {"certified": "certified", "fails": "fails"}.get(self.certificate.verdict, "not_proven")

    @property
    def exit_code(self) -> int:
        """DESIGN.md's exit codes: 0 pass or certified, 1 fails, 4 not proven."""
        return {"certified": 0, "pass": 0, "fails": 1, "not_proven": 4}[self.verdict]

    @property
    def passed(self) -> bool:
        """The last round passed: its survey check and search, and its certificate if one ran."""
        ok = bool(self.rounds) and self.rounds[-1].passed
        return ok and (self.certificate is None or self.certificate.passed)

    @property
    def tolerances(self) -> dict[str, Tolerance]:
        """The last round's tolerances by parameter id (mm or rad)."""
        return self.robot.tolerances()

    def to_dict(self) -> dict[str, object]:
        """Plain data (JSON types): the last allocation, tolerances, poses, rounds and search."""
        allocation = self.allocation.to_dict() if hasattr(self.allocation, "to_dict") else {}
        return {
            **allocation,
            "tolerances": tolerances_to_dict(self.tolerances),
            "method": self.method,
            "passed": self.passed,
            "poses": [list(q) for q in self.study.poses],
            "rounds": [r.to_dict() for r in self.rounds],
            "workspace": self.workspace.to_dict(),
            **({"certificate": self.certificate.to_dict()} if self.certificate is not None else {}),
            "verdict": self.verdict, "reason": self.reason,
        }


# ---- The loop

Allocator = Callable[..., object]


class SearchOptions(TypedDict, total=False):
    """Keyword options of :func:`~robotol.core.workspace.search.find_worst_pose` passed on as given."""

    refine: int
    refine_levels: int
    max_evaluations: int
    include_survey: bool
    bound: BoundKind
    pool: int
    separation: float
    max_combinations: int


def _default_allocator(method: str) -> Allocator:
    if method == "autofix":
        return robotol.core.allocation.first_allocation.autofix
    if method == "allocate":
        return robotol.core.allocation.first_allocation.allocate
    raise ValueError(f"method must be 'autofix' or 'allocate', got {method!r}")


def allocate_over_workspace(
    study: RobotStudy,
    settings: AllocationSettings | None = None,
    *,
    rounds: int = 5,
    method: str = "autofix",
    allocator: Allocator | None = None,
    levels: int = 3,
    samples: int = DEFAULT_SAMPLES,
    candidates: int = 20,
    add_per_round: int = 3,
    seed: int | None = DEFAULT_SEED,
    progress: ProgressCallback | None = None,
    certify: bool = False,
    budget: int | None = None,
    time_limit: float | None = None,
    **search: Unpack[SearchOptions],
) -> WorkspaceAllocationResult:
    """Allocate (or auto-fix) tolerances that hold over the whole workspace: a cutting-plane loop.

    Each round solves the allocation on the study's survey poses, searches
    the joint ranges for the worst pose (:func:`find_worst_pose`), and, when
    a pose fails, adds the worst failing poses found (up to ``add_per_round``)
    to the survey poses and solves again, until the search finds no failing
    pose or ``rounds`` rounds have run.

    Parameters
    ----------
    study : RobotStudy
        Robot (dimensions, starting tolerances), radius r (mm), survey poses.
    settings : AllocationSettings, optional
    rounds : int
        Most rounds (solve + search) to run.
    method : {"autofix", "allocate"}
        :func:`robotol.core.allocation.first_allocation.autofix` (serial paper §VI.IV) or
        :func:`robotol.core.allocation.first_allocation.allocate` (§III.II) when ``allocator`` is None.
    allocator : callable, optional
        ``allocator(study, settings, levels=..., progress=...)`` returning an
        object with ``.robot`` (the toleranced robot) and optionally ``.check``
        (its exact check at the survey poses; run here when missing); default
        from ``method``.
    levels : int
        Levels of the allocation's check and of the search's exact checks.
    samples, candidates, seed, **search
        Passed to :func:`find_worst_pose` (each round uses ``seed + round`` so
        rounds look at fresh poses).
    progress : callable, optional
        ``progress(done, total) -> bool`` over the whole job; False cancels.
    certify : bool
        Certify a round whose search passes (:func:`certify_workspace`, ``budget`` boxes,
        ``time_limit`` s); a FAILS certificate adds its pose as a cut and the loop goes on.

    Returns
    -------
    WorkspaceAllocationResult
        ``rounds`` records (round, poses added, worst distance, passed) per round.
    """
    if int(rounds) != rounds or rounds < 1:
        raise ValueError(f"rounds must be a positive integer, got {rounds}")
    if int(add_per_round) != add_per_round or add_per_round < 1:
        raise ValueError(f"add_per_round must be a positive integer, got {add_per_round}")
    solve = allocator if allocator is not None else _default_allocator(method)
    settings = settings if settings is not None else AllocationSettings()
    current = study
    history: list[WorkspaceRound] = []
    added = 0
    allocation: Any = None
    workspace: WorkspaceResult | None = None
    certificate: WorkspaceCertificate | None = None
    undecided: tuple[dict[str, Tolerance], WorkspaceCertificate] | None = None
    reason = ""
    for k in range(int(rounds)):
        lo, hi = k / rounds, (k + 1) / rounds
        mid = lo + 0.5 * (hi - lo)
        allocation = solve(current, settings, levels=levels, progress=wrap_progress(progress, lo, mid))
        robot = allocation.robot
        survey_check = getattr(allocation, "check", None)
        if survey_check is None:  # never take an allocator's word for it: check the survey poses
            survey_check = check_study(current.with_robot(robot), levels=levels)
        survey_passed = survey_check.passed
        workspace = find_worst_pose(
            current.with_robot(robot), samples=samples, candidates=candidates, levels=levels,
            seed=None if seed is None else seed + k, progress=wrap_progress(progress, mid, hi),
            **search,
        )
        certificate = None
        found_passed = workspace.passed and survey_passed
        repeated = False
        if found_passed and certify:
            if undecided is not None and undecided[0] == robot.tolerances():
                certificate, repeated = undecided[1], True   # same tolerances: the same verdict
            else:
                from robotol.core.workspace.certificate import DEFAULT_BUDGET, certify_workspace

                certificate = certify_workspace(
                    robot, current.radius, levels=levels, max_angle=current.max_angle,
                    budget=DEFAULT_BUDGET if budget is None else budget, time_limit=time_limit)
        cost = getattr(allocation, "cost", getattr(allocation, "cost_after", None))
        history.append(WorkspaceRound(
            round=k + 1, poses_added=added, survey_poses=len(current.poses),
            worst_q=workspace.worst_q, worst_distance=workspace.max_distance,
            passed=found_passed, survey_passed=survey_passed,
            tolerances=robot.tolerances(),
            certificate=None if certificate is None else certificate.verdict,
            cost=None if cost is None else float(cost), worst_angle=workspace.max_angle,
        ))
        if found_passed and certificate is None:
            reason = "the workspace search finds no failing pose (a search, not a proof)"
            break
        if certificate is not None and certificate.verdict == "certified":
            reason = _certificate_words(certificate)
            break
        if repeated:
            assert certificate is not None
            reason = (f"{_certificate_words(certificate)}; the cut at the certificate's worst pose "
                      f"leaves the tolerances unchanged, so another round would repeat it")
            break
        known = set(current.poses)
        if certificate is not None:  # the certificate's failing (or worst) pose is the cut
            if certificate.verdict == "undecided":
                undecided = (robot.tolerances(), certificate)
            new = [tuple(float(v) for v in certificate.failing_q)]
            new = [q for q in new if q not in known]
        else:
            new = [q for q in workspace.failing_poses() if q not in known][:add_per_round]
        if not new:
            reason = ("no new pose is left to add as a cut"
                      + ("" if certificate is None else f"; {_certificate_words(certificate)}"))
            break
        added = len(new)
        # The poses are added to the original study (its starting tolerances), so every round
        # solves the same problem with more survey poses: a cutting-plane loop.
        current = replace(study, poses=current.poses + tuple(new))
    else:
        reason = f"the budget of {int(rounds)} rounds was spent"
        if certificate is not None:
            reason = f"{_certificate_words(certificate)}; {reason}"
        elif workspace is not None and not workspace.passed:
            reason = (f"FAILS: the search still finds {workspace.max_distance:.6f} mm > "
                      f"r = {study.radius:g} mm; {reason}")
    assert workspace is not None  # rounds >= 1
    report(progress, 1000, 1000)  # the loop may stop before its last round
    return WorkspaceAllocationResult(
        robot=allocation.robot, study=current.with_robot(allocation.robot), rounds=tuple(history),
        allocation=allocation, workspace=workspace, method=method if allocator is None else "custom",
        certificate=certificate, reason=reason,
    )


def _certificate_words(certificate: WorkspaceCertificate) -> str:
    """The certificate's verdict with its numbers; not proven is never worded as a failure."""
    c = certificate
    if c.verdict == "certified":
        return f"CERTIFIED: proven bound {c.upper_bound:.6f} mm <= r = {c.radius:g} mm"
    if c.verdict == "fails":
        return f"FAILS: {c.worst.max_distance:.6f} mm > r = {c.radius:g} mm at a pose of the workspace"
    bound = float("nan") if c.upper_bound is None else float(c.upper_bound)
    return (f"NOT PROVEN: bound {bound:.6f} mm, {100.0 * (bound / c.radius - 1.0):.2f} % above "
            f"r = {c.radius:g} mm; no pose above r found (worst {c.worst.max_distance:.6f} mm)")


__all__ = [
    "Allocator", "SearchOptions", "WorkspaceAllocationResult", "WorkspaceRound", "allocate_over_workspace",
]
