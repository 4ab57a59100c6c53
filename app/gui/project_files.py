"""Project files in the main window: New, Open, Import, Save, Add robots and crash recovery.

:class:`ProjectFilesMixin` gives the window these commands; each asks about
unsaved changes first (:meth:`~ProjectFilesMixin.maybe_save`) and reports a
file it cannot read or write in an error box, never losing the open project.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import replace
from functools import partial
from typing import TYPE_CHECKING

from PySide6.QtGui import QDragEnterEvent, QDropEvent
from PySide6.QtWidgets import QFileDialog, QMenu, QMessageBox, QTableView

from robotol.app.gui.autosave import (
    PendingEntry,
    RecoveryFile,
    offer_recovery,
    pending_from_list,
    scan_recovery_folder,
)
from robotol.app.gui.exports import EXCEL_FILTER
from robotol.app.gui.host import WindowHost
from robotol.app.gui.models.base import CoreTableModel
from robotol.core.io.project import ProjectFileError, load_project, sample_names
from robotol.core.io.stored_results import load_project_file
from robotol.core.model import Project

if TYPE_CHECKING:
    from typing import Self

    from robotol.app.gui.urdf_import import URDFImportChoice
    from robotol.core.io.stored_results import StoredResult
    from robotol.core.io.urdf import URDFLinks

DEFAULT_PROJECT = "sample:robot-a"
PROJECT_FILTER = "RoboTol projects (*.robotol.json *.json)"
#: What Save As adds to a name typed without an extension (the Open dialog lists only these).
PROJECT_SUFFIX = ".robotol.json"


def with_project_suffix(path: str) -> str:
    """``path`` ending in ``.json``, adding ``.robotol.json`` to a bare name ("robot-a-family")."""
    return path if path.lower().endswith(".json") else path + PROJECT_SUFFIX


class ProjectFilesMixin(WindowHost):
    """The file commands of :class:`~robotol.app.gui.main_window.MainWindow` (mixed in before QMainWindow)."""

    # ---- Public API: files

    def new_project(self) -> bool:
        """Start a new project from the default sample's robot (after a save prompt)."""
        if not self.maybe_save():
            return False
        template = load_project(DEFAULT_PROJECT)
        project = Project(name="untitled", studies=template.studies[:1], check=template.check,
                          allocation=template.allocation)
        self.document.set_project(project, None, source="untitled")
        self.statusBar().showMessage("New project", 3000)
        return True

    def open_path(self, spec: str) -> bool:
        """Open a project file, ``sample:NAME``, or import an ``.xlsx`` workbook."""
        if spec.lower().endswith((".xlsx", ".xlsm")):
            return self.import_excel(spec)
        try:  # read the file first: a file that cannot be opened leaves the open project alone
            loaded = load_project_file(spec)
        except (ProjectFileError, OSError, ValueError) as exc:
            self.show_error("Cannot open project", str(exc))
            return False
        if not self.maybe_save():
            return False
        self.document.open_loaded(loaded, spec)
        self.restore_invalid_cells(pending_from_list(list(loaded.invalid_cells)))
        if not spec.startswith("sample:"):
            self.settings.add_recent_file(spec)
        self.statusBar().showMessage(f"Opened {spec}", 3000)
        return True

    def restore_invalid_cells(self, entries: Sequence[PendingEntry]) -> int:
        """Put the texts a saved or recovered file kept for invalid cells back (pink); how many."""
        by_name = {name: view.model() for name in set(self._sheet_names.values())  # the sheet shown
                   if isinstance(view := self.tabs.tab(name), QTableView)}
        restored = 0
        for entry in entries:
            model = by_name.get(entry.sheet)
            if (isinstance(model, CoreTableModel) and getattr(model, "_study_index", 0) == entry.robot
                    and entry.row < model.rowCount() and entry.column < model.columnCount()):
                model.set_pending((entry.row, entry.column), (entry.text, entry.message))
                restored += 1
        return restored

    def open_dialog(self) -> bool:
        path, _ = QFileDialog.getOpenFileName(
            self, "Open project", self._dialog_folder(),
            f"Projects and workbooks (*.robotol.json *.json *.xlsx *.xlsm);;{PROJECT_FILTER};;{EXCEL_FILTER}")
        return self.open_path(path) if path else False

    def import_excel(self, path: str | None = None) -> bool:
        """Read a workbook (robotol.core.io.excel) into a new, unsaved project."""
        if path is None:
            path, _ = QFileDialog.getOpenFileName(self, "Import Excel workbook", self._dialog_folder(),
                                                  EXCEL_FILTER)
            if not path:
                return False
        # In the worker: a large or hostile workbook never freezes the window; the save prompt
        # comes once it has been read (open_imported_workbook), never for a file that cannot be.
        self.jobs.run_import(path)
        return True

    def import_urdf(self, path: str | None = None) -> bool:
        """File → Import URDF…: the chain between two links, as a new unsaved project.

        Asks for the file (unless given), then the base and tip links and the default
        tolerances (:meth:`ask_urdf_choice`), then about unsaved work; a file the parser
        refuses (bad XML, a mimic or floating joint, no chain) is reported naming the file.
        """
        from robotol.core.io.urdf import URDFError, import_urdf, urdf_links, urdf_project

        if path is None:
            from robotol.app.gui.urdf_import import URDF_FILTER

            path, _ = QFileDialog.getOpenFileName(self, "Import URDF", self._dialog_folder(), URDF_FILTER)
            if not path:
                return False
        try:
            links = urdf_links(path)
            choice = self.ask_urdf_choice(os.path.basename(path), links)
            if choice is None:
                return False
            imported = import_urdf(path, choice.base, choice.tip, choice.defaults)
            project = urdf_project(imported, os.path.basename(path))
        except URDFError as exc:
            self.show_error("Cannot import URDF", str(exc))
            return False
        except (OSError, ValueError) as exc:
            self.show_error("Cannot import URDF", f"{path}: {exc}")
            return False
        if not self.maybe_save():
            return False
        self.document.set_project(project, None, source=os.path.basename(path), dirty=True)
        self.statusBar().showMessage(
            f"Imported {imported.robot.dof} joints of {os.path.basename(path)} ({imported.base} to "
            f"{imported.tip}); save it as a project file", 8000)
        return True

    def ask_urdf_choice(self, file_name: str, links: URDFLinks) -> URDFImportChoice | None:
        """The import dialog (modal; tests replace this method): the choice, or None if cancelled."""
        from robotol.app.gui.urdf_import import URDFImportDialog

        dialog = URDFImportDialog(file_name, links, self.document.project.display.angle_unit, self)
        if dialog.exec() != URDFImportDialog.DialogCode.Accepted:
            return None
        return dialog.choice()

    def open_imported_workbook(self, path: str, project: Project) -> None:
        """The project a workbook import read (``JobController.sig_workbook_imported``), unsaved."""
        if not self.maybe_save():
            return
        self.document.set_project(project, None, source=os.path.basename(path), dirty=True)
        self.statusBar().showMessage(f"Imported {path}; save it as a project file", 5000)

    def save(self) -> bool:
        """Save to the project's file, or ask for one (Save As)."""
        if not self.document.path:
            return self.save_as()
        return self._save_to(self.document.path)

    def save_as(self, path: str | None = None) -> bool:
        """Save to ``path`` (or one the user picks); a name without ``.json`` gets ``.robotol.json``."""
        if path is None:
            suggested = os.path.join(self._dialog_folder(), _file_stem(self.document.project.name)
                                     + PROJECT_SUFFIX)
            path, _ = QFileDialog.getSaveFileName(self, "Save project as", suggested, PROJECT_FILTER)
            if not path:
                return False
        return self._save_to(with_project_suffix(path))

    def maybe_save(self) -> bool:
        """Ask about unsaved changes; False if the user cancels (or a save fails)."""
        if not self.document.dirty:
            return True
        answer = self.ask_save_changes()
        if answer == QMessageBox.StandardButton.Save:
            return self.save()
        if answer == QMessageBox.StandardButton.Discard:
            self.autosaver.discard()  # the user gave these changes up: nothing to recover
            return True
        return False

    def ask_save_changes(self) -> QMessageBox.StandardButton:
        """The save prompt (a modal box; tests replace this method)."""
        return QMessageBox.question(
            self, "Unsaved changes",
            f"Save the changes to {self.document.display_name} before closing it?",
            QMessageBox.StandardButton.Save | QMessageBox.StandardButton.Discard
            | QMessageBox.StandardButton.Cancel, QMessageBox.StandardButton.Save)

    def add_robots_from(self, spec: str) -> bool:
        """Append the serial robots of another project (or ``sample:NAME``) as family targets."""
        try:
            other = load_project(spec)
        except (ProjectFileError, OSError, ValueError) as exc:
            self.show_error("Cannot read robots", str(exc))
            return False
        if not other.studies:
            self.show_error("No robots to add", f"{spec} holds no serial robot.")
            return False
        project = self.document.project
        names = {s.robot.name for s in project.studies}
        added = []
        for study in other.studies:
            name, k = study.robot.name, 2
            while name in names:
                name, k = f"{study.robot.name}-{k}", k + 1
            names.add(name)
            added.append(study if name == study.robot.name else
                         study.with_robot(replace(study.robot, name=name)))
        self.document.apply(replace(project, studies=project.studies + tuple(added)),
                            f"Add {len(added)} robot(s) from {spec}")
        self.statusBar().showMessage(f"Added {', '.join(s.robot.name for s in added)} to the family", 5000)
        self.show_tab("Family")
        return True

    def add_robots_dialog(self) -> bool:
        path, _ = QFileDialog.getOpenFileName(self, "Add robots from project", self._dialog_folder(),
                                              PROJECT_FILTER)
        return self.add_robots_from(path) if path else False

    def ask_save_path(self, title: str, suffix: str, filters: str) -> tuple[str, str]:
        """A save dialog proposing the project's name + ``suffix``: ``(path or "", chosen filter)``."""
        suggested = os.path.join(self._dialog_folder(), _file_stem(self.document.project.name) + suffix)
        path, chosen = QFileDialog.getSaveFileName(self, title, suggested, filters)
        return path, chosen

    # ---- Public API: recovery

    def recover_unsaved_work(self) -> list[Self]:
        """Offer the recovery copies a crashed session left (:mod:`robotol.app.gui.autosave`) and open them.

        The first project restored replaces this window's (clean) one; each further
        one opens in a new window. Returns the windows that hold a restored project
        (keep a reference to them). Nothing is offered when the folder is empty.
        """
        scan = scan_recovery_folder(self.autosaver.folder, exclude=[self.autosaver.path])
        if scan.set_aside:
            self.statusBar().showMessage(scan.notice(), 15_000)
        chosen = offer_recovery(self, scan.files)
        windows: list[Self] = []
        target: Self | None = self
        for recovery in chosen:
            if target is None:
                # another window of this class: MainWindow(project, settings); WindowHost, a QMainWindow to
                # the type checker, does not declare that constructor (it would hide QMainWindow's)
                target = type(self)(None, self.settings)  # type: ignore[arg-type]
                target.show()
            if target.restore_recovery(recovery):
                windows.append(target)
                target = None
        if target is not None and target is not self:
            target.close()  # the last recovery copy could not be read
        return windows

    def restore_recovery(self, recovery: RecoveryFile) -> bool:
        """Open a recovery copy as an unsaved project; False (and the copy kept) if it cannot be read.

        The project comes back dirty: untitled, or with its own file when the copy
        recorded one that can still be written to, so Save (never this method)
        decides what is overwritten. The old copy is removed only once this
        session's autosave holds the project.
        """
        if not self.maybe_save():
            return False
        try:
            project = recovery.load()
        except (ProjectFileError, OSError, ValueError) as exc:
            self.show_error("Cannot recover the project", f"{recovery.path}: {exc}")
            return False
        path = _recovered_path(recovery.source)
        label = path or f"{project.name} (recovered)"
        self.document.set_project(project, path, source=label, dirty=True)
        if self.autosaver.save_now() is not None:
            recovery.path.unlink(missing_ok=True)
        self.statusBar().showMessage(f"Recovered {recovery.describe()}: save it to keep it", 10_000)
        return True

    # ---- Private API

    def _initial_project(self, project: str | Project | None) -> tuple[Project, str, str | None]:
        self._open_error = ""
        if isinstance(project, Project):
            return project, project.name, None
        spec = project or DEFAULT_PROJECT
        try:
            loaded = load_project(spec)
        except (ProjectFileError, OSError, ValueError) as exc:
            self._open_error = str(exc)
            return load_project(DEFAULT_PROJECT), DEFAULT_PROJECT, None
        path = None if spec.startswith("sample:") else os.path.abspath(spec)
        if path:
            self.settings.add_recent_file(path)
        return loaded, spec, path

    def _build_file_menus(self, submenus: dict[str, QMenu]) -> None:
        """File → Open recent, Open sample and Add robots from (the submenus of the menu table)."""
        self.recent_menu = submenus["recent"]
        self.recent_menu.aboutToShow.connect(self._fill_recent_menu)
        self._fill_recent_menu()
        self.samples_menu = submenus["samples"]
        for name in sample_names():
            act = self.samples_menu.addAction(name)
            act.setObjectName(f"sample_{name}")
            act.triggered.connect(partial(self._open_sample, name))
        self.add_robots_menu = submenus["add_robots"]
        for name in sample_names():
            act = self.add_robots_menu.addAction(f"sample:{name}")
            act.triggered.connect(partial(self._add_robots_sample, name))
        self.add_robots_menu.addSeparator()
        self.add_robots_menu.addAction("Project file…", self.add_robots_dialog)

    def _fill_recent_menu(self) -> None:
        self.recent_menu.clear()
        files = self.settings.recent_files
        for path in files:
            act = self.recent_menu.addAction(os.path.basename(path))
            act.setToolTip(path)
            act.setStatusTip(path)
            act.triggered.connect(partial(self._open_recent, path))
        if not files:
            self.recent_menu.addAction("(none)").setEnabled(False)
        else:
            self.recent_menu.addSeparator()
            self.recent_menu.addAction("Clear list", self.settings.clear_recent_files)

    def _add_robots_sample(self, name: str, checked: bool = False) -> None:
        self.add_robots_from(f"sample:{name}")

    def _open_sample(self, name: str, checked: bool = False) -> None:
        self.open_path(f"sample:{name}")

    def _open_recent(self, path: str, checked: bool = False) -> None:
        self.open_path(path)

    def _save_to(self, path: str) -> bool:
        try:
            saved = self.document.save(path)
        except (OSError, ValueError) as exc:
            self.show_error("Cannot save project", f"{path}: {exc}")
            return False
        self.settings.add_recent_file(saved)
        self.statusBar().showMessage(f"Saved {saved}", 3000)
        return True

    def _dialog_folder(self) -> str:
        path = self.document.path
        if path:
            return os.path.dirname(path)
        recent = self.settings.recent_files
        return os.path.dirname(recent[0]) if recent else os.getcwd()


