"""RoboTol's main window: the project's sheets as workbook tabs, the jobs in a worker.

The window holds one :class:`~robotol.app.gui.project_document.ProjectDocument`. Without a
project (plain ``robotol``) it shows the start page, :class:`~robotol.app.gui.welcome.WelcomeWidget`
(samples, recent projects, New, Open), in place of the sheets until the user picks
something; Help → Welcome shows it again. An :class:`~robotol.app.gui.autosave.Autosaver`
copies the unsaved project to a recovery folder every minute (configurable in
:class:`~robotol.app.gui.settings.AppSettings`), and :meth:`MainWindow.recover_unsaved_work`
offers what a crashed session left there at the next start. The sheets
(D-H table, survey poses, settings, family, delta geometry and features) are
table models over it; the result panels (check, allocation, transfer, delta
design, workspace) receive results only through the job controller's ``sig_*_ready``
signals (which the window names as properties, the same signal objects).

The window is a shell over its parts: the tabs are a
:class:`~robotol.app.gui.workbook.WorkbookTabs`; its actions, menus and toolbar are
the tables of :mod:`robotol.app.gui.actions`; New, Open, Save, Import, Add robots and
recovery come from :class:`~robotol.app.gui.project_files.ProjectFilesMixin`; every
computation is a job of the :class:`~robotol.app.gui.jobs.JobController` (one job at
a time in the worker, a new one cancels the old, Cancel stops it at the job's
next progress call, closing the window shuts it down; the GUI thread never
computes), which keeps the results in typed fields; and File → Export to Excel /
design report and the result tables' "Export table as CSV…" are
:class:`~robotol.app.gui.exports.Exports`.

Run ``robotol`` (or ``python -m robotol.app.gui.main_window [PROJECT]``).
"""

from __future__ import annotations

import sys
from dataclasses import replace
from functools import partial
from typing import TYPE_CHECKING

from PySide6.QtCore import QSize, Qt, QTimer, Signal, SignalInstance
from PySide6.QtGui import QCloseEvent, QDragEnterEvent, QDropEvent, QGuiApplication
from PySide6.QtWidgets import (
    QAbstractItemView,
    QApplication,
    QComboBox,
    QLabel,
    QMainWindow,
    QMessageBox,
    QStackedWidget,
    QTableView,
    QToolBar,
    QWidget,
)

from robotol.app.gui import about
from robotol.app.gui.actions import build_actions, build_menus, build_toolbar
from robotol.app.gui.autosave import Autosaver
from robotol.app.gui.delta_live import DeltaLiveChecker
from robotol.app.gui.exports import Exports, add_csv_export_action
from robotol.app.gui.family_transfer import FamilyTransferMixin
from robotol.app.gui.jobs import JobController
from robotol.app.gui.live_check import LiveChecker
from robotol.app.gui.live_workbench import LiveWorkbenchMixin
from robotol.app.gui.models.base import CoreTableModel
from robotol.app.gui.monte_carlo import MonteCarloDialog, MonteCarloHolder
from robotol.app.gui.palette import dark_palette
from robotol.app.gui.project_document import ProjectDocument
from robotol.app.gui.project_files import (
    DEFAULT_PROJECT,
    ProjectFilesMixin,
    dropped_project_file,
    stored_results_of,
)
from robotol.app.gui.robot_conversion import RobotConversionMixin
from robotol.app.gui.settings import DEFAULT_WORKSPACE_SAMPLES, AppSettings
from robotol.app.gui.startup import configure_application
from robotol.app.gui.status_bar import StatusBarMixin
from robotol.app.gui.table_view import SheetView, install_result_keys
from robotol.app.gui.welcome import WelcomeWidget
from robotol.app.gui.workbook import WorkbookTabs
from robotol.app.gui.yield_allocation import ask_and_run
from robotol.app.gui.yield_allocation import show_result as show_yield_result
from robotol.core.model import DisplaySettings, Project, RobotStudy
from robotol.core.serial.chain import ChainRobot
from robotol.core.serial.monte_carlo_study import MonteCarloSettings

if TYPE_CHECKING:
    from robotol.app.gui.panels.workspace_panel import WorkspacePanel

#: Poses the workspace verification screens until the Workspace tab sets another count
#: (which the settings then keep between sessions).
WORKSPACE_SAMPLES = DEFAULT_WORKSPACE_SAMPLES


