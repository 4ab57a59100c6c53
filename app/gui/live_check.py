"""The live verdict: the exact check of the shown robot, recomputed as the designer types.

:class:`LiveChecker` restarts the exact check (:func:`robotol.core.serial.check.check_study`)
of the current robot in its own :class:`~robotol.app.gui.workers.JobRunner` a short
while (:data:`DEBOUNCE_MS`) after every accepted edit of a robot, pose or
requirement, cancelling the one still running; explicit jobs (allocation,
workspace, …) run in the window's runner and are never cancelled by it. Its
state goes out through :attr:`LiveChecker.sig_state_changed` (for the banner)
and a finished check through :attr:`LiveChecker.sig_check_ready`. A check larger
than :data:`LIVE_MAX_COMBINATIONS` (or than the project's budget) is not started:
the state says so and offers the corner check (2 levels).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from PySide6.QtCore import QObject, QTimer, Signal
from PySide6.QtWidgets import QHBoxLayout, QLabel, QPushButton, QWidget

from robotol.app.gui.workers import JobRunner
from robotol.core import units
from robotol.core.model import RobotStudy
from robotol.core.workspace.scope import survey_phrase

if TYPE_CHECKING:
    from robotol.core.serial.check import CheckResult

#: Quiet time after an edit before the live check starts, ms.
DEBOUNCE_MS = 50
#: Largest check (combinations × poses) run live; larger ones wait for Run → Check.
LIVE_MAX_COMBINATIONS = 20_000_000
#: Distances are kept (for the Results tab's plots) up to this many in total.
KEEP_DISTANCES_LIMIT = 30_000_000

#: Live states: what the banner shows.
CHECKING, PASS, FAIL, NOTHING, OVER_BUDGET, INVALID, ERROR, OFF = (
    "checking", "pass", "fail", "nothing to verify", "over budget", "invalid", "error", "off")


@dataclass(frozen=True)
class LiveState:
    """What the live verdict banner shows: ``state`` (a module constant) and its text."""

    state: str
    text: str


def live_state_of(check: CheckResult, angle_unit: str = "deg") -> LiveState:
    """The banner of a finished :class:`~robotol.core.serial.check.CheckResult`.

    With an orientation limit the largest angle and the limit follow the distance
    (in ``angle_unit``): ``FAIL 0.869220 mm, 0.08599° > 0.08° at pose 9 (r = 1 mm, …)``, or
    ``… mm at pose 3, …° > …° at pose 9 (…)`` when the two are largest at different poses.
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
    return LiveState(state, f"{head} {figures} (r = {check.radius:g} mm, {check.robot}, "
                            f"{survey_phrase(len(check.poses))})")


def angle_verdict(check: Any, angle_unit: str = "deg") -> str:
    """``"0.08599° > 0.08° at pose 9"``: a check's largest angle against its orientation limit."""
    shown = units.value_text(check.max_angle, True, angle_unit, 4)
    limit = units.value_text(check.angle_limit, True, angle_unit, 4)
    sign = ">" if check.max_angle > check.angle_limit else "≤"
    return f"{shown} {sign} {limit} at pose {check.worst_angle_pose + 1}"


#: Banner style of each state.
STATE_STYLES = {
    PASS: "color: white; background: #1a7f37; font-weight: bold; padding: 1px 6px;",
    FAIL: "color: white; background: #b00020; font-weight: bold; padding: 1px 6px;",
    CHECKING: "color: #555; padding: 1px 6px;",
    NOTHING: "color: black; background: #e0e0e0; padding: 1px 6px;",
    OVER_BUDGET: "color: black; background: #ffd966; padding: 1px 6px;",
    INVALID: "color: black; background: #ffd7d7; padding: 1px 6px;",
    ERROR: "color: white; background: #b00020; padding: 1px 6px;",
    OFF: "",
}


