"""The live verdict: the shown robot verified in its scope, recomputed as the designer types.

:class:`LiveChecker` restarts the verification of the current robot in its own
:class:`~robotol.app.gui.workers.JobRunner` after every accepted edit of a robot, pose,
requirement or setting, cancelling the one still running. The edits of one turn of the event
loop (a paste, an undo step) give one check, started by a posted call at the next turn: before
the sheets repaint (a low-priority event) and widen their columns (a timer), so the worker
computes while the GUI thread draws (it waited behind 40–130 ms of that work with a timer);
explicit jobs (allocation, workspace, …) run in the window's runner and are never cancelled by it.
It goes in stages, each in the worker, each shown as soon as it is known:

1. the exact check at the survey poses (:func:`robotol.core.serial.incremental_check.check_study_incremental`:
   after an edit only the side of the meet-in-the-middle split that holds the edited parameter is
   rebuilt, then the combination). A grid of at most :data:`LIVE_FAST_COMBINATIONS` runs at once;
   a larger one first shows the exact verdict of its corners (2 levels, labelled so) and finishes
   the full grid in the background with its progress, up to the project's budget
   (``check.max_combinations``, the Settings sheet's). A corner outside r is a combination of
   every grid, so a corners FAIL is already the verdict;
2. the verdict of the scope, by the one use case of the CLI
   (:func:`robotol.core.verification.verify_study`, the project's ``check.scope``; automatic:
   the workspace when joint ranges exist). In workspace scope, after a passing survey, the
   certificate runs in the background with its boxes examined, ending CERTIFIED, FAILS (with the
   pose) or NOT PROVEN (its bound and gap; never worded or coloured as a failure).

Its state goes out through :attr:`LiveChecker.sig_state_changed` (for the banner), a finished
survey check through :attr:`LiveChecker.sig_check_ready` and the scope's verdict through
:attr:`LiveChecker.sig_verification_ready`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from PySide6.QtCore import QMetaObject, QObject, Qt, QTimer, Signal, Slot
from PySide6.QtGui import QMouseEvent
from PySide6.QtWidgets import QHBoxLayout, QLabel, QPushButton, QWidget

from robotol.app.gui.workers import JobRunner
from robotol.core import units
from robotol.core.model import RobotStudy
from robotol.core.workspace.scope import DEFAULT_BUDGET, survey_phrase

if TYPE_CHECKING:
    from robotol.core.serial.check import CheckResult
    from robotol.core.serial.incremental_check import CheckCache
    from robotol.core.verification import Verification

#: Threads of the live verdict's own pool: a cancelled stage still finishing its step (a
#: certificate's polish, a block of the scan) keeps its thread, and the new check starts beside it.
LIVE_THREADS = 4
#: Largest survey check (combinations × poses) run at once after an edit: about 0.1 s of one core
#: here. A larger grid (within the project's budget) shows its corners' verdict first.
LIVE_FAST_COMBINATIONS = 10_000_000
#: Distances of every combination are kept for the result plots only up to
#: this many in total (8 bytes each); above it the check keeps the summary.
KEEP_DISTANCES_LIMIT = 30_000_000
#: Boxes the live certificate may examine: the CLI's default budget, so both say the same.
CERTIFICATE_BUDGET = DEFAULT_BUDGET
#: Quiet time after a passing survey verdict before the certificate starts, ms: edits typed in a
#: row then each get their survey verdict without a certificate started (and stopped) between them.
CERTIFY_DELAY_MS = 800
#: The certificate's box count is shown again after this share of its budget at the most.
BOX_STEP = 1 / 400

#: Live states: what the banner shows.
CHECKING, PASS, FAIL, NOTHING, OVER_BUDGET, INVALID, ERROR, OFF = (
    "checking", "pass", "fail", "nothing to verify", "over budget", "invalid", "error", "off")
#: The survey passed and the grid's rest (``CORNERS``) or the certificate (``CERTIFYING``) runs;
#: the workspace is proven (``CERTIFIED``) or its bound stayed above r (``NOT_PROVEN``).
CORNERS, CERTIFYING, CERTIFIED, NOT_PROVEN = "corners", "certifying", "certified", "not proven"


@dataclass(frozen=True)
class LiveState:
    """What the live verdict banner shows: ``state`` (a module constant) and its text.

    ``pose`` is the survey pose (from 0) a click on the chip selects, ``q`` a failing pose of the
    workspace that is not a survey pose (rad / mm), ``tooltip`` the full wording when it differs.
    """

    state: str
    text: str
    pose: int | None = None
    q: tuple[float, ...] | None = None
    tooltip: str = ""


@dataclass(frozen=True)
class LiveSettings:
    """The project's check settings the live verdict follows (the Settings sheet's)."""

    levels: int
    max_combinations: int
    scope: str | None = None


def live_state_of(check: Any, angle_unit: str = "deg", *, corners: bool = False) -> LiveState:
    """The banner of a finished :class:`~robotol.core.serial.check.CheckResult`.

    With an orientation limit the largest angle and the limit follow the distance
    (in ``angle_unit``): ``FAIL 0.869220 mm, 0.08599° > 0.08° at pose 9 (r = 1 mm, …)``, or
    ``… mm at pose 3, …° > …° at pose 9 (…)`` when the two are largest at different poses.
    ``corners``: the check is the corners' (2 levels) of a finer grid, and the text says so.
    """
    if check.nothing_to_verify:
        return LiveState(NOTHING, f"{check.robot}: nothing to verify — no toleranced parameter")
    if not check.poses:
        return LiveState(NOTHING, f"{check.robot}: no survey pose to check")
    head = "PASS" if check.passed else "FAIL"
    state = PASS if check.passed else FAIL
    figures = f"{check.max_distance:.6f} mm at pose {check.worst_pose + 1}"
    if getattr(check, "angle_limit", None) is not None and check.max_angle is not None:
        if check.worst_angle_pose == check.worst_pose:
            figures = f"{check.max_distance:.6f} mm, {angle_verdict(check, angle_unit)}"
        else:
            figures += f", {angle_verdict(check, angle_unit)}"
    label = ", corners, 2 levels" if corners else ""
    pose = check.worst_pose
    if not check.passed and check.max_distance <= check.radius and check.worst_angle_pose is not None:
        pose = check.worst_angle_pose  # only the angle fails: its worst pose
    return LiveState(state, f"{head} {figures} (r = {check.radius:g} mm, {check.robot}, "
                            f"{survey_phrase(len(check.poses))}{label})", pose=pose)


def short_survey_text(check: Any, *, corners: bool = False) -> str:
    """``"PASS 0.869220 mm at the 10 survey poses"`` (with ``", corners, 2 levels"``): the survey
    verdict as the staged states show it, before what still runs."""
    head = "PASS" if check.passed else "FAIL"
    label = " (corners, 2 levels)" if corners else ""
    return f"{head} {check.max_distance:.6f} mm {survey_phrase(len(check.poses))}{label}"


def verification_state_of(verification: Verification, angle_unit: str = "deg") -> LiveState:
    """The banner of a finished :class:`~robotol.core.verification.Verification` (the scope's verdict).

    CERTIFIED and NOT PROVEN state the certificate's bound (NOT PROVEN its gap above r, never as
    a failure); a workspace FAILS names its pose, which a click on the chip shows.
    """
    check = verification.check
    survey = live_state_of(check, angle_unit)
    certificate = verification.certificate
    verdict = verification.verdict
    if certificate is None or verdict == "nothing" or not check.passed:
        return survey
    line = verification.workspace_line(angle_unit) or ""
    boxes = f"{certificate.boxes_examined:,} box{'es' if certificate.boxes_examined != 1 else ''}"
    bound = certificate.upper_bound if certificate.upper_bound is not None else float("nan")
    r = certificate.radius
    if verdict == "certified":
        return LiveState(CERTIFIED, f"CERTIFIED over the workspace: bound {bound:.6f} mm ≤ r = {r:g} mm "
                                    f"({boxes})", pose=survey.pose, tooltip=f"{line}\n{survey.text}")
    if verdict == "fails":
        worst = certificate.worst
        if certificate.angle_limit is not None and certificate.angle_verdict == "fails" \
                and certificate.worst_angle is not None and certificate.position_verdict != "fails":
            worst = certificate.worst_angle
        q = ", ".join(units.value_text(v, True, angle_unit, 4) for v in worst.q)
        return LiveState(FAIL, f"FAILS over the workspace: {worst.max_distance:.6f} mm at q = ({q}) "
                               f"(r = {r:g} mm) — click to show the pose",
                         q=tuple(worst.q), tooltip=line)
    above = 100.0 * (bound - r) / r
    return LiveState(NOT_PROVEN, f"NOT PROVEN: bound {bound:.6f} mm, {above:.1f} % above r = {r:g} mm; "
                                 f"no pose above r found ({boxes})", pose=survey.pose,
                     tooltip=f"{verification.headline()}\n{line}")


def angle_verdict(check: Any, angle_unit: str = "deg") -> str:
    """``"0.08599° > 0.08° at pose 9"``: a check's largest angle against its orientation limit."""
    shown = units.value_text(check.max_angle, True, angle_unit, 4)
    limit = units.value_text(check.angle_limit, True, angle_unit, 4)
    sign = ">" if check.max_angle > check.angle_limit else "≤"
    return f"{shown} {sign} {limit} at pose {check.worst_angle_pose + 1}"


