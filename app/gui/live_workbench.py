"""The live workbench part of the main window: the live verdict, out-of-date results, invalid cells.

:class:`LiveWorkbenchMixin` (a base of :class:`~robotol.app.gui.main_window.MainWindow`) keeps
every number on screen current and every typed value kept:

* the live verdict (:mod:`robotol.app.gui.live_check`): a check of the shown robot after every
  accepted edit, in the status bar's banner and the Results tab;
* out-of-date results: a held allocation, transfer, delta design or workspace verification
  whose inputs no longer match the project is marked so in its panel (banner, Re-run,
  dimmed), and its Apply refuses it (:class:`~robotol.app.gui.jobs.JobController`);
* invalid cells: counted in the status bar and on each sheet's tab; jobs, Save and Export
  refuse while there are any, with the list (and the first cell selected); the autosave
  keeps them (:class:`~robotol.app.gui.autosave.PendingEntry`) and recovery restores them.
"""

from __future__ import annotations

from functools import partial
from typing import TYPE_CHECKING, cast

from PySide6.QtWidgets import QMessageBox, QTableView

from robotol.app.gui.autosave import PendingEntry, RecoveryFile
from robotol.app.gui.host import WindowHost
from robotol.app.gui.live_check import LiveSettings, LiveState, live_state_of, verification_state_of
from robotol.app.gui.models.base import CoreTableModel, InvalidCell

if TYPE_CHECKING:
    from collections.abc import Callable

    from robotol.app.gui.host import AppliedResultPanel, StaleResultPanel
    from robotol.app.gui.lazy_panel import LazyPanel
    from robotol.app.gui.panels.results_panel import ResultsPanel
    from robotol.core.model import RobotStudy
    from robotol.core.verification import Verification

#: Invalid cells a refusal lists by name.
MAX_LISTED_CELLS = 20