class LiveVerdictBanner(QWidget):
    """The status bar's live verdict: a coloured label and, over budget, "Check corners"."""

    sig_corners_requested = Signal()
    """The user asked for the corner check (2 levels) instead of the over-budget one."""
    sig_monte_carlo_requested = Signal()
    """The user asked for a Monte Carlo check instead of the over-budget exact one."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("live_verdict")
        self.label = QLabel("", self)
        self.label.setObjectName("live_verdict_label")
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

    def set_state(self, state: LiveState) -> None:
        self.setProperty("live_state", state.state)
        text = state.text if len(state.text) <= 90 else state.text[:88] + "…"
        self.label.setText(text)
        self.label.setToolTip(state.text)
        self.label.setStyleSheet(STATE_STYLES.get(state.state, ""))
        self.corners.setVisible(state.state == OVER_BUDGET)
        self.monte_carlo.setVisible(state.state == OVER_BUDGET)
        self.setVisible(state.state != OFF or bool(state.text))


class LiveChecker(QObject):
    """Debounced exact check of ``study()`` (see the module docstring).

    ``study()`` returns the robot to check as the project stands (None for
    none), ``settings()`` the check's ``(levels, max_combinations)``, and
    ``blocked()`` a reason not to check (invalid cells), or "", and ``angle_unit()`` the unit
    the banner shows an orientation figure in.
    """

    sig_state_changed = Signal(object)
    """LiveState of the banner."""
    sig_check_ready = Signal(object, object)
    """``(RobotStudy, CheckResult)`` of a finished live check."""

    def __init__(self, study: Callable[[], RobotStudy | None], settings: Callable[[], tuple[int, int]],
                 blocked: Callable[[], str] = lambda: "", parent: QObject | None = None,
                 *, enabled: bool = True, angle_unit: Callable[[], str] = lambda: "deg") -> None:
        super().__init__(parent)
        self._study, self._settings, self._blocked = study, settings, blocked
        self._angle_unit = angle_unit
        self.runner = JobRunner(self)
        self.runner.sig_result_ready.connect(self._on_result)
        self.runner.sig_job_failed.connect(self._on_failed)
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(DEBOUNCE_MS)
        self._timer.timeout.connect(self.check_now)
        self._enabled = enabled
        self.state = LiveState(OFF, "")
        self._running_study: RobotStudy | None = None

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
            self._timer.stop()
            self.runner.cancel()
            self._set_state(LiveState(OFF, "live check off"))

    @property
    def pending(self) -> bool:
        """True while a check waits for the debounce or runs."""
        return self._timer.isActive() or self.runner.busy

    def schedule(self) -> None:
        """An edit was accepted: check again once the edits pause (restarts the debounce)."""
        if not self._enabled:
            return
        self.runner.cancel()
        self._set_state(LiveState(CHECKING, "checking…"))
        self._timer.start()

    def cancel(self) -> None:
        """Stop the pending or running live check (an explicit check replaces it)."""
        self._timer.stop()
        self.runner.cancel()

    def check_now(self) -> None:
        """Start the live check at once (cancelling the running one)."""
        self._timer.stop()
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

        levels, budget = self._settings()
        parameters = len(combination_grid(study.robot, 2).parameters)
        per_pose = levels ** parameters
        if per_pose > budget or per_pose * len(study.poses) > LIVE_MAX_COMBINATIONS:
            self.runner.cancel()
            corners = 2 ** parameters * len(study.poses)
            self._set_state(LiveState(OVER_BUDGET, (
                f"{study.robot.name}: {per_pose * len(study.poses):,} combinations at {levels} levels "
                f"is too large to check live; check the corners (2 levels, {corners:,}) or run a "
                "Monte Carlo check")))
            return
        keep = per_pose * len(study.poses) <= KEEP_DISTANCES_LIMIT
        self.start(study, levels, budget, keep)

    def start(self, study: RobotStudy, levels: int, budget: int, keep: bool) -> None:
        """Run the exact check of ``study`` in the live runner."""
        from robotol.core.serial.check import check_study

        self._set_state(LiveState(CHECKING, "checking…"))
        self.runner.start("live_check", f"Checking {study.robot.name}",
                          lambda progress: (study, check_study(study, levels=levels, keep_distances=keep,
                                                               max_combinations=budget,
                                                               progress=progress)))

    def shutdown(self) -> bool:
        self._timer.stop()
        return self.runner.shutdown()

    # ---- Private API

    def _set_state(self, state: LiveState) -> None:
        self.state = state
        self.sig_state_changed.emit(state)

    def _on_result(self, kind: str, result: tuple[RobotStudy, CheckResult]) -> None:
        study, check = result
        if study != self._study():
            return  # the project moved on meanwhile; its own check is scheduled
        self._set_state(live_state_of(check, self._angle_unit()))
        self.sig_check_ready.emit(study, check)

    def _on_failed(self, kind: str, exc: object) -> None:
        self._set_state(LiveState(ERROR, f"check failed: {exc}"))
