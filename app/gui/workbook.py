"""The main window's workbook: the project's sheets and the result panels as tabs.

Each sheet is a :class:`~robotol.app.gui.table_view.SheetView` over a table model of
the open :class:`~robotol.app.gui.project_document.ProjectDocument` (D-H table,
survey poses, settings, family, delta geometry, features and poses); each
result tab a :class:`~robotol.app.gui.lazy_panel.LazyPanel`, built when first shown
or fed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, TypeVar

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QTabWidget, QWidget

from robotol.app.gui.lazy_panel import LazyPanel
from robotol.app.gui.models.chain_table import ChainTableModel
from robotol.app.gui.models.delta import DeltaFeaturesModel, DeltaGeometryModel, DeltaPosesModel
from robotol.app.gui.models.family import FamilyModel
from robotol.app.gui.models.poses import PosesModel
from robotol.app.gui.models.robot_table import DHTableModel
from robotol.app.gui.models.settings_model import SettingsModel
from robotol.app.gui.table_view import SheetView

if TYPE_CHECKING:
    from robotol.app.gui.models.base import CoreTableModel
    from robotol.app.gui.panels.allocation_panel import AllocationPanel
    from robotol.app.gui.panels.delta_results_panel import DeltaResultsPanel
    from robotol.app.gui.panels.monte_carlo_panel import MonteCarloPanel
    from robotol.app.gui.panels.results_panel import ResultsPanel
    from robotol.app.gui.panels.transfer_panel import TransferPanel
    from robotol.app.gui.panels.workspace_panel import WorkspacePanel
    from robotol.app.gui.project_document import ProjectDocument

_PANELS = "robotol.app.gui.panels."
#: Tabs shown only while the project has a serial robot, and only while it has a delta robot.
SERIAL_TABS = ("Robot", "Poses", "Family", "Results", "Workspace", "Allocation", "Transfer", "Monte Carlo")
DELTA_TABS = ("Delta geometry", "Delta features", "Delta poses", "Delta design")
_Panel = TypeVar("_Panel", bound=QWidget)


class WorkbookTabs(QTabWidget):
    """The sheets and result tabs, at the bottom like a spreadsheet's."""

    sig_edit_rejected = Signal(str)
    """A sheet refused an edit; the text says why."""

    def __init__(self, document: ProjectDocument, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setTabPosition(QTabWidget.TabPosition.South)
        self.setDocumentMode(True)
        self.setMovable(False)
        self._by_name: dict[str, QWidget] = {}

        self._document = document
        self.dh_model = DHTableModel(document, 0, self)
        #: The Robot tab's sheet for a robot in chain (URDF) form (the tab swaps models).
        self.chain_model = ChainTableModel(document, 0, self)
        self.poses_model = PosesModel(document, 0, self)
        self.settings_model = SettingsModel(document, 0, self)
        self.family_model = FamilyModel(document, self)
        self.dh_view = self._add_sheet("Robot", self.dh_model, "D-H table with tolerances")
        self.poses_view = self._add_sheet("Poses", self.poses_model, "Survey poses")
        self.settings_view = self._add_sheet("Settings", self.settings_model, "Requirement and settings")
        self.settings_view.horizontalHeader().setStretchLastSection(True)
        self.settings_view.column_minimums = {0: 180, 1: 260}
        self.family_view = self._add_sheet("Family", self.family_model, "Robots of the family")

        self.results_panel: LazyPanel[ResultsPanel] = self._add_panel(
            "Results", LazyPanel(_PANELS + "results_panel", "ResultsPanel", self))
        self.allocation_panel: LazyPanel[AllocationPanel] = self._add_panel(
            "Allocation", LazyPanel(_PANELS + "allocation_panel", "AllocationPanel", self))
        self.transfer_panel: LazyPanel[TransferPanel] = self._add_panel(
            "Transfer", LazyPanel(_PANELS + "transfer_panel", "TransferPanel", self))
        self.workspace_panel: LazyPanel[WorkspacePanel] = self._add_panel(
            "Workspace", LazyPanel(_PANELS + "workspace_panel", "WorkspacePanel", self))
        self.monte_carlo_panel: LazyPanel[MonteCarloPanel] = self._add_panel(
            "Monte Carlo", LazyPanel(_PANELS + "monte_carlo_panel", "MonteCarloPanel", self))

        self.delta_geometry_model = DeltaGeometryModel(document, self)
        self.delta_features_model = DeltaFeaturesModel(document, self)
        self.delta_poses_model = DeltaPosesModel(document, self)
        view = self._add_sheet("Delta geometry", self.delta_geometry_model,
                               "Delta robot geometry and design settings")
        view.horizontalHeader().setStretchLastSection(True)
        view.column_minimums = {0: 180, 1: 260}
        self._add_sheet("Delta features", self.delta_features_model,
                        "Toleranced GD&T features of the delta robot (parallel paper Table 2)")
        self._add_sheet("Delta poses", self.delta_poses_model, "Survey poses of the delta robot")
        self.delta_panel: LazyPanel[DeltaResultsPanel] = self._add_panel(
            "Delta design", LazyPanel(_PANELS + "delta_results_panel", "DeltaResultsPanel", self))
        self.currentChanged.connect(self._on_tab_changed)
        document.sig_project_changed.connect(lambda project: self._show_robot_form())

    # ---- Public API

    def sheet_models(self) -> list[CoreTableModel]:
        return [self.dh_model, self.chain_model, self.poses_model, self.settings_model, self.family_model,
                self.delta_geometry_model, self.delta_features_model, self.delta_poses_model]

    def result_panels(self) -> list[LazyPanel[QWidget]]:
        return [self.results_panel, self.allocation_panel, self.transfer_panel, self.delta_panel,
                self.workspace_panel, self.monte_carlo_panel]

    @property
    def robot_model(self) -> DHTableModel:
        """The Robot tab's sheet now: the D-H table, or the chain table for a chain robot."""
        return self.chain_model if self.dh_view.model() is self.chain_model else self.dh_model

    def select_robot(self, index: int) -> None:
        """Show robot ``index`` in the robot sheets (the Robot tab in its robot's form)."""
        for model in (self.dh_model, self.chain_model, self.poses_model, self.settings_model):
            model.set_study_index(index)
        self._show_robot_form()

    def tab(self, name: str) -> QWidget:
        """The tab called ``name`` ("Robot", "Poses", "Settings", "Family", "Results", …)."""
        return self._by_name[name]

    def show_tab(self, name: str) -> None:
        self.setCurrentWidget(self._by_name[name])

    def tab_names(self) -> list[str]:
        return [self.tabText(i) for i in range(self.count())]

    def show_robots(self, has_serial: bool, has_delta: bool) -> None:
        """Show the tabs of the robots a project has, and its first sheet."""
        for names, visible in ((SERIAL_TABS, has_serial), (DELTA_TABS, has_delta)):
            for name in names:
                self.setTabVisible(self.indexOf(self._by_name[name]), visible)
        self.show_tab("Robot" if has_serial else "Delta geometry")

    def fit_columns(self) -> None:
        """Size every sheet's columns to their contents, within sensible limits."""
        for widget in self._by_name.values():
            if isinstance(widget, SheetView):
                widget.fit_columns()

    # ---- Private API

    def _show_robot_form(self) -> None:
        """The Robot tab shows the chain table for a robot in chain form, else the D-H table."""
        studies = self._document.project.studies
        index = self.dh_model.study_index
        chain = bool(studies) and ChainTableModel.shows(studies[min(index, len(studies) - 1)].robot)
        model = self.chain_model if chain else self.dh_model
        if self.dh_view.model() is not model:
            self.dh_view.setModel(model)
            self.setTabToolTip(self.indexOf(self.dh_view), "Chain (URDF) table with tolerances" if chain
                               else "D-H table with tolerances")
            self.dh_view.fit_columns()

    def _add_sheet(self, name: str, model: CoreTableModel, tip: str) -> SheetView:
        view = SheetView(self)
        view.setObjectName(f"sheet_{name}")
        view.setModel(model)
        model.sig_edit_rejected.connect(self.sig_edit_rejected)
        view.sig_message.connect(self.sig_edit_rejected)
        index = self.addTab(view, name)
        self.setTabToolTip(index, tip)
        self._by_name[name] = view
        return view

    def _add_panel(self, name: str, panel: LazyPanel[_Panel]) -> LazyPanel[_Panel]:
        """``panel`` (its module and class named, built when first shown) as the result tab ``name``."""
        panel.setObjectName(f"panel_{name}")
        self.addTab(panel, name)
        self._by_name[name] = panel
        return panel

    def _on_tab_changed(self, index: int) -> None:
        widget = self.widget(index)
        if isinstance(widget, LazyPanel):
            widget.build()
