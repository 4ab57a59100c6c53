"""The open project: the current immutable core Project, its file, dirty flag and undo stack."""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from PySide6.QtCore import QObject, Signal
from PySide6.QtGui import QUndoStack

from robotol.app.gui.undo import CellChange, ProjectEditCommand
from robotol.core.io.stored_results import (
    ProjectFile,
    StoredResult,
    load_project_file,
    save_project_with_results,
)
from robotol.core.model import Project


class ProjectDocument(QObject):
    """Holds the project every sheet of the window shows and edits.

    Edits go through :meth:`apply`, which pushes an undoable command; the
    project is replaced, never mutated. ``dirty`` compares the project with the
    one last loaded or saved, so undoing back to it clears the marker.
    """

    sig_project_changed = Signal(object)
    """The current Project was replaced (edit, undo, redo, open)."""
    sig_project_loaded = Signal(object)
    """A different project was opened or created: views reset, undo history cleared."""
    sig_dirty_changed = Signal(bool)
    """The unsaved-changes marker changed."""
    sig_path_changed = Signal(str)
    """The file the project is saved to changed ("" for none)."""

    def __init__(self, project: Project, path: str | None = None, parent: QObject | None = None,
                 *, source: str = "") -> None:
        super().__init__(parent)
        self.undo_stack = QUndoStack(self)
        self._project = project
        self._saved = project
        self._path = path
        self._source = source or (path or "")
        self._dirty = False
        #: The results the file held when it was opened (robotol.core.io.stored_results).
        self.stored_results: tuple[StoredResult, ...] = ()
        #: ``results_to_store() -> results``: what Save writes beside the project.
        self.results_to_store: Callable[[], Sequence[StoredResult]] = tuple
        #: ``invalid_to_store() -> entries``: the invalid cells' texts Save writes beside the project
        #: (the file's ``"invalid_cells"``, see :class:`~robotol.core.io.stored_results.ProjectFile`).
        self.invalid_to_store: Callable[[], Sequence[Mapping[str, Any]]] = tuple

    # ---- Public API

    @property
    def project(self) -> Project:
        return self._project

    @property
    def path(self) -> str | None:
        """The file Save writes to; None for a new project or a bundled sample."""
        return self._path

    @property
    def source(self) -> str:
        """Where the project came from (a path or ``sample:NAME``), for the title bar."""
        return self._source

    @property
    def dirty(self) -> bool:
        return self._dirty

    @property
    def display_name(self) -> str:
        if self._path:
            return os.path.basename(self._path)
        return self._source or self._project.name

    def open(self, spec: str) -> None:
        """Load a project file or ``sample:NAME`` (raises ProjectFileError with the reason)."""
        self.open_loaded(load_project_file(spec), spec)

    def open_loaded(self, loaded: ProjectFile, spec: str) -> None:
        """Make the project file ``spec`` already read (:func:`load_project_file`) the open project."""
        path = None if spec.startswith("sample:") else os.path.abspath(spec)
        self.set_project(loaded.project, path, source=spec, results=loaded.results)

    def set_project(self, project: Project, path: str | None, *, source: str = "",
                    dirty: bool = False, results: Sequence[StoredResult] = ()) -> None:
        """Make ``project`` the open project (history cleared); ``dirty`` for an unsaved import.

        ``results`` are the stored results that came with it (see :attr:`stored_results`).
        """
        self.undo_stack.clear()
        self.stored_results = tuple(results)
        self._project = project
        self._saved = project if not dirty else None  # type: ignore[assignment]
        self._path = path
        self._source = source or (path or "")
        self.sig_project_loaded.emit(project)
        self.sig_project_changed.emit(project)
        self.sig_path_changed.emit(path or "")
        self._update_dirty()

    def save(self, path: str | None = None) -> str:
        """Write the project (atomically) to ``path`` or its own file; returns the path."""
        target = path or self._path
        if not target:
            raise ValueError("the project has no file yet: choose one with Save As")
        save_project_with_results(self._project, self.results_to_store(), target, self.invalid_to_store())
        self._path = os.path.abspath(target)
        self._source = self._path
        self._saved = self._project
        self.undo_stack.setClean()
        self.sig_path_changed.emit(self._path)
        self._update_dirty()
        return self._path

    def apply(self, project: Project, text: str, cells: Sequence[CellChange] = ()) -> None:
        """Replace the project by ``project`` as one undoable edit."""
        if project is self._project and not cells:
            return
        self.undo_stack.push(ProjectEditCommand(self, self._project, project, text, tuple(cells)))

    def replace_project(self, project: Project) -> None:
        """Swap the project without history (used by the undo commands)."""
        self._project = project
        self.sig_project_changed.emit(project)
        self._update_dirty()

    # ---- Private API

    def _update_dirty(self) -> None:
        dirty = self._saved is None or self._project != self._saved
        if dirty != self._dirty:
            self._dirty = dirty
            self.sig_dirty_changed.emit(dirty)
