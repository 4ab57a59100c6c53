"""The live verdict of a delta robot: its check after every edit, off the GUI thread (issue 27 item 7).

:class:`DeltaLiveChecker` does for a delta-only project what the serial live check does
for a serial robot: after each edit (debounced by :data:`DEBOUNCE_MS`) it runs
:func:`robotol.core.delta.check_design` — σ of both models and f = |σ| at every survey
pose against f_max, the verdict by the governing model — in a worker thread, and puts
the verdict on the status bar's chip. A newer edit supersedes an older check (its
result is dropped); invalid cells block it, as they block every job.
"""

from __future__ import annotations

from functools import partial
from typing import TYPE_CHECKING, Any

from PySide6.QtCore import QObject, QThreadPool, QTimer
from superqt.utils import create_worker

from robotol.app.gui.live_check import CHECKING, ERROR, FAIL, INVALID, PASS, LiveState

if TYPE_CHECKING:
    from robotol.app.gui.main_window import MainWindow
    from robotol.core.delta import DeltaRobot

#: Quiet time after an edit before the delta is checked, ms (as the serial live check's).
DEBOUNCE_MS = 50
#: Longest wait for a running check when the window closes, ms.
SHUTDOWN_WAIT_MS = 5_000


def delta_state(check: Any) -> LiveState:
    """The chip of a finished :class:`~robotol.core.delta.design.DeltaCheck`."""
    head = "PASS" if check.passed else "FAIL"
    model = "closed loop" if check.governing_model == "closed_loop" else "Eq. 19"
    return LiveState(PASS if check.passed else FAIL,
                     f"{head} f = {check.max_f:.6f} mm at pose {check.worst_pose + 1} "
                     f"(f_max = {check.f_max:g} mm, {model} σ governs, delta robot)")


class DeltaLiveChecker(QObject):
    """Debounced :func:`~robotol.core.delta.check_design` of the open project's delta robot."""

    def __init__(self, window: MainWindow) -> None:
        super().__init__(window)
        self._window = window
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(DEBOUNCE_MS)
        self._timer.timeout.connect(self._start)
        self._generation = 0
        self._workers: list[Any] = []
        self.state: LiveState | None = None
        window.document.sig_project_changed.connect(lambda project: self.schedule())

    # ---- Public API

    @property
    def pending(self) -> bool:
        """True while a check is scheduled or running."""
        return self._timer.isActive() or bool(self._workers)

    def schedule(self) -> None:
        """Check again soon (after an edit), if the project is a delta robot's and live checks are on."""
        project = self._window.document.project
        if project.delta is None or project.studies or not self._window.settings.live_check:
            return
        self._generation += 1  # whatever runs now is superseded
        self._timer.start()

    def shutdown(self) -> None:
        """Stop scheduling and wait for a running check (the window closes)."""
        self._timer.stop()
        self._generation += 1
        if self._workers:
            QThreadPool.globalInstance().waitForDone(SHUTDOWN_WAIT_MS)

    # ---- Private API

    def _start(self) -> None:
        from robotol.core.delta import check_design

        window = self._window
        robot: DeltaRobot | None = window.document.project.delta
        if robot is None:
            return
        invalid = window.invalid_cells()
        if invalid:
            self._show(LiveState(INVALID, f"{len(invalid)} invalid cell{'s' if len(invalid) != 1 else ''}: "
                                 "no verdict until corrected"))
            return
        generation = self._generation
        self._show(LiveState(CHECKING, "checking the delta robot…"))
        worker = create_worker(check_design, robot, _start_thread=False)
        worker.returned.connect(lambda check: self._done(generation, check))
        worker.errored.connect(lambda exc: self._failed(generation, exc))
        worker.finished.connect(partial(self._forget, worker))
        self._workers.append(worker)
        worker.start()

    def _forget(self, worker: Any, *args: Any) -> None:
        if worker in self._workers:
            self._workers.remove(worker)

    def _done(self, generation: int, check: Any) -> None:
        if generation == self._generation:
            self._show(delta_state(check))

    def _failed(self, generation: int, exc: BaseException) -> None:
        if generation == self._generation:
            self._show(LiveState(ERROR, f"delta check failed: {exc}"))

    def _show(self, state: LiveState) -> None:
        self.state = state
        self._window.live_banner.set_state(state)
