"""The window's jobs: each core computation started in the JobRunner, its result kept and reported.

:class:`JobController` starts the seven kinds of job of the main window (check,
allocation, auto-fix, family transfer, delta design, workspace verification,
accuracy map) and the exports' jobs (:mod:`robotol.app.gui.exports`) in one
:class:`~robotol.app.gui.workers.JobRunner`: one job at a time, a new one cancels
the old. A finished job goes to one handler method per kind, which puts the
result into :class:`HeldResults` (one typed field per kind), emits its
``sig_*_ready`` signal and says what happened in the status bar. The window
forwards these signals to the result panels.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import replace
from functools import partial
from typing import TYPE_CHECKING, Any, Protocol

from PySide6.QtCore import QObject, QTimer, Signal

from robotol.app.gui.held_results import (
    TRACKED_KINDS,
    HeldResults,
    StoredInputs,
    StoredTolerances,
    result_inputs,
)
from robotol.app.gui.lazy_panel import import_in_background
from robotol.app.gui.live_check import CERTIFICATE_BUDGET
from robotol.app.gui.workers import JobRunner
from robotol.core import units
from robotol.core.model import Project, RobotStudy

if TYPE_CHECKING:
    from collections.abc import Iterable

    from PySide6.QtWidgets import QStatusBar

    from robotol.app.gui.panels.pose_view import PoseView
    from robotol.app.gui.project_document import ProjectDocument
    from robotol.core.allocation.first_allocation import AllocationResult, AutofixResult
    from robotol.core.allocation.yield_allocation import YieldAllocationResult
    from robotol.core.delta import DeltaDesignResult
    from robotol.core.io.stored_results import StoredResult
    from robotol.core.model import SerialRobot
    from robotol.core.serial.check import CheckResult
    from robotol.core.serial.monte_carlo_study import MonteCarloSettings, MonteCarloStudy
    from robotol.core.similarity.transfer import FamilyResult
    from robotol.core.verification import Verification
    from robotol.core.workspace.search import AccuracyMap, WorkspaceResult

#: Modules the jobs import when they first run, loaded in a background thread after the window opens.
JOB_MODULES = (
    "robotol.core.workspace.search",
    "robotol.core.allocation.first_allocation",
    "robotol.core.allocation.auto_fix",
    "robotol.core.similarity.transfer",
    "scipy.optimize",
    "scipy.linalg",
)
#: Wait after the window is built before :data:`JOB_MODULES` load (its first check runs first), ms.
PRELOAD_DELAY_MS = 1500
#: Title of the error box of a failed job, by job kind.
FAILURE_TITLES = {
    "check": "Check failed", "allocate": "Allocation failed", "autofix": "Auto-fix failed",
    "transfer": "Transfer failed", "delta": "Delta design failed",
    "workspace": "Workspace verification failed", "workspace_map": "Accuracy map failed",
    "export_excel": "Excel export failed", "export_report": "Design report failed",
    "export_csv": "CSV export failed", "import_excel": "Cannot import workbook",
    "monte_carlo": "Monte Carlo check failed",
    "yield": "Allocation to a yield target failed",
}



class JobHost(Protocol):
    """What the controller needs of the window."""

    @property
    def document(self) -> ProjectDocument: ...
    @property
    def robot_index(self) -> int: ...
    @property
    def workspace_samples(self) -> int: ...
    def statusBar(self) -> QStatusBar: ...  # noqa: N802 - Qt's name
    def show_tab(self, name: str) -> None: ...
    def show_error(self, title: str, message: str) -> None: ...
    def build_result_panels(self, *, one_per_turn: bool = False) -> None: ...


class JobController(QObject):
    """Starts the window's jobs and keeps their results (see the module docstring)."""

    sig_check_result_ready = Signal(object, object)
    """``(RobotStudy, CheckResult)`` of a finished check."""
    sig_verification_ready = Signal(object, object)
    """``(RobotStudy, Verification)`` of a finished Check: the verdict of the project's scope."""
    _sig_survey_checked = Signal(int, object)
    """``(run, (RobotStudy, CheckResult, views))`` from a Check's worker, before its certificate."""
    sig_allocation_ready = Signal(object)
    """AllocationResult of a finished first allocation."""
    sig_autofix_ready = Signal(object)
    """AutofixResult of a finished auto-fix."""
    sig_transfer_ready = Signal(object)
    """FamilyResult of a finished family transfer."""
    sig_delta_design_ready = Signal(object)
    """DeltaDesignResult of a finished delta design."""
    sig_workspace_ready = Signal(object, object)
    """``(RobotStudy, WorkspaceResult)`` of a finished workspace verification."""
    sig_accuracy_map_ready = Signal(object)
    """AccuracyMap of a finished accuracy map (after a verification or on request)."""
    sig_export_ready = Signal(str, str)
    """``(kind, path)`` of a written export: ``"excel"``, ``"report"`` or ``"csv"``."""
    sig_workbook_imported = Signal(str, object)
    """``(path, Project)`` read from a workbook in the worker (the window opens it)."""
    sig_stale_changed = Signal(str, bool)
    """``(kind, stale)``: a held result of :data:`TRACKED_KINDS` went out of date or is current."""
    sig_monte_carlo_ready = Signal(object)
    """MonteCarloStudy of a finished Monte Carlo check (robotol.core.serial.monte_carlo_study)."""
    sig_yield_ready = Signal(object)
    """YieldAllocationResult of a finished allocation to a yield target (issue 28)."""

    def __init__(self, host: JobHost, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._host = host
        self.runner = JobRunner(self)
        self.results = HeldResults()
        #: Boxes the workspace certificate of a Check may examine (the CLI's default budget).
        self.certificate_budget = CERTIFICATE_BUDGET
        #: The Check last started, and the last one whose survey check is shown already.
        self._check_run = self._check_shown = 0
        self._sig_survey_checked.connect(self._on_survey_checked)
        self._job_started_at = 0.0
        self._job_kind = ""
        #: The accuracy map last asked for: (joint_x, joint_y, steps), or None for the default.
        self._map_request: tuple[int, int, int] | None = None
        #: ``(kind, robot name, inputs)`` of the running job whose result is tracked.
        self._running_inputs: tuple[str, str, object] | None = None
        self._stale: dict[str, bool] = {}
        #: ``(check, {pose: PoseView})`` prepared with the last check (robotol.app.gui.panels.pose_view).
        self._views: tuple[CheckResult | None, dict[int, PoseView]] = (None, {})
        self._handlers: dict[str, Callable[[Any, float], None]] = {
            "check": self._on_check_done,
            "allocate": self._on_allocation_done,
            "autofix": self._on_autofix_done,
            "transfer": self._on_transfer_done,
            "delta": self._on_delta_design_done,
            "workspace": self._on_workspace_done,
            "workspace_map": self._on_accuracy_map_done,
            "export_excel": partial(self._on_export_done, "excel"),
            "export_report": partial(self._on_export_done, "report"),
            "export_csv": partial(self._on_export_done, "csv"),
            "import_excel": self._on_import_done,
            "monte_carlo": self._on_monte_carlo_done,
            "yield": self._on_yield_done,
        }
        # The jobs' modules (scipy's optimisers: ~400 modules, 0.5-2 s on a busy machine) load in
        # the background once the window is up, not in the GUI thread or the first job's worker.
        QTimer.singleShot(PRELOAD_DELAY_MS, partial(import_in_background, JOB_MODULES))
        runner = self.runner
        runner.sig_job_started.connect(self._on_job_started)
        runner.sig_busy_changed.connect(self._on_busy_changed)
        runner.sig_result_ready.connect(self._on_result_ready)
        runner.sig_job_failed.connect(self._on_job_failed)
        runner.sig_job_cancelled.connect(self._on_job_cancelled)

    # ---- Public API

    def start(self, kind: str, label: str, job: Callable[[Callable[[int, int], bool]], object]) -> None:
        """Run ``job(progress)`` in the worker (cancelling the running one); ``kind`` picks the handler."""
        if kind not in self._handlers:
            raise ValueError(f"no handler for jobs of kind {kind!r}")
        self._running_inputs = None
        self.runner.start(kind, label, job)

    def _track(self, kind: str, robot: str) -> None:
        """Remember the inputs of the job just started, a result of tracked ``kind`` for ``robot``."""
        self._running_inputs = (kind, robot, result_inputs(kind, self._host.document.project, robot))

    def clear(self) -> None:
        """Another project was opened: stop the running job and forget the results."""
        self.runner.cancel()
        self.results = HeldResults()
        self.update_staleness()

    def stored_results(self) -> list[StoredResult]:
        """The held check and allocation / auto-fix as robotol.core.io.stored_results.StoredResult."""
        from robotol.core.io.stored_results import StoredResult, check_inputs_hash, check_to_dict, inputs_hash

        project = self._host.document.project
        stored: list[StoredResult] = []
        if self.results.check is not None:
            study, check = self.results.check
            stored.append(StoredResult("check", study.robot.name, check_inputs_hash(study, check.levels),
                                       check_to_dict(check)))
        held = self.results.inputs.get("tolerances")
        if self.results.tolerances is not None and held is not None:
            kind, result = self.results.tolerances
            robot, accepted = held
            if not self.is_stale("tolerances"):
                digest = inputs_hash(kind, project, robot)
            elif isinstance(result, StoredTolerances):
                digest = str(result.document.get("_inputs", ""))
            else:
                from robotol.core.io.stored_results import tolerance_inputs_hash

                digest = tolerance_inputs_hash(*accepted[0])
            document = {k: v for k, v in result.to_dict().items() if k != "_inputs"}
            stored.append(StoredResult(kind, robot, digest, document))
        return stored + self._stored_transfer_and_workspace()

    def _stored_transfer_and_workspace(self) -> list[StoredResult]:
        """The held transfer and workspace search (with its map) as StoredResults, each with the
        hash of the inputs it was computed from; one that could not be read back is left out."""
        from robotol.core.io.stored_results import transfer_to_dict, workspace_to_dict

        documents = []
        if self.results.transfer is not None and "transfer" in self.results.inputs:
            documents.append(("transfer", transfer_to_dict(self.results.transfer)))
        if self.results.workspace is not None and "workspace" in self.results.inputs:
            documents.append(("workspace", workspace_to_dict(*self.results.workspace,
                                                             self.results.accuracy_map)))
        return [item for kind, document in documents
                if (item := self._stored_item(kind, document)) is not None]

    def _stored_item(self, kind: str, document: dict[str, Any]) -> StoredResult | None:
        import json

        from robotol.core.io import stored_results as sr
        from robotol.core.io.project import ProjectFileError

        robot, accepted = self.results.inputs[kind]
        if not self.is_stale(kind):
            digest = sr.inputs_hash(kind, self._host.document.project, robot, document)
        elif isinstance(accepted[0], StoredInputs):
            digest = accepted[0].digest
        elif kind == "transfer":
            digest = sr.transfer_inputs_hash(*accepted[0])
        else:
            search = document["workspace"]
            study, check = accepted[0]  # result_inputs("workspace", ...)
            digest = sr.workspace_inputs_hash(study, check, search["screened"], search["seed"])
        item = sr.StoredResult(kind, robot, digest, document)
        try:  # what Save writes must open again
            sr.results_from_dict(json.loads(json.dumps(sr.results_to_dict([item]), allow_nan=False)))
        except (ProjectFileError, ValueError, TypeError):
            return None
        return item

    def restore_results(self, stored: Iterable[StoredResult]) -> None:
        """Show the results a project file held (:meth:`stored_results`), current or out of date."""
        from robotol.core.io.stored_results import check_from_dict, tolerances_of

        project = self._host.document.project
        for item in stored:
            study = next((s for s in project.studies if s.robot.name == item.robot), None)
            if study is None:
                continue
            current = item.is_current(project)
            if item.kind == "check" and current:
                check = check_from_dict(item.result)
                if len(check.poses) == len(study.poses):
                    self._host.build_result_panels()
                    self.accept_live_check(study, check)
            elif item.kind in ("allocation", "auto-fix"):
                robot = study.robot.with_tolerances(tolerances_of(item.result))
                result = StoredTolerances(robot, {**item.result, "_inputs": item.inputs})
                accepted = (result_inputs("tolerances", project, item.robot),) if current else ()
                self.results = replace(self.results, tolerances=(item.kind, result),
                                       inputs={**self.results.inputs, "tolerances": (item.robot, accepted)})
                self._host.build_result_panels()
                (self.sig_allocation_ready if item.kind == "allocation"
                 else self.sig_autofix_ready).emit(item.result)
            elif item.kind in ("transfer", "workspace"):
                self._restore_transfer_or_workspace(item, current)
        self.update_staleness()

    def _restore_transfer_or_workspace(self, item: StoredResult, current: bool) -> None:
        """Hold and show a stored transfer or workspace search (with its map), current or not."""
        from robotol.core.io.stored_results import transfer_from_dict, workspace_from_dict

        project = self._host.document.project
        accepted = ((result_inputs(item.kind, project, item.robot),) if current
                    else (StoredInputs(item.inputs),))
        inputs = {**self.results.inputs, item.kind: (item.robot, accepted)}
        self._host.build_result_panels()
        if item.kind == "transfer":
            family = transfer_from_dict(item.result)
            self.results = replace(self.results, transfer=family, inputs=inputs)
            self.sig_transfer_ready.emit(family)
            return
        study, workspace, amap = workspace_from_dict(item.result)
        self.results = replace(self.results, workspace=(study, workspace), accuracy_map=amap, inputs=inputs)
        self.sig_workspace_ready.emit(study, workspace)
        if amap is not None:
            self._map_request = (amap.joint_x, amap.joint_y, amap.x_values.size)  # a Re-run maps these
            self.sig_accuracy_map_ready.emit(amap)

    def update_staleness(self) -> None:
        """Compare each held result with the project; report the ones whose state changed."""
        project = self._host.document.project
        for kind in TRACKED_KINDS:
            stale = self.results.stale(kind, project)
            if self._stale.get(kind, False) != stale:
                self._stale[kind] = stale
                self.sig_stale_changed.emit(kind, stale)

    def is_stale(self, kind: str) -> bool:
        return self.results.stale(kind, self._host.document.project)

    def can_apply(self) -> bool:
        """Whether "Apply allocated tolerances" has a current allocation / auto-fix to apply."""
        return self.results.tolerances is not None and not self.is_stale("tolerances")

    def rerun(self, kind: str) -> None:
        """Run the job of an out-of-date result again (its panel's Re-run button)."""
        if kind == "tolerances":
            last = self.results.tolerances
            (self.run_autofix if last is not None and last[0] == "auto-fix" else self.run_allocate)()
        elif kind == "transfer":
            self.run_transfer()
        elif kind == "delta":
            self.run_delta_design()
        elif kind == "workspace":
            self.run_workspace()
        else:
            raise ValueError(f"nothing to re-run for {kind!r}")

    def cancel(self) -> None:
        self.runner.cancel()

    def run_import(self, path: str) -> None:
        """Read a workbook in the worker (bounded, with progress and Cancel); see sig_workbook_imported."""
        from robotol.core.io.excel import read_workbook

        self.start("import_excel", f"Importing {os.path.basename(path)}",
                   lambda progress: (path, read_workbook(path, progress=progress)))

    def run_check(self, levels: int | None = None) -> None:
        """Verify the selected robot in the project's scope as ``robotol check`` does (verify_study),
        with the CLI's budget of boxes; ``levels`` overrides the project's (2: the corners)."""
        project = self._host.document.project
        study = self._selected_study("check")
        if study is None:
            return
        from robotol.app.gui.live_check import check_then_verify
        from robotol.app.gui.panels.pose_view import prepare_worst
        from robotol.core.serial.check import combination_grid
        from robotol.core.workspace.scope import resolve_scope

        levels = project.check.levels if levels is None else int(levels)
        count = combination_grid(study.robot, levels).count
        scope = resolve_scope(project.check.scope, studies=(study,))
        self._check_run += 1
        run, budget, boxes = self._check_run, project.check.max_combinations, self.certificate_budget
        self.start("check", f"Checking {study.robot.name} ({count:,} combinations × {len(study.poses)} "
                            f"poses{' and the workspace' if scope == 'workspace' else ''})",
                   lambda progress: check_then_verify(
                       study, scope, levels, budget, boxes, progress,
                       lambda shown: self._sig_survey_checked.emit(run, shown), prepare_worst))

    def views_of(self, check: CheckResult) -> dict[int, PoseView]:
        """The poses prepared in the worker with ``check`` (``{pose: PoseView}``, maybe empty)."""
        held, views = self._views
        return views if held is check else {}

    def accept_live_check(self, study: RobotStudy, check: CheckResult) -> None:
        """Hold a live check (robotol.app.gui.live_check) as the current check, quietly.

        Only the check is replaced: every other result stays as it was. The
        Results panel, if not built yet, takes it from :attr:`results` when it is.
        """
        self.results = replace(self.results, check=(study, check),
                               checks={**self.results.checks, study.robot.name: (study, check)})
        self.sig_check_result_ready.emit(study, check)

    def run_allocate(self) -> None:
        """First allocation (robotol.core.allocation.first_allocation.allocate) of the selected robot."""
        from robotol.core.allocation.first_allocation import allocate

        self._run_tolerance_job("allocate", allocate, "allocation", "Allocating")

    def run_autofix(self, *, loosen: bool = True, margin: float = 0.0) -> None:
        """Auto-fix (robotol.core.allocation.auto_fix.autofix) of the selected robot's tolerances.

        ``loosen`` False narrows only; ``margin`` is the share of r the loosening keeps.
        """
        from robotol.core.allocation.auto_fix import autofix

        self._run_tolerance_job("autofix", partial(autofix, loosen=loosen, margin=margin), "auto-fix",
                                "Auto-fixing")

    def run_transfer(self) -> None:
        """Transfer the sample robot's tolerances to the family (similarity.transfer_family)."""
        project = self._host.document.project
        if len(project.studies) < 2:
            self._host.show_error(
                "Nothing to transfer to",
                "The project has one robot. Add the family's target robots (Edit → Add "
                "family robots from, or Insert row on the Family sheet), then run the transfer.")
            return
        from robotol.core.similarity.transfer import transfer_family

        sample, targets = project.studies[0], project.studies[1:]
        settings, levels = project.allocation, project.check.levels
        self.start("transfer", f"Transferring {sample.robot.name} to {len(targets)} robot(s)",
                   lambda progress: transfer_family(sample, targets, settings, levels=levels,
                                                    progress=progress))
        self._track("transfer", sample.robot.name)

    def run_delta_design(self) -> None:
        """Cost-minimal tolerances of the project's delta robot (robotol.core.delta)."""
        project = self._host.document.project
        if project.delta is None:
            self._host.show_error("No delta robot", "This project has no delta robot; open the delta "
                                                    "sample (Samples menu) to design one.")
            return
        from robotol.core.delta import design_tolerances

        delta = project.delta
        self.start("delta", "Designing the delta robot's tolerances",
                   lambda progress: design_tolerances(delta, progress=progress))
        self._track("delta", "")

    def run_workspace(self) -> None:
        """Search the joint ranges for the worst pose, then map it (core.workspace.verify_workspace).

        One job, the same pipeline as ``robotol export --workspace``: the search (the window's
        ``workspace_samples`` poses, the check's levels and budget, the core's seed) and the
        accuracy map of the Workspace tab's joints with the others at the worst pose found.
        """
        project = self._host.document.project
        study = self._selected_study("verify")
        if study is None:
            return
        from robotol.core.workspace.search import verify_workspace

        samples = self._host.workspace_samples
        levels, budget = project.check.levels, project.check.max_combinations
        joint_x, joint_y, steps = self._map_settings(study)

        def job(progress: Callable[[int, int], bool]) -> tuple[RobotStudy, WorkspaceResult,
                                                               AccuracyMap | None]:
            verified = verify_workspace(study, samples=samples, levels=levels, max_combinations=budget,
                                        map_joints=(joint_x, joint_y), map_steps=steps,
                                        progress=progress)
            return study, verified.workspace, verified.accuracy_map

        self.start("workspace", f"Verifying the workspace of {study.robot.name} ({samples:,} poses)", job)
        self._track("workspace", study.robot.name)

    def run_accuracy_map(self, joint_x: int, joint_y: int, steps: int) -> None:
        """The accuracy map over joints ``joint_x``, ``joint_y`` (from 1) of the last verification.

        The other joints stay at the worst pose found. While a verification
        runs, the request waits for it (the verification maps these joints if
        it has not yet started its map, else the map runs right after it).
        """
        self._map_request = (int(joint_x), int(joint_y), int(steps))
        if self.runner.busy and self._job_kind == "workspace":
            return
        last = self.results.workspace
        if last is None:
            self._host.statusBar().showMessage("Run → Verify workspace first: the map shows the worst "
                                               "pose found", 5000)
            return
        study, result = last
        from robotol.core.workspace.search import accuracy_map

        q = result.worst_q
        self.start("workspace_map", f"Mapping q{joint_x} × q{joint_y} of {study.robot.name} "
                                    f"({steps} × {steps})",
                   lambda progress: accuracy_map(study, joint_x, joint_y, steps=steps, q=q,
                                                 progress=progress))

    def apply_last_tolerances(self) -> bool:
        """Put the tolerances of the last allocation / auto-fix into the project (undoable)."""
        kind, result = self.results.tolerances or (None, None)
        robot = getattr(result, "robot", None)
        if robot is None:
            self._host.show_error("No tolerances to apply", "Run an allocation or an auto-fix first.")
            return False
        if self._refuse_stale("tolerances", f"this {kind}"):
            return False
        return self._apply_robot("tolerances", robot, f"Apply {kind} tolerances to {robot.name}",
                                 f"Applied the {kind} tolerances to {robot.name}")

    def apply_transfer(self, target: str) -> bool:
        """Put the tolerances transferred to robot ``target`` into the project (one undo step)."""
        family = self.results.transfer
        result = next((r for r in (family.results if family is not None else ()) if r.name == target), None)
        if result is None:
            self._host.show_error("No transfer to apply",
                                  f"Run a transfer to {target or 'the family'} first.")
            return False
        if self._refuse_stale("transfer", "this transfer"):
            return False
        return self._apply_robot("transfer", result.robot, f"Apply transferred tolerances to {target}",
                                 f"Applied the tolerances transferred to {target}")

    def apply_delta_design(self) -> bool:
        """Put the designed tolerances into the project's delta robot (one undo step)."""
        result = self.results.delta
        if result is None:
            self._host.show_error("No delta design to apply", "Run Run → Design delta tolerances first.")
            return False
        if self._refuse_stale("delta", "this design"):
            return False
        document = self._host.document
        document.apply(replace(document.project, delta=result.robot), "Apply designed delta tolerances")
        self.results = self.results.rebased("delta", document.project)
        self.update_staleness()
        self._host.statusBar().showMessage("Applied the designed tolerances to the delta robot", 5000)
        return True

    def _refuse_stale(self, kind: str, what: str) -> bool:
        if not self.is_stale(kind):
            return False
        self._host.show_error("Result out of date",
                              f"The project changed since {what} was computed, so its tolerances may "
                              "no longer hold: re-run it (the Re-run button of its tab) and apply the "
                              "new result.")
        return True

    def _apply_robot(self, kind: str, robot: SerialRobot, text: str, done: str) -> bool:
        """Replace the study of ``robot``'s name by one with ``robot``'s tolerances, as one edit."""
        document = self._host.document
        project = document.project
        for index, study in enumerate(project.studies):
            if study.robot.name == robot.name and study.robot.dof == robot.dof:
                updated = project.replace_study(index, study.with_robot(robot))
                document.apply(updated, text)
                self.results = self.results.rebased(kind, document.project)
                self.update_staleness()
                self._host.statusBar().showMessage(done, 5000)
                return True
        self._host.show_error("Cannot apply", f"The project has no robot {robot.name!r} any more.")
        return False

    # ---- Private API: starting

    def _run_tolerance_job(self, kind: str, job: Callable[..., object], what: str, verb: str) -> None:
        """Run ``job(study, settings, levels=, max_combinations=, progress=)`` in the worker."""
        project = self._host.document.project
        study = self._selected_study(what)
        if study is None:
            return
        settings, levels, budget = project.allocation, project.check.levels, project.check.max_combinations
        self.start(kind, f"{verb} {study.robot.name}",
                   lambda progress: job(study, settings, levels=levels, max_combinations=budget,
                                        progress=progress))
        self._track("tolerances", study.robot.name)

    def _selected_study(self, what: str) -> RobotStudy | None:
        project = self._host.document.project
        if not project.studies:
            self._host.show_error(f"Nothing to {what}", "This project has no serial robot.")
            return None
        return project.studies[min(self._host.robot_index, len(project.studies) - 1)]

    def _map_settings(self, study: RobotStudy) -> tuple[int, int, int]:
        """The accuracy map's (joint_x, joint_y, steps) for ``study``: the last request if it fits."""
        from robotol.core.workspace.search import DEFAULT_MAP_STEPS, default_map_joints

        if self._map_request is not None:
            joint_x, joint_y, steps = self._map_request
            if 1 <= joint_x <= study.robot.dof and 1 <= joint_y <= study.robot.dof and joint_x != joint_y:
                return joint_x, joint_y, steps
        return (*default_map_joints(study.robot.dof), DEFAULT_MAP_STEPS)

    # ---- Private API: the runner's reports

    def _on_job_started(self, kind: str, label: str) -> None:
        self._job_started_at = time.monotonic()
        self._job_kind = kind
        self._host.build_result_panels(one_per_turn=True)  # ahead of the result, without a freeze

    def _on_busy_changed(self, busy: bool) -> None:
        if not busy:
            self._job_kind = ""

    def _on_result_ready(self, kind: str, result: object) -> None:
        seconds = time.monotonic() - self._job_started_at
        self._host.build_result_panels()  # so each panel receives its signal
        tracked, self._running_inputs = self._running_inputs, None
        if tracked is not None:
            tracked_kind, robot, inputs = tracked
            self.results = replace(self.results, inputs={**self.results.inputs,
                                                         tracked_kind: (robot, (inputs,))})
        self._handlers[kind](result, seconds)
        self.update_staleness()

    def _on_job_failed(self, kind: str, exc: object) -> None:
        title = FAILURE_TITLES.get(kind, "Job failed")
        text = str(exc) or type(exc).__name__
        self._host.statusBar().showMessage(f"{title}: {text}", 10_000)
        self._host.show_error(title, text)

    def _on_job_cancelled(self, kind: str) -> None:
        self._host.statusBar().showMessage("Cancelled", 5000)

    # ---- Private API: one handler per kind of result

    def _on_survey_checked(self, run: int, result: tuple[RobotStudy, CheckResult, Any]) -> None:
        """A Check's survey check, shown while its certificate still runs."""
        if run != self._check_run or not (self.runner.busy and self.runner.kind == "check"):
            return  # cancelled or replaced meanwhile
        self._check_shown = run
        study, check, views = result
        self._host.build_result_panels()
        self._show_survey_check(study, check, views)
        self._host.statusBar().showMessage(
            f"Check of {check.robot}: {check.verdict.upper()} at the survey poses, largest distance "
            f"{check.max_distance:.6g} mm; certifying the workspace…")
        self._host.show_tab("Results")

    def _show_survey_check(self, study: RobotStudy, check: CheckResult, views: Any) -> None:
        self._views = (check, views)
        self.results = replace(self.results, check=(study, check),
                               checks={**self.results.checks, study.robot.name: (study, check)})
        self.sig_check_result_ready.emit(study, check)

    def _on_check_done(self, result: tuple[RobotStudy, CheckResult, Any, Verification],
                       seconds: float) -> None:
        study, check, views, verification = result
        if self._check_shown != self._check_run:
            self._show_survey_check(study, check, views)
        verdict = check.verdict if check.nothing_to_verify else check.verdict.upper()
        angle = ""
        if check.max_angle is not None and check.angle_limit is not None:
            unit = getattr(self._host, "angle_unit", "deg")
            angle = (f", largest angle {units.value_text(check.max_angle, True, unit, 4)} "
                     f"(limit {units.value_text(check.angle_limit, True, unit, 4)})")
        scope = "" if verification.scope == "survey" or check.nothing_to_verify else \
            f"; {verification.headline()}"
        self._host.statusBar().showMessage(
            f"Check of {check.robot}: {verdict}, largest distance {check.max_distance:.6g} mm "
            f"(r = {check.radius:g} mm){angle}, {check.combinations:,} combinations{scope} in "
            f"{seconds:.2f} s")
        self.sig_verification_ready.emit(study, verification)
        self._host.show_tab("Results")

    def _on_allocation_done(self, result: AllocationResult, seconds: float) -> None:
        self.results = replace(self.results, allocation=result, tolerances=("allocation", result))
        self.sig_allocation_ready.emit(result)
        self._report_tolerances("Allocation", result, seconds)

    def _on_autofix_done(self, result: AutofixResult, seconds: float) -> None:
        self.results = replace(self.results, autofix=result, tolerances=("auto-fix", result))
        self.sig_autofix_ready.emit(result)
        self._report_tolerances("Auto-fix", result, seconds)

    def _report_tolerances(self, what: str, result: AllocationResult | AutofixResult,
                           seconds: float) -> None:
        check = getattr(result, "check", None)
        verdict = "" if check is None else (" — check PASS" if check.passed else " — check FAIL")
        self._host.statusBar().showMessage(f"{what} done in {seconds:.2f} s{verdict}; Run → Apply "
                                           "allocated tolerances puts them in the project")
        self._host.show_tab("Allocation")

    def _on_transfer_done(self, result: FamilyResult, seconds: float) -> None:
        self.results = replace(self.results, transfer=result)
        self.sig_transfer_ready.emit(result)
        self._host.statusBar().showMessage(f"Transfer done in {seconds:.2f} s")
        self._host.show_tab("Transfer")

    def _on_delta_design_done(self, result: DeltaDesignResult, seconds: float) -> None:
        self.results = replace(self.results, delta=result)
        self.sig_delta_design_ready.emit(result)
        self._host.statusBar().showMessage(f"Delta design done in {seconds:.2f} s")
        self._host.show_tab("Delta design")

    def _on_workspace_done(self, result: tuple[RobotStudy, WorkspaceResult, AccuracyMap],
                           seconds: float) -> None:
        study, workspace, amap = result
        self.results = replace(self.results, workspace=(study, workspace), accuracy_map=amap)
        self.sig_workspace_ready.emit(study, workspace)
        self.sig_accuracy_map_ready.emit(amap)
        verdict = "PASS" if workspace.passed else "FAIL"
        self._host.statusBar().showMessage(
            f"Workspace of {workspace.robot}: {verdict}, worst pose found "
            f"{workspace.max_distance:.6g} mm (r = {workspace.radius:g} mm), "
            f"{workspace.screened:,} poses screened, {workspace.exceeding:,} exceed r by the "
            f"linear bound; {seconds:.2f} s")
        self._host.show_tab("Workspace")
        request = self._map_request
        if request is not None and request != (amap.joint_x, amap.joint_y, amap.x_values.size):
            self.run_accuracy_map(*request)  # asked for while the verification ran

    def _on_accuracy_map_done(self, result: AccuracyMap, seconds: float) -> None:
        self.results = replace(self.results, accuracy_map=result)
        self.sig_accuracy_map_ready.emit(result)
        self._host.statusBar().showMessage(
            f"Accuracy map q{result.joint_x} × q{result.joint_y}: largest {result.max_error:.6g} mm, "
            f"{result.exceeding_cells:,} cells above r; {seconds:.2f} s", 10_000)

    def _on_import_done(self, result: tuple[str, Project], seconds: float) -> None:
        path, project = result
        self.sig_workbook_imported.emit(path, project)

    def _on_export_done(self, kind: str, result: tuple[str, str], seconds: float) -> None:
        path, detail = result
        self._host.statusBar().showMessage(f"Wrote {path} ({detail}) in {seconds:.2f} s", 10_000)
        self.sig_export_ready.emit(kind, path)

    # ---- Monte Carlo (robotol.app.gui.monte_carlo)

    def run_monte_carlo(self, settings: MonteCarloSettings) -> None:
        """Monte Carlo check of the selected robot at every survey pose (a ``MonteCarloSettings``)."""
        study = self._selected_study("check")
        if study is None:
            return
        from robotol.core.serial.monte_carlo_study import monte_carlo_study

        self.start("monte_carlo", f"Monte Carlo check of {study.robot.name} ({settings.samples:,} samples "
                                  f"× {len(study.poses)} poses)",
                   lambda progress: monte_carlo_study(study, settings, progress))

    def run_yield_allocation(self, statistics: Any, samples: int) -> None:
        """Allocation of the selected robot to ``statistics.target`` at its survey poses (issue 28)."""
        study = self._selected_study("allocate")
        if study is None:
            return
        project = self._host.document.project
        from robotol.core.allocation.yield_allocation import allocate_for_yield

        self.start("yield", f"Allocation of {study.robot.name} to a yield of {statistics.target:.6g}",
                   lambda progress: allocate_for_yield(
                       study, project.allocation, statistics, statistics.target, levels=project.check.levels,
                       max_combinations=project.check.max_combinations, samples=samples, progress=progress))

    def _on_yield_done(self, result: YieldAllocationResult, seconds: float) -> None:
        self.sig_yield_ready.emit(result)
        self._host.statusBar().showMessage(
            f"Yield allocation done in {seconds:.2f} s: cost {result.cost:.6g}, saving {result.saving:.1f} % "
            f"against the worst case; lowest yield {result.verification.min_yield:.6f}", 10_000)

    def _on_monte_carlo_done(self, result: MonteCarloStudy, seconds: float) -> None:
        self.sig_monte_carlo_ready.emit(result)
        outside = f"{100 * result.outside_fraction:.4g} % outside r"
        self._host.statusBar().showMessage(f"Monte Carlo check done in {seconds:.2f} s: {outside}", 10_000)
