"""What the main window's mixins may use of the window: its contract, declared once.

:class:`~robotol.app.gui.main_window.MainWindow` is assembled from mixins
(:class:`~robotol.app.gui.live_workbench.LiveWorkbenchMixin`,
:class:`~robotol.app.gui.project_files.ProjectFilesMixin`,
:class:`~robotol.app.gui.robot_conversion.RobotConversionMixin`) that use the
window's parts: its document, job controller, tabs, status bar, actions, and a
few of each other's methods. :class:`WindowHost`, the base of every mixin,
declares those parts with their types, so the type checker checks each mixin
against the window it is mixed into.

For the type checker ``WindowHost`` is a :class:`QMainWindow`; at run time it
is a plain class holding only annotations, so it adds no attribute and hides
none of QMainWindow's (the window's MRO puts the mixins, then ``WindowHost``,
before QMainWindow).

The ``action_<name>`` attributes are the actions
:func:`robotol.app.gui.actions.build_actions` makes from
:data:`~robotol.app.gui.actions.ACTIONS` (plus ``action_undo`` and
``action_redo``); ``tests/app/test_host.py`` keeps the two lists equal.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from PySide6.QtCore import SignalInstance
    from PySide6.QtGui import QAction
    from PySide6.QtWidgets import QComboBox, QLabel, QMainWindow

    from robotol.app.gui.autosave import Autosaver, RecoveryFile
    from robotol.app.gui.jobs import JobController
    from robotol.app.gui.lazy_panel import LazyPanel
    from robotol.app.gui.live_check import LiveChecker, LiveVerdictBanner
    from robotol.app.gui.models.base import CoreTableModel
    from robotol.app.gui.panels.allocation_panel import AllocationPanel
    from robotol.app.gui.panels.delta_results_panel import DeltaResultsPanel
    from robotol.app.gui.panels.results_panel import ResultsPanel
    from robotol.app.gui.panels.transfer_panel import TransferPanel
    from robotol.app.gui.panels.workspace_panel import WorkspacePanel
    from robotol.app.gui.project_document import ProjectDocument
    from robotol.app.gui.settings import AppSettings
    from robotol.app.gui.workbook import WorkbookTabs
    from robotol.core.serial.monte_carlo_study import MonteCarloSettings

    _HostBase = QMainWindow

    #: The result panels that can go out of date (a banner, Re-run, ``set_stale``).
    StaleResultPanel = AllocationPanel | TransferPanel | DeltaResultsPanel | WorkspacePanel
    #: Those of them with an Apply button (``sig_apply_requested``).
    AppliedResultPanel = AllocationPanel | TransferPanel | DeltaResultsPanel
else:
    _HostBase = object


class WindowHost(_HostBase):
    """The main window as its mixins see it (see the module docstring)."""

    # ---- Its parts (made in MainWindow.__init__ and its _build_* methods)

    settings: AppSettings
    document: ProjectDocument
    jobs: JobController
    live: LiveChecker
    autosaver: Autosaver
    tabs: WorkbookTabs
    robot_combo: QComboBox
    live_banner: LiveVerdictBanner
    invalid_label: QLabel
    results_panel: LazyPanel[ResultsPanel]
    allocation_panel: LazyPanel[AllocationPanel]
    transfer_panel: LazyPanel[TransferPanel]
    workspace_panel: LazyPanel[WorkspacePanel]
    delta_panel: LazyPanel[DeltaResultsPanel]
    #: False while the start page stands in for a project the user has not picked yet.
    _has_project: bool
    #: The tab name of each sheet model, by id.
    _sheet_names: dict[int, str]
    _invalid_total: int

    # ---- Its actions (robotol.app.gui.actions.ACTIONS, and the undo stack's two)

    action_new: QAction
    action_open: QAction
    action_import: QAction
    action_import_urdf: QAction
    action_save: QAction
    action_save_as: QAction
    action_export_excel: QAction
    action_export_report: QAction
    action_quit: QAction
    action_copy: QAction
    action_paste: QAction
    action_insert_rows: QAction
    action_delete_rows: QAction
    action_check: QAction
    action_allocate: QAction
    action_autofix: QAction
    action_autofix_options: QAction
    action_transfer: QAction
    action_delta: QAction
    action_workspace: QAction
    action_monte_carlo: QAction
    action_yield: QAction
    action_apply: QAction
    action_cancel: QAction
    action_degrees: QAction
    action_radians: QAction
    action_split: QAction
    action_dark: QAction
    action_welcome: QAction
    action_user_guide: QAction
    action_shortcuts: QAction
    action_about: QAction
    action_convert_dh: QAction
    action_convert_chain: QAction
    action_undo: QAction
    action_redo: QAction

    if TYPE_CHECKING:  # defined by MainWindow or another mixin (here they would hide those)

        @property
        def angle_unit(self) -> str: ...
        @property
        def robot_index(self) -> int: ...
        @property
        def welcome_visible(self) -> bool: ...
        def show_error(self, title: str, message: str) -> None: ...
        def show_tab(self, name: str) -> None: ...
        def sheet_models(self) -> list[CoreTableModel]: ...
        def run_check(self, levels: int | None = None) -> None: ...
        def run_monte_carlo(self, settings: MonteCarloSettings | None = None) -> None: ...
        def _update_actions(self) -> None: ...
        def cancel_job(self) -> None: ...
        @property
        def sig_check_result_ready(self) -> SignalInstance: ...
        # LiveWorkbenchMixin
        def refuse_invalid(self, what: str) -> bool: ...
        # ProjectFilesMixin
        def save(self) -> bool: ...
        def save_as(self, path: str | None = None) -> bool: ...
        def restore_recovery(self, recovery: RecoveryFile) -> bool: ...