def check_then_verify(study: RobotStudy, scope: str, levels: int, max_combinations: int, budget: int,
                      progress: Callable[[int, int], bool],
                      survey_checked: Callable[[tuple[RobotStudy, CheckResult, Any]], None],
                      prepare: Callable[[RobotStudy, CheckResult], Any],
                      ) -> tuple[RobotStudy, CheckResult, Any, Verification]:
    """The window's Check, in its worker: the survey check (with the Results' distances and first
    pose view, ``prepare(study, check)``), told to ``survey_checked`` in workspace scope, then
    ``verify_study`` with it."""
    from robotol.core.progress import wrap_progress
    from robotol.core.serial.check import check_study
    from robotol.core.verification import verify_study

    keep = levels ** len(study.robot.tolerances()) * len(study.poses) <= KEEP_DISTANCES_LIMIT
    workspace = scope == "workspace"
    check = check_study(study, levels=levels, keep_distances=keep, max_combinations=max_combinations,
                        progress=wrap_progress(progress, 0.0, 0.2 if workspace else 0.9))
    views = prepare(study, check)  # the Results tab's first pose, here
    if workspace and not check.nothing_to_verify:  # shown while the certificate runs
        survey_checked((study, check, views))
    verification = verify_study(study, scope=scope, levels=levels, max_combinations=max_combinations,
                                budget=budget, time_limit=None, check=check, progress=progress)
    return study, check, views, verification


