"""The window's exports: File → Export to Excel / design report, and "Export table as CSV…".

:class:`Exports` writes, each in the window's worker (a job of
:class:`~robotol.app.gui.jobs.JobController`):

* the project with the results the window holds for it to an ``.xlsx``
  workbook (robotol.core.io.excel), running the exact check first where none
  is held for a robot as it now stands;
* the HTML / PDF design report (robotol.app.report);
* a result table to CSV: robotol.core.io.csv_export where it knows the table
  (the Results tab's summary and combinations), else the table's own rows.

:func:`add_csv_export_action` gives a table its context-menu action.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING, Any, Protocol

from PySide6.QtCore import QAbstractItemModel, Qt
from PySide6.QtGui import QAction
from PySide6.QtWidgets import QAbstractItemView

from robotol.app.gui.panels import VALUE_ROLE

if TYPE_CHECKING:
    from PySide6.QtWidgets import QStatusBar

    from robotol.app.gui.jobs import JobController
    from robotol.app.gui.lazy_panel import LazyPanel
    from robotol.app.gui.panels.results_panel import ResultsPanel
    from robotol.app.gui.project_document import ProjectDocument

EXCEL_FILTER = "Excel workbooks (*.xlsx)"
REPORT_FILTERS = {"HTML report (*.html)": ".html", "PDF report (*.pdf)": ".pdf"}
CSV_FILTER = "CSV files (*.csv)"
#: Text of the context-menu action :func:`add_csv_export_action` gives a table.
CSV_ACTION_TEXT = "Export table as CSV…"


class ExportHost(Protocol):
    """What the exports need of the window."""

    @property
    def document(self) -> ProjectDocument: ...
    @property
    def results_panel(self) -> LazyPanel[ResultsPanel]: ...
    def statusBar(self) -> QStatusBar: ...  # noqa: N802 - Qt's name
    def ask_save_path(self, title: str, suffix: str, filters: str) -> tuple[str, str]: ...


class Exports:
    """The window's export actions (see the module docstring)."""

    def __init__(self, host: ExportHost, jobs: JobController) -> None:
        self._host = host
        self._jobs = jobs

    # ---- Public API

    def export_excel(self, path: str | None = None) -> bool:
        """Write the project and the results held for it to an ``.xlsx`` workbook, in the worker.

        The workbook (robotol.core.io.excel.export_workbook) gets the last allocation,
        auto-fix, transfer and delta design of this project, and an exact check
        of every robot with survey poses: the one the window holds when it was
        run on the robot as it now stands at the project's levels, else a check
        run in the job first (as ``robotol export`` does), so the Results and
        Combinations sheets are filled. Returns False if no job was started.
        """
        if path is None:
            path = self._host.ask_save_path("Export to Excel", ".xlsx", EXCEL_FILTER)[0]
            if not path:
                return False
        path = with_suffix(path, (".xlsx",), ".xlsx")
        from robotol.core.io.check_and_export import check_and_export

        project = self._host.document.project
        held_results = self._jobs.results
        levels = project.check.levels
        studies = [s for s in project.studies if s.poses]
        held = held_results.checks_of(studies, levels)
        missing = [s for s in studies if s.robot.name not in held]
        results: dict[str, Any] = {"allocation": held_results.allocation, "autofix": held_results.autofix,
                                   "transfer": held_results.transfer, "delta_design": held_results.delta}
        # The workspace search and its map go in only while their robot is still as searched.
        searched = held_results.workspace
        if searched is not None and searched[0] in project.studies:
            results["workspace"] = searched[1]
            results["accuracy_map"] = held_results.accuracy_map
        source = self._host.document.path

        def job(progress: Callable[[int, int], bool]) -> tuple[str, str]:
            written = check_and_export(project, path, levels=levels, held_checks=held,
                                       inputs=[source] if source else (), progress=progress, **results)
            return path, f"{len(written.checks)} robot(s) checked at {levels} levels"

        first = f", checking {len(missing)} robot(s) first" if missing else ""
        self._jobs.start("export_excel", f"Exporting {os.path.basename(path)}{first}", job)
        return True

    def export_report(self, path: str | None = None) -> bool:
        """Write the design report (robotol.app.report: ``.html`` or ``.pdf``) of the project, in the worker.

        The report runs its own exact checks of the project as it stands (and the
        delta robot's σ check); nothing is allocated or changed. Returns False if
        no job was started.
        """
        default = ".html"
        if path is None:
            path, chosen = self._host.ask_save_path("Export design report", ".html",
                                                    ";;".join(REPORT_FILTERS))
            if not path:
                return False
            default = REPORT_FILTERS.get(chosen, default)
        path = with_suffix(path, (".html", ".htm", ".pdf"), default)
        from robotol.app.report import ReportOptions, build_report, write_report
        from robotol.core.progress import report, wrap_progress

        document = self._host.document
        project = document.project
        options = ReportOptions(source=document.path or document.source)

        def job(progress: Callable[[int, int], bool]) -> tuple[str, str]:
            built = build_report(project, options, progress=wrap_progress(progress, 0.0, 0.6))
            report(progress, 600, 1000)  # the last cancel point: rendering runs to its end
            pages = write_report(built, path)
            return path, f"{pages} page(s)"

        self._jobs.start("export_report", f"Writing the report {os.path.basename(path)}", job)
        return True

    def export_table_csv(self, view: QAbstractItemView, path: str | None = None) -> bool:
        """Write the table ``view`` shows to a CSV file, in the worker.

        The Results tab's per-pose summary and combinations (every combination of
        the pose shown, in combination order; only the outside ones while the
        table is filtered to them) are written by robotol.core.io.csv_export from the
        check the tab shows; any other table as its model's rows (raw values
        where the cells keep them, else the text). Returns False if no job was
        started.
        """
        core_table = self._core_csv_table(view)
        model = view.model()
        if core_table is None and (model is None or model.columnCount() == 0):
            self._host.statusBar().showMessage("The table is empty: nothing to export", 5000)
            return False
        name = core_table[0] if core_table is not None else (view.objectName() or "table")
        if path is None:
            path = self._host.ask_save_path("Export table as CSV", f"-{name}.csv", CSV_FILTER)[0]
            if not path:
                return False
        path = with_suffix(path, (".csv",), ".csv")
        if core_table is not None:
            write = core_table[1]
        else:
            from robotol.core.io.csv_export import write_csv

            headers, rows = table_snapshot(model)  # a result table of tens of rows: read here

            def write(target: str, progress: Callable[[int, int], bool]) -> int:
                return write_csv(headers, rows, target)

        def job(progress: Callable[[int, int], bool]) -> tuple[str, str]:
            return path, f"{write(path, progress):,} rows"

        self._jobs.start("export_csv", f"Writing {os.path.basename(path)}", job)
        return True

    # ---- Private API

    def _core_csv_table(self, view: QAbstractItemView) -> tuple[str, Callable[..., int]] | None:
        """``(name, write(path, progress) -> rows)`` of a table robotol.core.io.csv_export writes, else None.

        These are the Results tab's tables, written from the check the tab shows
        (a project of the checked robot as it was checked).
        """
        panel, last = self._host.results_panel.panel, self._jobs.results.check
        if panel is None or last is None or view not in (getattr(panel, "summary", None),
                                                         getattr(panel, "table", None)):
            return None
        from robotol.core.io.csv_export import csv_table, export_csv, write_csv

        study, check = last
        project = replace(self._host.document.project, studies=(study,))
        if view is panel.summary:
            return "results", lambda path, progress: export_csv(project, path, "results", check=check,
                                                                progress=progress)
        pose = panel.current_pose
        if pose < 0:
            return None
        outside_only = panel.model.outside_only
        combinations, levels = pose + 1, check.levels

        def write(path: str, progress: Callable[[int, int], bool]) -> int:
            if not outside_only:
                return export_csv(project, path, "combinations", progress=progress, check=check,
                                  combinations=combinations, combination_levels=levels)
            table = csv_table(project, "combinations", progress=progress, check=check,
                              combinations=combinations, combination_levels=levels)
            outside = (row for row in table.rows if row[-1] is True)
            return write_csv(table.headers, outside, path)

        return f"combinations-pose{pose + 1}{'-outside' if outside_only else ''}", write