class MainWindow(StatusBarMixin, LiveWorkbenchMixin, ProjectFilesMixin, RobotConversionMixin,
                 FamilyTransferMixin, QMainWindow):
    """The workbench window (see the module docstring).

    Its actions are the attributes ``action_<name>`` of the names in
    :data:`robotol.app.gui.actions.ACTIONS` (and ``action_undo``, ``action_redo``).
    """

    sig_workspace_samples_changed = Signal(int)
    """Poses the next workspace verification screens."""
    sig_angle_unit_changed = Signal(str)
    """``"deg"`` or ``"rad"``: the unit angles are shown in."""
    sig_results_cleared = Signal()
    """Another project was opened: the result panels empty themselves."""

    # The job controller's result signals, named on the window for its parts and tests: the very
    # same signal objects (connected to, never re-declared and relayed; issue 23 item 4).

    @property
    def sig_check_result_ready(self) -> SignalInstance:
        """``(RobotStudy, CheckResult)`` of a finished check (the job controller's own signal)."""
        return self.jobs.sig_check_result_ready

    @property
    def sig_allocation_ready(self) -> SignalInstance:
        """AllocationResult of a finished first allocation."""
        return self.jobs.sig_allocation_ready

    @property
    def sig_autofix_ready(self) -> SignalInstance:
        """AutofixResult of a finished auto-fix."""
        return self.jobs.sig_autofix_ready

    @property
    def sig_transfer_ready(self) -> SignalInstance:
        """FamilyResult of a finished family transfer."""
        return self.jobs.sig_transfer_ready

    @property
    def sig_delta_design_ready(self) -> SignalInstance:
        """DeltaDesignResult of a finished delta design."""
        return self.jobs.sig_delta_design_ready

    @property
    def sig_workspace_ready(self) -> SignalInstance:
        """``(RobotStudy, WorkspaceResult)`` of a finished workspace verification."""
        return self.jobs.sig_workspace_ready

    @property
    def sig_accuracy_map_ready(self) -> SignalInstance:
        """AccuracyMap of a finished accuracy map (after a verification or on request)."""
        return self.jobs.sig_accuracy_map_ready

    @property
    def sig_export_ready(self) -> SignalInstance:
        """``(kind, path)`` of a written export: ``"excel"``, ``"report"`` or ``"csv"``."""
        return self.jobs.sig_export_ready

    def __init__(self, project: str | Project | None = DEFAULT_PROJECT,
                 settings: AppSettings | None = None, parent: QWidget | None = None) -> None:
        """``project``: a path, ``sample:NAME`` or Project to open, or None for the start page."""
        super().__init__(parent)
        self.settings = settings or AppSettings()
        self.jobs = JobController(self, self)
        self.jobs.sig_workbook_imported.connect(self.open_imported_workbook)
        self._monte_carlo_settings: MonteCarloSettings | None = None
        self.jobs.sig_yield_ready.connect(lambda result: show_yield_result(self, result))
        self.runner = self.jobs.runner
        self.live = LiveChecker(self._live_study, self._live_settings, self._live_blocked, self,
                                enabled=self.settings.live_check, angle_unit=lambda: self.angle_unit)
        self.exports = Exports(self, self.jobs)
        self.last_error: str = ""
        self.error_box: QMessageBox | None = None
        self._workspace_samples = self.settings.workspace_samples
        #: False while the start page stands in for a project the user has not picked yet.
        self._has_project = True
        self._invalid_total = 0
        self._grow_timer = QTimer(self)
        self._grow_timer.setSingleShot(True)
        self._grow_timer.setInterval(0)
        self._grow_timer.timeout.connect(self._grow_sheet_columns)
        initial, source, path = self._initial_project(project)
        self.document = ProjectDocument(initial, path, self, source=source)
        self.document.results_to_store = self.jobs.stored_results
        #: The live verdict of a delta-only project (robotol.app.gui.delta_live).
        self.delta_live = DeltaLiveChecker(self)
        self.document.invalid_to_store = lambda: [entry.to_dict() for entry in self._pending_entries()]
        #: The Monte Carlo estimate shown in its tab: its inputs, staleness, storing and restoring.
        self.monte_carlo = MonteCarloHolder(self)
        self.document.results_to_store = lambda: [*self.jobs.stored_results(), *self.monte_carlo.stored()]
        if path:
            self.document.stored_results = stored_results_of(path)

        self.setObjectName("RoboTolMainWindow")
        self.setAcceptDrops(True)
        self._build_sheets()
        self._build_actions()
        self._build_status_bar()
        self._connect()
        self._build_autosave()
        # The columns are fitted once, when the project is shown below (each fit of every sheet
        # costs about 30 ms).
        self._apply_angle_unit(self.angle_unit)
        self._apply_split_tolerances(self.settings.split_tolerances)
        if self.settings.dark_palette:
            self.action_dark.setChecked(True)
        self._restore_geometry()
        self._on_project_loaded(self.document.project)
        if project is None:  # the default sample stays hidden behind the start page
            self._has_project = False
            self.show_welcome()
        self._update_title()
        self.live.schedule()  # the verdict of the project as opened
        self.delta_live.schedule()
        if isinstance(project, str) and source != project:
            QTimer.singleShot(0, partial(self.show_error, "Cannot open project", self._open_error))

    # ---- Public API: view

    def set_angle_unit(self, unit: str) -> None:
        """Show and type angles in ``"deg"`` or ``"rad"``: the project's setting (undoable)."""
        project = self.document.project
        if project.display.angle_unit != unit:
            self.document.apply(replace(project, display=DisplaySettings(unit)),
                                f"Angles in {'degrees' if unit == 'deg' else 'radians'}")
        self._show_angle_unit(unit)

    @property
    def angle_unit(self) -> str:
        """``"deg"`` or ``"rad"``: the open project's angle unit (every table, plot and report)."""
        return self.document.project.display.angle_unit

    def _show_angle_unit(self, unit: str) -> None:
        self._apply_angle_unit(unit)
        self.fit_columns()

    def _apply_angle_unit(self, unit: str) -> None:
        """Every sheet, plot and action in ``unit``; the columns are fitted by the caller."""
        self.settings.angle_unit = unit
        for model in self.sheet_models():
            model.set_angle_unit(unit)
        self.sig_angle_unit_changed.emit(unit)
        (self.action_degrees if unit == "deg" else self.action_radians).setChecked(True)

    def set_split_tolerances(self, split: bool) -> None:
        """Lower/upper tolerance columns (True) or a symmetric ± column per parameter."""
        self._apply_split_tolerances(split)
        self.dh_view.fit_columns()

    def _apply_split_tolerances(self, split: bool) -> None:
        self.settings.split_tolerances = split
        self.dh_model.set_split_tolerances(split)
        self.chain_model.set_split_tolerances(split)
        self.action_split.setChecked(split)

    def set_dark_palette(self, dark: bool) -> None:
        self.settings.dark_palette = dark
        app = QApplication.instance()
        if isinstance(app, QApplication):
            app.setPalette(dark_palette() if dark else app.style().standardPalette())

    def select_robot(self, index: int) -> None:
        """Show robot ``index`` of the project (the sample or a family member) in the sheets."""
        self.tabs.select_robot(index)  # the Robot tab in the robot's form: D-H or chain
        if self.robot_combo.currentIndex() != index:
            self.robot_combo.setCurrentIndex(index)
        self.update_conversion_actions()

    @property
    def robot_index(self) -> int:
        return max(0, self.robot_combo.currentIndex())

    def sheet_models(self) -> list[CoreTableModel]:
        return self.tabs.sheet_models()

    def sheet_view(self, name: str) -> QWidget:
        """The tab called ``name`` ("Robot", "Poses", "Settings", "Family", "Results", …)."""
        return self.tabs.tab(name)

    def show_tab(self, name: str) -> None:
        self.tabs.show_tab(name)

    def tab_names(self) -> list[str]:
        return self.tabs.tab_names()

    def fit_columns(self) -> None:
        """Size every sheet's columns to their contents, within sensible limits."""
        self.tabs.fit_columns()

    def show_welcome(self) -> None:
        """Show the start page in place of the sheets (Help → Welcome); the project stays open."""
        self.welcome.set_recent(self.settings.recent_files)
        self.welcome.set_back_target(self.document.display_name if self._has_project else None)
        self.stack.setCurrentWidget(self.welcome)
        self._update_actions()
        self._update_title()

    def show_sheets(self) -> None:
        """Back from the start page to the open project's sheets (nothing if none was picked)."""
        if not self._has_project:
            return
        self.stack.setCurrentWidget(self.tabs)
        self._update_actions()
        self._update_title()

    @property
    def welcome_visible(self) -> bool:
        """True while the start page is shown instead of the sheets."""
        return self.stack.currentWidget() is self.welcome

    def current_sheet(self) -> SheetView | None:
        if self.welcome_visible:
            return None
        widget = self.tabs.currentWidget()
        return widget if isinstance(widget, SheetView) else None

    def show_about(self) -> None:
        about.show_about(self)

    def show_shortcuts(self) -> None:
        """Help → Keyboard shortcuts."""
        about.show_shortcuts(self, self._actions.values())

    def show_user_guide(self) -> None:
        """Help → User guide (F1)."""
        from robotol.app.gui.user_guide import show_user_guide

        self._user_guide = show_user_guide(self)

    # ---- Public API: editing

    def copy_cells(self) -> None:
        """Edit → Copy: the selected cells of the sheet shown."""
        sheet = self.current_sheet()
        if sheet is not None:
            sheet.copy_selection()

    def paste_cells(self) -> None:
        """Edit → Paste: cells from the clipboard into the sheet shown."""
        sheet = self.current_sheet()
        if sheet is not None:
            sheet.paste()

    def insert_rows(self) -> None:
        sheet = self.current_sheet()
        if sheet is not None:
            sheet.insert_rows()

    def delete_rows(self) -> None:
        sheet = self.current_sheet()
        if sheet is not None:
            sheet.delete_rows()

    # ---- Public API: jobs (see robotol.app.gui.jobs)

    def run_check(self, levels: int | None = None) -> None:
        """The exact combination check of the selected robot (``levels``: the project's if None)."""
        if self.refuse_invalid("check"):
            return
        self.live.cancel()
        self.jobs.run_check(levels)

    def run_monte_carlo(self, settings: MonteCarloSettings | None = None) -> None:
        """Run → Monte Carlo check…: ask for the settings (unless given), then sample every pose."""
        if settings is None:
            dialog = MonteCarloDialog(self._monte_carlo_settings, self)
            if dialog.exec() != MonteCarloDialog.DialogCode.Accepted:
                return
            settings = dialog.settings()
        self._monte_carlo_settings = settings
        self.monte_carlo.started(self.jobs_study())
        self.jobs.run_monte_carlo(settings)

    def run_yield_allocation(self) -> None:
        """Run → Allocate for a yield target… (:func:`robotol.app.gui.yield_allocation.ask_and_run`)."""
        ask_and_run(self)

    def jobs_study(self) -> RobotStudy | None:
        """The study a job of the selected robot runs on (None without a serial robot)."""
        studies = self.document.project.studies
        return studies[min(self.robot_index, len(studies) - 1)] if studies else None

    def run_allocate(self) -> None:
        """First allocation of the selected robot."""
        if not self.refuse_invalid("allocate"):
            self.jobs.run_allocate()

    def run_autofix(self) -> None:
        """Auto-fix of the selected robot's tolerances, with the options of Run → Auto-fix options."""
        if not self.refuse_invalid("auto-fix"):
            self.jobs.run_autofix(loosen=self.settings.autofix_loosen, margin=self.settings.autofix_margin)

    def edit_autofix_options(self) -> bool:
        """Run → Auto-fix options…: narrow only, or loosen up to a margin of r (kept in the settings)."""
        from robotol.app.gui.autofix_options import AutofixOptionsDialog

        dialog = AutofixOptionsDialog(self.settings.autofix_loosen, 100.0 * self.settings.autofix_margin,
                                      self)
        if dialog.exec() != AutofixOptionsDialog.DialogCode.Accepted:
            return False
        self.settings.autofix_loosen, self.settings.autofix_margin = dialog.options()
        return True

    def run_transfer(self) -> None:
        """Transfer the sample robot's tolerances to the family (D-H robots: Eq. 8 compares d and a)."""
        chains = [s.robot.name for s in self.document.project.studies if isinstance(s.robot, ChainRobot)]
        if chains:
            self.show_error("Cannot transfer", "The family transfer compares D-H link lengths (serial "
                            f"paper Eq. 8); {', '.join(chains)} in chain (URDF) form have none.")
        elif not self.refuse_invalid("transfer") and self._transfer_sample_ready():
            self.jobs.run_transfer()

    def run_delta_design(self) -> None:
        """Cost-minimal tolerances of the project's delta robot."""
        if not self.refuse_invalid("design the delta robot"):
            self.jobs.run_delta_design()

    def run_workspace(self) -> None:
        """Search the joint ranges for the worst pose, then map it (one job)."""
        if not self.refuse_invalid("verify the workspace"):
            self.jobs.run_workspace()

    def run_accuracy_map(self, joint_x: int, joint_y: int, steps: int) -> None:
        """The accuracy map over joints ``joint_x``, ``joint_y`` (from 1) of the last verification."""
        self.jobs.run_accuracy_map(joint_x, joint_y, steps)

    def cancel_job(self) -> None:
        self.jobs.cancel()

    def apply_last_tolerances(self) -> bool:
        """Put the tolerances of the last allocation / auto-fix into the project (undoable)."""
        return not self.refuse_invalid("apply tolerances") and self.jobs.apply_last_tolerances()

    @property
    def workspace_samples(self) -> int:
        """Poses the workspace verification screens (the Workspace tab's setting)."""
        return self._workspace_samples

    def set_workspace_samples(self, samples: int) -> None:
        if int(samples) != samples or samples < 1:
            raise ValueError(f"the workspace screen needs a positive number of poses, got {samples}")
        if int(samples) != self._workspace_samples:
            self._workspace_samples = int(samples)
            self.settings.workspace_samples = self._workspace_samples
            self.sig_workspace_samples_changed.emit(self._workspace_samples)

    def build_result_panels(self, *, one_per_turn: bool = False) -> None:
        """Build every result tab's panel (a result is about to reach them); ``one_per_turn``: ahead
        of a result, one panel per event-loop turn (robotol.app.gui.lazy_panel.build_one_per_turn)."""
        if one_per_turn:
            from robotol.app.gui.lazy_panel import build_one_per_turn

            build_one_per_turn(self.tabs.result_panels())
            return
        for panel in self.tabs.result_panels():
            panel.build()

    # ---- Public API: exports (see robotol.app.gui.exports)

    def export_excel(self, path: str | None = None) -> bool:
        """Write the project and the results held for it to an ``.xlsx`` workbook, in the worker."""
        return not self.refuse_invalid("export") and self.exports.export_excel(path)

    def export_report(self, path: str | None = None) -> bool:
        """Write the design report (``.html`` or ``.pdf``) of the project, in the worker."""
        return not self.refuse_invalid("export") and self.exports.export_report(path)

    def export_table_csv(self, view: QAbstractItemView, path: str | None = None) -> bool:
        """Write the table ``view`` shows to a CSV file, in the worker."""
        return self.exports.export_table_csv(view, path)

    # ---- Public API: messages

    def show_error(self, title: str, message: str) -> None:
        """Show an error without blocking (the box is window-modal; ``last_error`` keeps the text)."""
        self.last_error = message
        if self.error_box is not None:
            self.error_box.close()
        box = QMessageBox(QMessageBox.Icon.Critical, title, message, QMessageBox.StandardButton.Ok, self)
        box.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        box.setWindowModality(Qt.WindowModality.WindowModal)
        self.error_box = box
        box.open()

    # ---- Qt events

    def closeEvent(self, event: QCloseEvent) -> None:
        if not self.maybe_save():
            event.ignore()
            return
        self.runner.shutdown()
        self.live.shutdown()
        self.delta_live.shutdown()
        if self.results_panel.panel is not None:
            self.results_panel.panel.shutdown()
        self.autosaver.stop()  # a normal end: no recovery copy is left behind
        self.settings.geometry = self.saveGeometry()
        self.settings.window_state = self.saveState()
        self.settings.sync()
        event.accept()

    def dragEnterEvent(self, event: QDragEnterEvent) -> None:
        if dropped_project_file(event) is not None:
            event.acceptProposedAction()
        else:
            event.ignore()

    def dropEvent(self, event: QDropEvent) -> None:
        path = dropped_project_file(event)
        if path is None:
            event.ignore()
            return
        event.acceptProposedAction()
        # Open after the drop returns: a save prompt must not run inside the drag.
        QTimer.singleShot(0, partial(self.open_path, path))

    def sizeHint(self) -> QSize:
        return QSize(1280, 800)

    # ---- Private API: building

    def _build_sheets(self) -> None:
        self.tabs = WorkbookTabs(self.document, self)
        self.welcome = WelcomeWidget(self.settings.recent_files, self)
        self.stack = QStackedWidget(self)
        self.stack.addWidget(self.tabs)
        self.stack.addWidget(self.welcome)
        self.setCentralWidget(self.stack)
        tabs = self.tabs  # the models, sheets and panels the window and its tests reach
        self.dh_model, self.poses_model = tabs.dh_model, tabs.poses_model
        self.chain_model = tabs.chain_model
        self.settings_model, self.family_model = tabs.settings_model, tabs.family_model
        self.dh_view, self.poses_view, self.settings_view = tabs.dh_view, tabs.poses_view, tabs.settings_view
        self.family_view = tabs.family_view
        self.results_panel, self.allocation_panel = tabs.results_panel, tabs.allocation_panel
        self.transfer_panel, self.workspace_panel = tabs.transfer_panel, tabs.workspace_panel
        self.delta_panel, self.monte_carlo_panel = tabs.delta_panel, tabs.monte_carlo_panel
        #: The tab name of each sheet model, by id (the tab text may carry an invalid count).
        self._sheet_names = {id(view.model()): name for name in tabs.tab_names()
                             if isinstance(view := tabs.tab(name), QTableView)}
        self._sheet_names[id(tabs.chain_model)] = "Robot"

    def _build_actions(self) -> None:
        """The actions, menus and toolbar of robotol.app.gui.actions' tables."""
        self._actions = build_actions(self, self.document.undo_stack)
        for name, act in self._actions.items():
            setattr(self, f"action_{name}", act)
        self._build_file_menus(build_menus(self.menuBar(), self._actions))
        self.toolbar = build_toolbar(self, self._actions, {"robot": self._add_robot_picker})

    def _add_robot_picker(self, toolbar: QToolBar) -> None:
        """The toolbar's "Robot:" label and combo box."""
        self._robot_label_action = toolbar.addWidget(QLabel(" Robot: ", toolbar))
        self.robot_combo = QComboBox(toolbar)
        self.robot_combo.setObjectName("robot_combo")
        self.robot_combo.setMinimumContentsLength(12)
        self.robot_combo.setToolTip("The robot the sheets show and the check, allocation and "
                                    "auto-fix use")
        self._robot_combo_action = toolbar.addWidget(self.robot_combo)

    def _connect(self) -> None:
        doc = self.document
        doc.sig_dirty_changed.connect(lambda dirty: self._update_title())
        doc.sig_path_changed.connect(lambda path: self._update_title())
        doc.sig_project_loaded.connect(self._on_project_loaded)
        doc.sig_project_changed.connect(self._on_project_changed)
        self.robot_combo.currentIndexChanged.connect(self._on_robot_combo)
        self.family_view.doubleClicked.connect(lambda index: self.select_robot(index.row()))
        self.welcome.sig_sample_requested.connect(self.open_path)
        self.welcome.sig_open_requested.connect(self.open_path)
        self.welcome.sig_new_requested.connect(self.new_project)
        self.welcome.sig_back_requested.connect(self.show_sheets)

        runner = self.runner
        runner.sig_job_started.connect(self._on_job_started)
        runner.sig_progress_changed.connect(self.progress_bar.setValue)
        runner.sig_busy_changed.connect(self._on_busy_changed)
        jobs = self.jobs
        # Results reach the panels straight from the job controller's signals (connected when a
        # panel is built).
        self.results_panel.connect_when_built((self.sig_results_cleared, "clear"))
        self.allocation_panel.connect_when_built(
            (jobs.sig_allocation_ready, "set_allocation"), (jobs.sig_autofix_ready, "set_autofix"),
            (self.sig_results_cleared, "clear"))
        self.transfer_panel.connect_when_built(
            (jobs.sig_transfer_ready, "set_transfer"), (self.sig_results_cleared, "clear"))
        self.delta_panel.connect_when_built(
            (jobs.sig_delta_design_ready, "set_design"), (self.sig_results_cleared, "clear"))
        self.workspace_panel.connect_when_built(
            (jobs.sig_workspace_ready, "set_workspace"), (jobs.sig_accuracy_map_ready, "set_accuracy_map"),
            (self.sig_workspace_samples_changed, "set_samples"),
            (self.sig_angle_unit_changed, "set_angle_unit"), (self.sig_results_cleared, "clear"))
        self.workspace_panel.call_when_built(self._on_workspace_panel_built)
        self.transfer_panel.call_when_built(
            lambda panel: panel.sig_apply_all_requested.connect(self.apply_transfer_to_all))
        for panel in (self.results_panel, self.allocation_panel, self.transfer_panel, self.workspace_panel,
                      self.delta_panel, self.monte_carlo_panel):
            panel.call_when_built(self._add_table_exports)
        self.tabs.sig_edit_rejected.connect(self._on_edit_rejected)
        self.monte_carlo.connect()
        self._connect_workbench()
        for panel in (self.results_panel, self.allocation_panel, self.transfer_panel):
            panel.connect_when_built((self.sig_angle_unit_changed, "set_angle_unit"))
            panel.call_when_built(lambda built: built.set_angle_unit(self.angle_unit))

    def _build_autosave(self) -> None:
        """The recovery copy of the open project, on the settings' interval and folder."""
        doc = self.document
        self.autosaver = Autosaver(self._autosave_snapshot, interval=self.settings.autosave_interval,
                                   folder=self.settings.recovery_folder or None,
                                   source=self._autosave_source(), parent=self,
                                   pending=self._pending_entries)
        self.autosaver.sig_autosave_failed.connect(lambda message: self.statusBar().showMessage(message,
                                                                                                10_000))
        doc.sig_project_loaded.connect(lambda project: self.autosaver.discard())
        doc.sig_path_changed.connect(lambda path: self.autosaver.set_source(self._autosave_source()))
        doc.sig_dirty_changed.connect(
            lambda dirty: None if dirty or self.invalid_cells() else self.autosaver.discard())
        self.autosaver.start()

    def _restore_geometry(self) -> None:
        geometry = self.settings.geometry
        if geometry is None or not self.restoreGeometry(geometry):
            size = self.sizeHint()
            screen = self.screen() or QGuiApplication.primaryScreen()
            if screen is not None:  # never larger than the screen at first start
                available = screen.availableGeometry().size()
                size = size.boundedTo(QSize(int(available.width() * 0.95),
                                            int(available.height() * 0.9)))
            self.resize(size)
        state = self.settings.window_state
        if state is not None:
            self.restoreState(state)

    # ---- Private API: slots

    def _on_project_loaded(self, project: Project) -> None:
        self.jobs.clear()
        self.sig_results_cleared.emit()
        self._fill_robot_combo(project)
        self.select_robot(0)
        self.tabs.show_robots(bool(project.studies), project.delta is not None)
        self._has_project = True
        self.stack.setCurrentWidget(self.tabs)  # a project was picked: the start page makes way
        self._update_actions()
        self._update_title()
        self.fit_columns()
        self.jobs.restore_results(self.document.stored_results)
        self.monte_carlo.restore(self.document.stored_results)

    def _update_actions(self) -> None:
        """Enable what the open project supports; the start page leaves only files and help."""
        on_sheets = not self.welcome_visible
        project = self.document.project
        has_serial, has_delta = bool(project.studies), project.delta is not None
        for act in (self.action_check, self.action_workspace, self.action_allocate, self.action_autofix,
                    self.action_transfer, self.action_monte_carlo):
            act.setEnabled(on_sheets and has_serial)
        self.action_delta.setEnabled(on_sheets and has_delta)
        self.action_apply.setEnabled(on_sheets and self.jobs.can_apply())
        for act in (self.action_save, self.action_save_as, self.action_copy,
                    self.action_paste, self.action_insert_rows, self.action_delete_rows,
                    self.action_export_excel, self.action_export_report):
            act.setEnabled(on_sheets)
        self.add_robots_menu.setEnabled(on_sheets)
        stack = self.document.undo_stack  # nothing to undo on the start page: the project is hidden
        self.action_undo.setEnabled(on_sheets and stack.canUndo())
        self.action_redo.setEnabled(on_sheets and stack.canRedo())
        self.robot_combo.setEnabled(on_sheets and has_serial)
        for act in (self._robot_label_action, self._robot_combo_action):
            act.setVisible(self._has_project)  # no robot to name before a project is picked
        self.update_conversion_actions()

    def _on_project_changed(self, project: Project) -> None:
        self._grow_timer.start()  # once the sheets show the new values (the timer dies with the window)
        if project.display.angle_unit != self.settings.angle_unit:  # an undo, or another project
            self._show_angle_unit(project.display.angle_unit)
        names = [s.robot.name for s in project.studies]
        if names != [self.robot_combo.itemText(i) for i in range(self.robot_combo.count())]:
            current = self.robot_index
            self._fill_robot_combo(project)
            self.select_robot(min(current, max(0, len(names) - 1)))
        self.update_conversion_actions()
        if project.studies:
            warnings = project.studies[min(self.robot_index, len(names) - 1)].robot.parallel_axis_warnings()
            if warnings:
                self.statusBar().showMessage("Warning: " + "; ".join(warnings), 15_000)

    def _grow_sheet_columns(self) -> None:
        """Widen the sheet columns whose new values do not fit (an edit, an Apply): never a cut value."""
        for name in ("Robot", "Poses", "Family"):
            view = self.tabs.tab(name)
            if isinstance(view, SheetView):
                view.grow_columns()

    def _fill_robot_combo(self, project: Project) -> None:
        self.robot_combo.blockSignals(True)
        self.robot_combo.clear()
        self.robot_combo.addItems([s.robot.name for s in project.studies])
        self.robot_combo.blockSignals(False)

    def _on_robot_combo(self, index: int) -> None:
        if index >= 0:
            self.select_robot(index)

    def _on_edit_rejected(self, message: str) -> None:
        self.statusBar().showMessage(message, 10_000)

    def _add_table_exports(self, panel: QWidget) -> None:
        """Give every table of a result panel the "Export table as CSV…" context action."""
        for view in panel.findChildren(QTableView):
            add_csv_export_action(view, self.export_table_csv)
            install_result_keys(view).sig_message.connect(self._on_edit_rejected)

    def _on_workspace_panel_built(self, panel: WorkspacePanel) -> None:
        """Give the Workspace tab the window's settings and take its requests."""
        panel.set_samples(self.workspace_samples)
        panel.set_angle_unit(self.angle_unit)
        panel.sig_samples_changed.connect(self.set_workspace_samples)
        panel.sig_map_requested.connect(self.run_accuracy_map)
        panel.sig_verify_requested.connect(self.action_workspace.trigger)

    def _on_job_started(self, kind: str, label: str) -> None:
        self.job_label.setText(label)
        self.progress_bar.setValue(0)

    def _on_busy_changed(self, busy: bool) -> None:
        self.progress_bar.setVisible(busy)
        self.cancel_button.setVisible(busy)
        self.action_cancel.setEnabled(busy)
        if not busy:
            self.job_label.setText("")

    def _autosave_snapshot(self) -> Project | None:
        """What the autosave writes: the project while it has unsaved changes or invalid entries."""
        return self.document.project if self.document.dirty or self.invalid_cells() else None

    def _autosave_source(self) -> str:
        return self.document.path or self.document.source

    # ---- Private API: helpers

    def _update_title(self) -> None:
        if not self._has_project:
            self.setWindowTitle("Welcome[*] — RoboTol")
            self.setWindowModified(False)
            return
        self.setWindowTitle(f"{self.document.display_name}[*] — RoboTol")
        self.setWindowModified(self.document.dirty)


def run_gui(path: str | None) -> int:
    """Open the main window on ``path`` (a project file, a workbook or ``sample:NAME``).

    Without a path the window shows the start page. Before the event loop runs,
    the recovery copies a crashed session left are offered (and restored into
    this window, or new ones).
    """
    app = QApplication.instance()
    if not isinstance(app, QApplication):
        app = QApplication(sys.argv[:1])
    configure_application(app)  # names, style and the GIL switch interval, for the whole process
    excel = bool(path) and str(path).lower().endswith((".xlsx", ".xlsm"))
    window = MainWindow(None if excel or not path else path)
    window.show()
    _recovered = window.recover_unsaved_work()  # held until the loop ends: extra windows stay open
    if excel:
        QTimer.singleShot(0, partial(window.import_excel, path))
    from robotol.app.gui.workers import GC_FREEZE_DELAY_MS, freeze_startup_objects

    QTimer.singleShot(GC_FREEZE_DELAY_MS, freeze_startup_objects)  # shorter full collections
    return int(app.exec())


if __name__ == "__main__":
    sys.exit(run_gui(sys.argv[1] if len(sys.argv) > 1 else None))