#: Banner style of each state. NOT PROVEN is neither green nor red: it is not a failure.
STATE_STYLES = {
    PASS: "color: white; background: #1a7f37; font-weight: bold; padding: 1px 6px;",
    CERTIFIED: "color: white; background: #1a7f37; font-weight: bold; padding: 1px 6px;",
    CERTIFYING: "color: #0d4d21; background: #d3ecd9; font-weight: bold; padding: 1px 6px;",
    CORNERS: "color: #0d4d21; background: #d3ecd9; font-weight: bold; padding: 1px 6px;",
    NOT_PROVEN: "color: black; background: #d6e4f0; font-weight: bold; padding: 1px 6px;",
    FAIL: "color: white; background: #b00020; font-weight: bold; padding: 1px 6px;",
    CHECKING: "font-style: italic; padding: 1px 6px;",  # the palette's text: #555 was unreadable in dark
    NOTHING: "color: black; background: #e0e0e0; padding: 1px 6px;",
    OVER_BUDGET: "color: black; background: #ffd966; padding: 1px 6px;",
    INVALID: "color: black; background: #ffd7d7; padding: 1px 6px;",
    ERROR: "color: white; background: #b00020; padding: 1px 6px;",
    OFF: "",
}
#: Longest banner text shown in full (the rest in its tooltip).
MAX_BANNER_CHARS = 100


