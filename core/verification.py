"""Verify a study in its scope: the one use case behind check, export, report and the window.

The survey scope is the serial paper's procedure: every combination of the toleranced parameters at
``levels`` levels, at every survey pose (Eqs. 5–6, Fig. 10), with the grid-to-box gap that bounds
the error between the grid points (:func:`robotol.core.workspace.box_gap.grid_gap`). The workspace
scope adds the certificate over the joint-range box
(:func:`robotol.core.workspace.certificate.certify_workspace`) and, when asked, the search for the
worst pose (:func:`robotol.core.workspace.search.find_worst_pose`).

:func:`verify_study` runs what the scope asks, in that order, and :class:`Verification` holds the
results with one combined verdict:

================== ==== ==========================================================================
verdict            exit meaning
================== ==== ==========================================================================
``"pass"``         0    every combination inside the requirement at the survey poses (survey scope)
``"certified"``    0    the survey poses hold and the bound over the workspace is proven ≤ r
``"fails"``        1    a combination at a survey pose, or a real pose of the workspace, lies outside
``"nothing"``      3    no parameter carries a tolerance: nothing deviates, nothing is verified
``"not_proven"``   4    the survey poses hold, no failing pose was found, but the bound stayed above r
================== ==== ==========================================================================

"Not proven" is never a failure: its wording states the bound and the gap.

Units: mm and rad.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from robotol.core.progress import ProgressCallback, report, wrap_progress
from robotol.core.serial.check import DEFAULT_MAX_COMBINATIONS, CheckResult, check_study
from robotol.core.workspace.box_gap import GridGap, grid_gap
from robotol.core.workspace.scope import (
    DEFAULT_BUDGET,
    resolve_scope,
    survey_phrase,
    workspace_phrase,
    workspace_verdict_line,
)

if TYPE_CHECKING:
    from robotol.core.model import RobotStudy
    from robotol.core.workspace.certificate import WorkspaceCertificate
    from robotol.core.workspace.search import WorkspaceResult

__all__ = ["EXIT_CODES", "VERDICTS", "Verification", "verify_study"]

#: The combined verdicts, in the order a summary sorts them (worst first).
VERDICTS = ("fails", "not_proven", "nothing", "certified", "pass")
#: Exit code of each verdict (DESIGN.md, CLI contract).
EXIT_CODES = {"pass": 0, "certified": 0, "fails": 1, "nothing": 3, "not_proven": 4}


@dataclass(frozen=True)
class Verification:
    """What :func:`verify_study` found, with the combined verdict.

    Attributes
    ----------
    scope : {"survey", "workspace"}
        What the verdict covers.
    check : CheckResult
        The exact check at the survey poses.
    gaps : tuple of GridGap
        The grid-to-box gap at each survey pose (empty with nothing to verify, or when not asked).
    certificate : WorkspaceCertificate or None
        The workspace certificate (workspace scope with something to verify).
    search : WorkspaceResult or None
        The search for the worst pose over the joint ranges, when asked.
    """

    scope: str
    check: CheckResult
    gaps: tuple[GridGap, ...] = ()
    certificate: WorkspaceCertificate | None = None
    search: WorkspaceResult | None = None

    @property
    def verdict(self) -> str:
        """One of :data:`VERDICTS`: the combined verdict of everything that was run."""
        if self.check.nothing_to_verify:
            return "nothing"
        if not self.check.passed or (self.search is not None and not self.search.passed):
            return "fails"
        if self.certificate is None:
            return "pass"
        return {"certified": "certified", "fails": "fails"}.get(self.certificate.verdict, "not_proven")

    @property
    def passed(self) -> bool:
        """True for ``"pass"`` and ``"certified"``: the requirement holds in the whole scope."""
        return self.verdict in ("pass", "certified")

    @property
    def exit_code(self) -> int:
        """The CLI's exit code of the verdict (:data:`EXIT_CODES`)."""
        return EXIT_CODES[self.verdict]

    @property
    def scope_phrase(self) -> str:
        """``"at the 10 survey poses"`` or ``"at the 10 survey poses and over the workspace (…)"``."""
        survey = survey_phrase(len(self.check.poses))
        return survey if self.scope == "survey" else f"{survey} and {workspace_phrase()}"

    def headline(self) -> str:
        """The combined verdict in words, with its scope, e.g. ``"CERTIFIED at the 10 survey poses …"``.

        A certificate that is not proven states its bound and how far above r it lies; it is
        never worded as a failure.
        """
        verdict = self.verdict
        if verdict == "nothing":
            return "NOTHING TO VERIFY: no parameter carries a tolerance"
        if verdict == "fails":
            return f"FAILS {self.scope_phrase}"
        if verdict == "not_proven":
            c = self.certificate
            assert c is not None
            stop = c.reason.split(" (")[0] + ": " if c.reason.startswith("stopped after") else ""
            bound = c.upper_bound if c.upper_bound is not None else float("nan")
            above = 100.0 * (bound - c.radius) / c.radius if c.radius else float("nan")
            return (f"{stop}NOT PROVEN {workspace_phrase()}: bound {bound:.4f} mm, {above:.1f} % above "
                    f"r = {c.radius:g} mm; no pose above r found (PASS "
                    f"{survey_phrase(len(self.check.poses))})")
        return f"{'CERTIFIED' if verdict == 'certified' else 'PASS'} {self.scope_phrase}"

    def workspace_line(self, angle_unit: str = "rad") -> str | None:
        """The certificate's verdict in one line (angles in ``angle_unit``), None without one."""
        if self.certificate is None:
            return None
        return workspace_verdict_line(self.certificate, angle_unit)


