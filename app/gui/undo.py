"""Undo/redo commands: every edit of the open project is one QUndoCommand.

A command swaps two immutable :class:`robotol.core.model.Project` values on the
document, so undo restores exactly the project that was there (no inverse
arithmetic). It also carries the per-cell *pending* text of invalid entries
(the red cells of the tables), so undoing an invalid entry clears its red text
and redoing it brings it back; the project itself is not touched by those.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from PySide6.QtGui import QUndoCommand

if TYPE_CHECKING:
    from robotol.core.model import Project

#: ``(typed text, why it is invalid)`` of a cell, or None for a valid cell.
Pending = tuple[str, str] | None


class ProjectHolder(Protocol):
    """What a command swaps projects on (the ProjectDocument, which imports this module)."""

    def replace_project(self, project: Project) -> None: ...


class PendingHolder(Protocol):
    """What a table model offers to keep invalid text per cell."""

    def set_pending(self, cell: tuple[int, int], pending: Pending) -> None: ...


@dataclass(frozen=True)
class CellChange:
    """The pending (invalid) state of one cell before and after a command."""

    model: PendingHolder
    cell: tuple[int, int]
    before: Pending
    after: Pending


class ProjectEditCommand(QUndoCommand):
    """Replace the document's project ``before`` by ``after`` (and back on undo).

    Parameters
    ----------
    document : ProjectHolder
        The open project's document (:class:`robotol.app.gui.project_document.ProjectDocument`).
    before, after : Project
        The project before and after the edit; equal for an edit that only
        records invalid text.
    text : str
        What the Edit menu shows ("Undo Edit d1").
    cells : sequence of CellChange
        Pending invalid text the edit sets or clears.
    """

    def __init__(self, document: ProjectHolder, before: Project, after: Project, text: str,
                 cells: tuple[CellChange, ...] = ()) -> None:
        super().__init__(text)
        self._document = document
        self._before = before
        self._after = after
        self._cells = tuple(cells)

    @property
    def changes_project(self) -> bool:
        return self._before is not self._after

    # ---- QUndoCommand

    def redo(self) -> None:
        if self.changes_project:
            self._document.replace_project(self._after)
        for change in self._cells:
            change.model.set_pending(change.cell, change.after)

    def undo(self) -> None:
        if self.changes_project:
            self._document.replace_project(self._before)
        for change in reversed(self._cells):
            change.model.set_pending(change.cell, change.before)