class LiveWorkbenchMixin(WindowHost):
    """See the module docstring; mixed into the main window, whose attributes it uses."""

    def _connect_workbench(self) -> None:
        """Connect the live check, the staleness and the invalid-cell counts (after the window is built)."""
        self._connect_live_check()
        self._connect_staleness()
        for model in self.sheet_models():
            model.sig_invalid_changed.connect(self._on_invalid_changed)
            model.modelReset.connect(self._on_invalid_changed)
            model.rowsRemoved.connect(self._on_invalid_changed)
            model.ask_grow = lambda sheet, count: self.ask_paste_rows(sheet, count)

    def ask_paste_rows(self, sheet: str, count: int) -> str:
        """A paste runs ``count`` rows past the last one of ``sheet``: ``"add"``, ``"clip"`` or
        ``"cancel"`` (a modal box; tests replace this method)."""
        box = QMessageBox(QMessageBox.Icon.Question, "Paste past the last row",
                          f"The pasted block runs {count} row(s) past the last row of {sheet}.\n\n"
                          f"Add {count} row(s), paste only the part that fits, or cancel the paste?",
                          QMessageBox.StandardButton.NoButton, self)
        add = box.addButton(f"Add {count} row(s)", QMessageBox.ButtonRole.AcceptRole)
        clip = box.addButton("Clip", QMessageBox.ButtonRole.AcceptRole)
        box.addButton(QMessageBox.StandardButton.Cancel)
        box.setDefaultButton(clip)
        box.exec()
        clicked = box.clickedButton()
        return "add" if clicked is add else "clip" if clicked is clip else "cancel"


    def invalid_cells(self) -> list[InvalidCell]:
        """Every cell of every sheet that holds text the project refused."""
        return [cell for model in self.sheet_models() for cell in model.invalid_cells()]

    def refuse_invalid(self, what: str) -> bool:
        """If cells hold refused text, say which (and go to the first) and return True: ``what`` waits."""
        cells = self.invalid_cells()
        if not cells:
            return False
        listed = [f"• {cell.message}" for cell in cells[:MAX_LISTED_CELLS]]
        if len(cells) > MAX_LISTED_CELLS:
            listed.append(f"… and {len(cells) - MAX_LISTED_CELLS} more")
        self.show_error("Invalid cells", f"Cannot {what}: {len(cells)} cell(s) hold entries the project "
                                         "refused. Fix them, or undo them (Ctrl+Z), first:\n\n"
                        + "\n".join(listed))
        self.go_to_cell(cells[0])
        return True

    def go_to_cell(self, cell: InvalidCell) -> None:
        """Show the sheet of ``cell`` and select it."""
        name = self._sheet_names.get(id(cell.model))
        if name is None:
            return
        view = self.tabs.tab(name)
        self.tabs.setCurrentWidget(view)
        if isinstance(view, QTableView):
            index = cell.model.index(cell.row, cell.column)
            view.setCurrentIndex(index)
            view.scrollTo(index)

    def set_live_check(self, on: bool) -> None:
        """Turn the live verdict (a check after every edit) on or off; kept in the settings."""
        self.settings.live_check = bool(on)
        self.live.set_enabled(bool(on))

    def save(self) -> bool:
        """Save, always: invalid cells keep their typed text in the file and come back pink."""
        return super().save() and self._note_invalid_saved()

    def save_as(self, path: str | None = None) -> bool:
        return super().save_as(path) and self._note_invalid_saved()

    def _note_invalid_saved(self) -> bool:
        count = len(self.invalid_cells())
        if count:
            self.statusBar().showMessage(
                f"Saved {self.document.display_name} with {count} invalid cell{'s' if count != 1 else ''} "
                "kept as typed; they stay pink until corrected", 8000)
        return True

    def restore_recovery(self, recovery: RecoveryFile) -> bool:
        """Open a recovery copy, with the invalid entries its cells held (see robotol.app.gui.autosave)."""
        if not super().restore_recovery(recovery):
            return False
        by_name = {name: view.model() for name in set(self._sheet_names.values())  # the sheet shown
                   if isinstance(view := self.tabs.tab(name), QTableView)}
        for entry in recovery.pending:
            model = by_name.get(entry.sheet)
            if (isinstance(model, CoreTableModel) and getattr(model, "_study_index", 0) == entry.robot
                    and entry.row < model.rowCount() and entry.column < model.columnCount()):
                model.set_pending((entry.row, entry.column), (entry.text, entry.message))
        if recovery.pending:
            self.autosaver.save_now()
        return True

    def _on_invalid_changed(self) -> None:
        """Count the invalid cells in the status bar and on each sheet's tab; recheck live."""
        total = 0
        counts: dict[str, int] = {}  # per tab: the Robot tab has a D-H and a chain sheet
        for model in self.sheet_models():
            name = self._sheet_names.get(id(model))
            count = len(model.pending_cells())
            total += count
            if name is not None:
                counts[name] = counts.get(name, 0) + count
        for name, count in counts.items():
            index = self.tabs.indexOf(self.tabs.tab(name))
            self.tabs.setTabText(index, f"{name} ({count} invalid)" if count else name)
        self.invalid_label.setText(f"{total} invalid cell{'s' if total != 1 else ''}")
        listed = self.invalid_cells()[:MAX_LISTED_CELLS]
        self.invalid_label.setToolTip("\n".join(cell.message for cell in listed))
        self.invalid_label.setVisible(total > 0)
        if total != self._invalid_total:
            self._invalid_total = total
            self.live.schedule()

    def _connect_staleness(self) -> None:
        """Out-of-date results: their panels say so, offer Re-run, and Apply refuses them."""
        jobs = self.jobs
        self.document.sig_project_changed.connect(lambda project: jobs.update_staleness())
        self.document.sig_project_changed.connect(lambda project: self._update_actions())
        jobs.sig_stale_changed.connect(self._on_stale_changed)
        for ready in (jobs.sig_allocation_ready, jobs.sig_autofix_ready):
            ready.connect(lambda result: self._update_actions())
        wiring: tuple[tuple[LazyPanel[StaleResultPanel], str, Callable[..., bool] | None], ...]
        wiring = ((self.allocation_panel, "tolerances", jobs.apply_last_tolerances),
                  (self.transfer_panel, "transfer", jobs.apply_transfer),
                  (self.delta_panel, "delta", jobs.apply_delta_design),
                  (self.workspace_panel, "workspace", None))  # no Apply
        for lazy, kind, apply in wiring:
            lazy.call_when_built(partial(self._wire_result_panel, kind, apply))

    def _wire_result_panel(self, kind: str, apply: Callable[..., bool] | None,
                           panel: StaleResultPanel) -> None:
        panel.sig_rerun_requested.connect(partial(self.jobs.rerun, kind))
        if apply is not None:  # the wiring gives an apply only to the panels with an Apply button
            cast("AppliedResultPanel", panel).sig_apply_requested.connect(apply)
        panel.set_stale(self.jobs.is_stale(kind))

    def _result_panel(self, kind: str) -> StaleResultPanel | None:
        panels: dict[str, LazyPanel[StaleResultPanel]] = {
            "tolerances": self.allocation_panel, "transfer": self.transfer_panel,
            "delta": self.delta_panel, "workspace": self.workspace_panel}
        return panels[kind].panel

    def _on_stale_changed(self, kind: str, stale: bool) -> None:
        panel = self._result_panel(kind)
        if panel is not None:
            panel.set_stale(stale)
        self._update_actions()

    def _connect_live_check(self) -> None:
        """The live verdict: a check after every edit, shown in the banner and the Results tab."""
        live = self.live
        self.document.sig_project_changed.connect(lambda project: live.schedule())
        self.robot_combo.currentIndexChanged.connect(lambda index: live.schedule())
        live.sig_state_changed.connect(self.live_banner.set_state)
        live.sig_check_ready.connect(self.jobs.accept_live_check)
        self.live_banner.sig_corners_requested.connect(partial(self.run_check, 2))
        self.live_banner.sig_monte_carlo_requested.connect(lambda: self.run_monte_carlo())
        self.jobs.sig_check_result_ready.connect(self._on_check_shown)
        self.jobs.sig_verification_ready.connect(self._on_verification_shown)
        self.live_banner.sig_pose_requested.connect(self._select_verdict_pose)
        self.results_panel.connect_when_built((live.sig_state_changed, "set_live_state"))
        self.results_panel.call_when_built(self._on_results_panel_built)

    def _on_check_shown(self, study: object, check: object) -> None:
        """A check shown with the live verdict off sets the banner (the live one sets its own, an
        explicit Check its verdict of the scope after it)."""
        if study == self._live_study() and not self.live.enabled:
            self.live_banner.set_state(live_state_of(check, self.angle_unit))

    def _on_verification_shown(self, study: object, verification: Verification) -> None:
        """The explicit Check's verdict of the scope (robotol.core.verification) sets the banner."""
        if study == self._live_study():
            self.live_banner.set_state(verification_state_of(verification, self.angle_unit))

    def _select_verdict_pose(self, state: LiveState) -> None:
        """The verdict chip was clicked: select its survey pose in the Results tab, or name its
        workspace pose (not a survey pose) in the status bar."""
        if state.pose is not None:
            self.show_tab("Results")
            panel = self.results_panel.build()
            if getattr(panel, "_result", None) is not None and 0 <= state.pose < panel.summary.rowCount():
                panel.select_pose(state.pose)
                panel.summary.selectRow(state.pose)
        elif state.q is not None:
            from robotol.core import units

            q = ", ".join(units.value_text(v, True, self.angle_unit, 6) for v in state.q)
            self.statusBar().showMessage(f"Failing pose of the workspace: q = ({q}) — add it on the "
                                         "Poses sheet to see its combinations", 30_000)

    def _on_results_panel_built(self, panel: ResultsPanel) -> None:
        """The Results tab prepares poses in the worker, shows each check, and the held one now."""
        panel.prepare_in_worker = True
        self.sig_check_result_ready.connect(
            lambda study, check: panel.set_check_result(study, check, self.jobs.views_of(check)))
        held = self.jobs.results.check
        if held is not None and getattr(panel, "_result", None) is None:
            panel.set_check_result(*held, self.jobs.views_of(held[1]))

    def _live_study(self) -> RobotStudy | None:
        studies = self.document.project.studies
        if not studies or not self._has_project:
            return None
        return studies[min(self.robot_index, len(studies) - 1)]

    def _live_settings(self) -> LiveSettings:
        check = self.document.project.check
        return LiveSettings(check.levels, check.max_combinations, check.scope)

    def _live_blocked(self) -> str:
        invalid = self.invalid_cells()
        if not invalid:
            return ""
        return f"{len(invalid)} invalid cell{'s' if len(invalid) != 1 else ''}"

    def _pending_entries(self) -> list[PendingEntry]:
        """The invalid entries of the cells, for the recovery file."""
        return [PendingEntry(self._sheet_names.get(id(cell.model), ""),
                             getattr(cell.model, "_study_index", 0),
                             cell.row, cell.column, cell.text, cell.message)
                for cell in self.invalid_cells()]