def add_csv_export_action(view: QAbstractItemView, export: Callable[[QAbstractItemView], object]) -> QAction:
    """Give ``view`` the context-menu action "Export table as CSV…", which calls ``export(view)``.

    Works for any item view (a ``QTableWidget`` too); the view's context menu
    becomes its actions.
    """
    act = QAction(CSV_ACTION_TEXT, view)
    act.setObjectName("export_table_csv")
    act.setStatusTip("Write this table to a CSV file")
    act.triggered.connect(lambda checked=False: export(view))
    view.addAction(act)
    view.setContextMenuPolicy(Qt.ContextMenuPolicy.ActionsContextMenu)
    return act


def table_snapshot(model: QAbstractItemModel) -> tuple[list[str], list[list[object]]]:
    """Headers and rows of a Qt table model: each cell's raw value where it keeps one, else its text.

    A cell's value is its ``VALUE_ROLE`` (the panels' numeric cells), else its
    ``EditRole`` (a model's full-precision float), else its display text.
    """
    horizontal, display = Qt.Orientation.Horizontal, Qt.ItemDataRole.DisplayRole
    headers = [str(model.headerData(c, horizontal, display) or "") for c in range(model.columnCount())]
    rows = []
    for r in range(model.rowCount()):
        row = []
        for c in range(len(headers)):
            index = model.index(r, c)
            value = model.data(index, VALUE_ROLE)
            if value is None:
                value = model.data(index, Qt.ItemDataRole.EditRole)
            row.append(model.data(index, display) if value is None else value)
        rows.append(row)
    return headers, rows


def with_suffix(path: str, suffixes: tuple[str, ...], default: str) -> str:
    """``path``, with ``default`` appended unless it ends in one of ``suffixes`` (any case)."""
    return path if path.lower().endswith(suffixes) else path + default