class _ChipLabel(QLabel):
    """The verdict chip: a label that says when it is clicked."""

    sig_clicked = Signal()

    def mousePressEvent(self, event: QMouseEvent) -> None:  # noqa: N802 - Qt's name
        self.sig_clicked.emit()
        super().mousePressEvent(event)


class LiveVerdictBanner(QWidget):
    """The status bar's live verdict: a coloured chip and, over budget, "Check corners".

    A click on the chip asks for its pose (:attr:`sig_pose_requested`).
    """

    sig_corners_requested = Signal()
    """The user asked for the corner check (2 levels) instead of the over-budget one."""
    sig_monte_carlo_requested = Signal()
    """The user asked for a Monte Carlo check instead of the over-budget exact one."""
    sig_pose_requested = Signal(object)
    """The chip was clicked: the :class:`LiveState` shown (its ``pose`` or ``q``)."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("live_verdict")
        self.label = _ChipLabel("", self)
        self.label.setObjectName("live_verdict_label")
        self.shown: LiveState = LiveState(OFF, "")
        self._room: int | None = None  # text width the chip may take (None: all it needs)
        self.label.sig_clicked.connect(lambda: self.sig_pose_requested.emit(self.shown))
        self.corners = QPushButton("Check corners", self)
        self.corners.setObjectName("live_check_corners")
        self.corners.setToolTip("Run the exact check at 2 levels per parameter (the corners)")
        self.corners.clicked.connect(self.sig_corners_requested)
        self.corners.hide()
        self.monte_carlo = QPushButton("Monte Carlo", self)
        self.monte_carlo.setObjectName("live_check_monte_carlo")
        self.monte_carlo.setToolTip("Sample the tolerance box at random (% outside with its confidence "
                                    "interval)")
        self.monte_carlo.clicked.connect(self.sig_monte_carlo_requested)
        self.monte_carlo.hide()
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.label)
        layout.addWidget(self.corners)
        layout.addWidget(self.monte_carlo)

    @property
    def state(self) -> str:
        return str(self.property("live_state") or OFF)

    def set_room(self, pixels: int | None) -> None:
        """Elide the chip's text to ``pixels`` (None: its full text), e.g. while a status message shows.

        The verdict word leads the text, so the elided chip still says PASS / FAIL / not proven;
        the whole text stays in the tooltip.
        """
        self._room = None if pixels is None else max(int(pixels), 0)
        self.set_state(self.shown)

    def set_state(self, state: LiveState) -> None:
        self.shown = state
        self.setProperty("live_state", state.state)
        text = state.text if len(state.text) <= MAX_BANNER_CHARS else state.text[:MAX_BANNER_CHARS - 2] + "…"
        self.label.setText(text if self._room is None else
                           self.label.fontMetrics().elidedText(text, Qt.TextElideMode.ElideRight, self._room))
        tip = state.text if not state.tooltip else f"{state.text}\n\n{state.tooltip}"
        clickable = state.pose is not None or state.q is not None
        self.label.setToolTip(tip + ("\n\nClick to select the pose." if clickable else ""))
        self.label.setStyleSheet(STATE_STYLES.get(state.state, ""))
        self.corners.setVisible(False)  # the corners come by themselves when they fit the budget
        self.monte_carlo.setVisible(state.state == OVER_BUDGET)
        self.setVisible(state.state != OFF or bool(state.text))


@dataclass(frozen=True)
class _Plan:
    """One live verification: the study as it stood, its settings and scope, and the grid's size."""

    study: RobotStudy
    levels: int
    max_combinations: int
    scope: str
    per_pose: int
    corners_only: bool