def _file_stem(name: str) -> str:
    keep = "".join(ch if ch.isalnum() or ch in "-_" else "-" for ch in name.strip().lower())
    return "-".join(part for part in keep.split("-") if part) or "project"


def _recovered_path(source: str) -> str | None:
    """The project file a recovery copy may be saved back to: ``source`` if it is one, else None.

    A bundled sample, an imported workbook or a new project has none (the copy
    comes back untitled), nor has a file whose folder is gone.
    """
    if not source or source.startswith("sample:") or not os.path.isabs(source):
        return None
    if not source.lower().endswith(".json") or not os.path.isdir(os.path.dirname(source)):
        return None
    return source


def stored_results_of(path: str) -> tuple[StoredResult, ...]:
    """The results stored in the project file ``path`` (none if they cannot be read)."""
    from robotol.core.io.stored_results import load_project_and_results

    try:
        return load_project_and_results(path)[1]
    except (ProjectFileError, OSError, ValueError):
        return ()


def dropped_project_file(event: QDragEnterEvent | QDropEvent) -> str | None:
    """The project file or workbook a drag carries (the first local one), else None."""
    mime = event.mimeData()
    if not mime.hasUrls():
        return None
    for url in mime.urls():
        if url.isLocalFile():
            path = url.toLocalFile()
            if path.lower().endswith((".json", ".xlsx", ".xlsm")):
                return path
    return None