def verify_study(study: RobotStudy, *, scope: str | None = None, levels: int = 3,
                 max_combinations: int = DEFAULT_MAX_COMBINATIONS, budget: int = DEFAULT_BUDGET,
                 time_limit: float | None = None, gaps: bool = True, search_samples: int | None = None,
                 check: CheckResult | None = None,
                 progress: ProgressCallback | None = None,
                 certificate_progress: ProgressCallback | None = None) -> Verification:
    """Verify ``study`` in ``scope``: the survey check, the grid-to-box gap, the search, the certificate.

    Parameters
    ----------
    study : RobotStudy
    scope : {"survey", "workspace"} or None
        None: automatic (:func:`robotol.core.workspace.scope.resolve_scope`).
    levels : int
        Levels per toleranced parameter (2: the corners; 3: the paper's lower/nominal/upper).
    max_combinations : int
        Largest number of combinations the survey check enumerates per pose.
    budget : int
        Boxes the workspace certificate may examine: with the inputs, what decides its verdict.
    time_limit : float or None
        Seconds after which the certificate stops early and says so (None: only the budget).
    gaps : bool
        Also bound the error between the grid points at each survey pose.
    search_samples : int or None
        Also search the joint ranges for the worst pose with this many screened poses.
    check : CheckResult or None
        The survey check if already computed for this study and ``levels`` (it is then not repeated).
    progress : callable, optional
        ``progress(done, total) -> bool``; returning False cancels (:class:`Cancelled`).
    certificate_progress : callable, optional
        Also told the certificate's own ``(boxes examined, budget)`` (the window shows them);
        returning False cancels too.
    """
    scope = resolve_scope(scope, studies=(study,))
    workspace = scope == "workspace"
    if check is None:
        check = check_study(study, levels=levels, max_combinations=max_combinations,
                            progress=wrap_progress(progress, 0.0, 0.2 if workspace else 0.9))
    if check.nothing_to_verify:
        report(progress, 1, 1)
        return Verification(scope, check)
    found_gaps = tuple(grid_gap(study.robot, pose.q, study.radius, levels=check.levels)
                       for pose in check.poses) if gaps else ()
    search = None
    if search_samples is not None:
        from robotol.core.workspace.search import find_worst_pose

        search = find_worst_pose(study, samples=search_samples, levels=levels,
                                 max_combinations=max_combinations,
                                 progress=wrap_progress(progress, 0.2, 0.4 if workspace else 0.9))
    certificate = None
    if workspace:
        from robotol.core.workspace.certificate import certify_workspace

        certificate = certify_workspace(study.robot, study.radius, levels=levels, budget=budget,
                                        time_limit=time_limit, max_angle=study.max_angle,
                                        progress=_both(wrap_progress(progress, 0.4, 1.0),
                                                       certificate_progress))
    report(progress, 1, 1)
    return Verification(scope, check, found_gaps, certificate, search)


def _both(first: ProgressCallback | None, second: ProgressCallback | None) -> ProgressCallback | None:
    """One progress callback telling both (either may be None); False from either cancels."""
    if first is None or second is None:
        return first if second is None else second

    def both(done: int, total: int) -> bool:
        return (first(done, total) is not False) & (second(done, total) is not False)

    return both