class LiveChecker(QObject):
    """Debounced verification of ``study()`` in its scope (see the module docstring).

    ``study()`` returns the robot to check as the project stands (None for none),
    ``settings()`` its :class:`LiveSettings`, ``blocked()`` a reason not to check (invalid
    cells), or "", and ``angle_unit()`` the unit the banner shows an angle in.
    :attr:`certificate_budget` is the boxes the workspace certificate may examine.
    """

    sig_state_changed = Signal(object)
    """LiveState of the banner."""
    sig_check_ready = Signal(object, object)
    """``(RobotStudy, CheckResult)`` of a finished live check at the survey poses."""
    sig_verification_ready = Signal(object, object)
    """``(RobotStudy, Verification)``: the verdict of the scope (robotol.core.verification)."""
    _sig_boxes = Signal(int, int, int)
    """``(run, boxes examined, budget)`` from the worker (queued to the GUI thread)."""

    def __init__(self, study: Callable[[], RobotStudy | None], settings: Callable[[], LiveSettings],
                 blocked: Callable[[], str] = lambda: "", parent: QObject | None = None,
                 *, enabled: bool = True, angle_unit: Callable[[], str] = lambda: "deg") -> None:
        super().__init__(parent)
        self._study, self._settings, self._blocked = study, settings, blocked
        self._angle_unit = angle_unit
        self.runner = JobRunner(self, threads=LIVE_THREADS)
        self.runner.sig_result_ready.connect(self._on_result)
        self.runner.sig_job_failed.connect(self._on_failed)
        self.runner.sig_progress_changed.connect(self._on_progress)
        self._sig_boxes.connect(self._on_boxes)
        self._posted = False  # a check is asked for at the next turn of the event loop
        self._proof_timer = QTimer(self)
        self._proof_timer.setSingleShot(True)
        self._proof_timer.setInterval(CERTIFY_DELAY_MS)
        self._proof_timer.timeout.connect(self._start_waiting_verification)
        self._waiting: tuple[_Plan, CheckResult] | None = None
        self._enabled = enabled
        self.state = LiveState(OFF, "")
        self.certificate_budget = CERTIFICATE_BUDGET
        #: The survey check's split sides kept from the last check, by levels (incremental_check).
        self._caches: dict[int, CheckCache] = {}
        self._plan: _Plan | None = None
        self._run = 0
        self._shown: LiveState = self.state  # the verdict the running stage adds its progress to

    # ---- Public API

    @property
    def enabled(self) -> bool:
        return self._enabled

    def set_enabled(self, enabled: bool) -> None:
        """Turn live checking on (checks at once) or off (stops the running one)."""
        self._enabled = bool(enabled)
        if self._enabled:
            self.schedule()
        else:
            self._posted = False
            self._proof_timer.stop()
            self.runner.cancel()
            self._set_state(LiveState(OFF, "live check off"))

    @property
    def pending(self) -> bool:
        """True while the survey check waits for the debounce or runs, its verdict or the distances of
        its Results (not the certificate: :attr:`proving`)."""
        return self._posted or (self.runner.busy and self._stage in (
            "live_corners", "live_check", "live_views"))

    @property
    def proving(self) -> bool:
        """True while the verdict of the scope is still to come: a stage runs, or the certificate."""
        return self._posted or self._proof_timer.isActive() or self.runner.busy

    def schedule(self) -> None:
        """An edit was accepted: check again once the edits pause (restarts the debounce)."""
        if not self._enabled:
            return
        self.runner.cancel()
        self._proof_timer.stop()
        self._set_state(LiveState(CHECKING, "checking…"))
        if not self._posted:
            self._posted = True
            QMetaObject.invokeMethod(self, "_check_posted", Qt.ConnectionType.QueuedConnection)

    def cancel(self) -> None:
        """Stop the pending or running live check (an explicit check replaces it)."""
        self._posted = False
        self._proof_timer.stop()
        self.runner.cancel()

    def check_now(self) -> None:
        """Start the live verification at once (cancelling the running one)."""
        self._posted = False
        if not self._enabled:
            return
        study = self._study()
        if study is None:
            self.runner.cancel()
            self._set_state(LiveState(OFF, ""))
            return
        reason = self._blocked()
        if reason:
            self.runner.cancel()
            self._set_state(LiveState(INVALID, f"not checked: {reason}"))
            return
        if not study.poses:
            self.runner.cancel()
            self._set_state(LiveState(NOTHING, f"{study.robot.name}: no survey pose to check"))
            return
        from robotol.core.serial.check import combination_grid
        from robotol.core.workspace.scope import resolve_scope

        settings = self._settings()
        levels, budget = settings.levels, settings.max_combinations
        parameters = len(combination_grid(study.robot, 2).parameters)
        per_pose = levels ** parameters
        total = per_pose * len(study.poses)
        corners = 2 ** parameters
        scope = resolve_scope(settings.scope, studies=(study,))
        over = per_pose > budget
        if over and (levels == 2 or corners > budget):
            self.runner.cancel()
            self._set_state(LiveState(OVER_BUDGET, (
                f"{study.robot.name}: {per_pose:,} combinations per pose at {levels} levels exceed the "
                f"budget of {budget:,} (Settings: Combination budget); run a Monte Carlo check")))
            return
        plan = _Plan(study, levels, budget, scope, per_pose, corners_only=over)
        self._plan = plan
        if levels > 2 and (over or total > LIVE_FAST_COMBINATIONS):
            self._start_check(plan, 2)
        else:
            self._start_check(plan, levels)

    def shutdown(self) -> bool:
        self._posted = False
        self._proof_timer.stop()
        return self.runner.shutdown()

    # ---- Private API: the stages

    @Slot()
    def _check_posted(self) -> None:
        """The posted call of :meth:`schedule`: the check, unless it was started or cancelled meanwhile."""
        if self._posted:
            self.check_now()

    @property
    def _stage(self) -> str:
        return self.runner.kind if self.runner.busy else ""

    def _start_check(self, plan: _Plan, levels: int, *, announce: bool = True) -> None:
        """The exact check at the survey poses at ``levels`` (2: the corners of a finer grid first)."""
        from robotol.core.serial.incremental_check import check_study_incremental

        study, budget = plan.study, plan.max_combinations
        corners = levels != plan.levels
        # The full grid's verdict comes first; its distances (for the Results tab's plots) after it.
        keep = corners and levels ** len(study.robot.tolerances()) * len(study.poses) <= KEEP_DISTANCES_LIMIT
        cache = self._caches.get(levels)
        final = not corners and (plan.scope == "survey")

        def job(progress: Callable[[int, int], bool]) -> tuple[Any, ...]:
            check, new_cache = check_study_incremental(study, levels=levels, keep_distances=keep,
                                                       max_combinations=budget, progress=progress,
                                                       cache=cache)
            verification = None
            if final:  # survey scope: the check is the verdict, worded by the one use case
                from robotol.core.verification import verify_study

                verification = verify_study(study, scope="survey", levels=levels,
                                            max_combinations=budget, check=check, gaps=False)
            return study, check, new_cache, verification

        if announce:
            self._set_state(LiveState(CHECKING, "checking…"))
        self.runner.start("live_corners" if corners else "live_check", f"Checking {study.robot.name}", job)

    def _start_verification(self, plan: _Plan, check: CheckResult) -> None:
        """The verdict of the workspace scope: verify_study with the survey check done, in the worker."""
        from robotol.core.verification import verify_study

        study, budget = plan.study, self.certificate_budget
        self._run += 1
        run, step = self._run, max(1, int(budget * BOX_STEP))
        told = [-step]

        def boxes(done: int, total: int) -> bool:  # in the worker: tell the GUI thread now and then
            if done - told[0] >= step or done >= total:
                told[0] = done
                self._sig_boxes.emit(run, done, total)
            return True

        def job(progress: Callable[[int, int], bool]) -> tuple[RobotStudy, Verification]:
            return study, verify_study(study, scope=plan.scope, levels=plan.levels,
                                       max_combinations=plan.max_combinations, budget=budget,
                                       time_limit=None, gaps=False, check=check, progress=progress,
                                       certificate_progress=boxes)

        # Interruptible: the certificate asks its progress only between its batches of boxes (its
        # polish runs 0.1-0.8 s without), and a cancelled one kept a core beside the next check.
        self.runner.start("live_verify", f"Certifying {study.robot.name}", job, interruptible=True)

    def _set_state(self, state: LiveState) -> None:
        self.state = state
        self.sig_state_changed.emit(state)

    def _show_with(self, shown: LiveState, progress: str) -> None:
        """The verdict known so far, with what still runs."""
        self._shown = shown
        self._set_state(LiveState(shown.state, f"{shown.text} · {progress}", shown.pose, shown.q,
                                  shown.tooltip))

    def _on_result(self, kind: str, result: tuple[Any, ...]) -> None:
        plan = self._plan
        study = result[0]
        if plan is None or study != self._study() or study is not plan.study:
            return  # the project moved on meanwhile; its own check is scheduled
        unit = self._angle_unit()
        if kind == "live_verify":
            verification = result[1]
            self._set_state(verification_state_of(verification, unit))
            self.sig_verification_ready.emit(study, verification)
            return
        if kind == "live_views":
            self.sig_check_ready.emit(study, result[1])
            return
        _, check, cache, verification = result
        self._caches[check.levels] = cache
        self._on_survey_check(kind, plan, check, verification, unit)
        # The Results tab, after the banner has its verdict: with the distances when they are kept.
        if kind == "live_check" and check.combinations <= KEEP_DISTANCES_LIMIT:
            self._start_views(plan, check.levels)
        else:
            self.sig_check_ready.emit(study, check)

    def _start_views(self, plan: _Plan, levels: int) -> None:
        """The survey check again with every combination's distance kept (its sides are cached)."""
        from robotol.core.serial.incremental_check import check_study_incremental

        study, budget, cache = plan.study, plan.max_combinations, self._caches.get(levels)

        def job(progress: Callable[[int, int], bool]) -> tuple[RobotStudy, CheckResult]:
            return study, check_study_incremental(study, levels=levels, keep_distances=True,
                                                  max_combinations=budget, progress=progress,
                                                  cache=cache)[0]

        self.runner.start("live_views", f"Preparing the results of {study.robot.name}", job)

    def _on_survey_check(self, kind: str, plan: _Plan, check: CheckResult,
                         verification: Verification | None, unit: str) -> None:
        """Show a finished survey check and start the stage that follows it, if any."""
        study = plan.study
        if kind == "live_corners":
            shown = live_state_of(check, unit, corners=True)
            if plan.corners_only:
                self._set_state(LiveState(
                    shown.state if shown.state == FAIL else CORNERS,
                    f"{short_survey_text(check, corners=True)}; {plan.levels} levels exceed the budget "
                    f"of {plan.max_combinations:,}", shown.pose,
                    tooltip=f"{shown.text}\n{plan.levels} levels: {plan.per_pose:,} combinations per pose, "
                            f"over the budget of {plan.max_combinations:,} (Settings: Combination "
                            "budget)"))
                return
            shown = LiveState(CORNERS if shown.state == PASS else shown.state,
                              short_survey_text(check, corners=True), shown.pose, tooltip=shown.text)
            self._start_check(plan, plan.levels, announce=False)
            self._show_with(shown, f"full grid, {plan.levels} levels: 0 %")
            return
        if verification is not None:
            self._set_state(verification_state_of(verification, unit))
            self.sig_verification_ready.emit(study, verification)
            return
        shown = live_state_of(check, unit)
        if not check.passed or check.nothing_to_verify:
            self._set_state(shown)  # FAILS whatever the workspace holds: no certificate needed
            return
        self._waiting = (plan, check)
        self._proof_timer.start()
        self._show_with(LiveState(CERTIFYING, short_survey_text(check), shown.pose, tooltip=shown.text),
                        "the workspace certificate follows")

    def _start_waiting_verification(self) -> None:
        if self.runner.busy:  # the Results tab's distances first
            self._proof_timer.start()
            return
        waiting, self._waiting = self._waiting, None
        if waiting is None or waiting[0].study != self._study():
            return
        self._start_verification(*waiting)
        self._show_with(self._shown,
                        f"certifying the workspace: 0 of {self.certificate_budget:,} boxes")

    def _on_progress(self, percent: int) -> None:
        plan = self._plan
        if plan is not None and self._stage == "live_check" and self._shown.state in (CORNERS, FAIL) \
                and self.state.state != CHECKING:
            self._show_with(self._shown, f"full grid, {plan.levels} levels: {percent} %")

    def _on_boxes(self, run: int, done: int, total: int) -> None:
        if run == self._run and self._stage == "live_verify":
            self._show_with(self._shown, f"certifying the workspace: {done:,} of {total:,} boxes")

    def _on_failed(self, kind: str, exc: object) -> None:
        self._set_state(LiveState(ERROR, f"check failed: {exc}"))
