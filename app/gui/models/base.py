"""The spreadsheet behaviour every sheet shares, over an immutable core object.

A :class:`CoreTableModel` is a thin adapter: it reads the current core value
from the :class:`~robotol.app.gui.project_document.ProjectDocument`, and ``setData`` builds
a *new* validated project from the typed text. If the core model refuses it
(``ValueError``), the project is untouched, ``setData`` returns False, the
message goes out through :attr:`CoreTableModel.sig_edit_rejected`, and the
typed text stays in the cell, red, with the reason as its tooltip (kept per
cell in the model, never in the core object) until it is corrected or undone.

Numbers: ``EditRole`` is the raw float in the shown unit (full precision,
degrees or radians by preference), ``DisplayRole`` is formatted text. Typed
and pasted numbers accept a decimal comma (``0,15``). Units are in the
headers. No numerics here beyond unit conversion.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from PySide6.QtCore import QAbstractTableModel, QModelIndex, QObject, QPersistentModelIndex, Qt, Signal
from PySide6.QtGui import QBrush, QColor

from robotol.app.gui.project_document import ProjectDocument
from robotol.app.gui.undo import CellChange, Pending
from robotol.core.model import Project

Index = QModelIndex | QPersistentModelIndex
#: A sheet as shown: its row titles and, per cell, (core value, kind, editable).
ShownCells = tuple[tuple[str, ...], tuple[tuple[tuple[object, str, bool], ...], ...]]
ROLE = Qt.ItemDataRole

#: Cell kinds: how a cell's text is parsed and shown.
LENGTH, ANGLE, NUMBER, INTEGER, TEXT, CHOICE = "length", "angle", "number", "integer", "text", "choice"

INVALID_FOREGROUND = QColor(190, 0, 0)
INVALID_BACKGROUND = QColor(255, 215, 215)

DEGREE = "°"


# ---- Text helpers (no Qt state)


def is_blank(value: object) -> bool:
    """True for an entry that means "none" in an optional number cell: empty text or ``none``."""
    return value is None or (isinstance(value, str) and value.strip().lower() in ("", "none"))


def parse_number(text: str) -> float:
    """Parse a typed or pasted number; a decimal comma is accepted.

    ``"0,15"`` and ``"0.15"`` are 0.15; ``"1.234,5"`` is 1234.5 and
    ``"1,234.5"`` is 1234.5 (the last separator is the decimal one); the
    Unicode minus and spaces are tolerated.

    Raises
    ------
    ValueError
        Not a finite number; the message quotes the text.
    """
    s = str(text).strip().replace("\u2212", "-").replace("\u00a0", "").replace(" ", "")
    if s.startswith("+"):
        s = s[1:]
    if "," in s:
        if "." in s:
            if s.rfind(",") > s.rfind("."):
                s = s.replace(".", "").replace(",", ".")
            else:
                s = s.replace(",", "")
        elif s.count(",") == 1:
            s = s.replace(",", ".")
    try:
        value = float(s)
    except ValueError:
        raise ValueError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise ValueError(f"{text!r} is not a finite number")
    return value


def format_number(value: float, digits: int = 6) -> str:
    """Display text of a number: ``digits`` significant digits, no trailing zeros."""
    if value == 0:
        return "0"
    return f"{value:.{digits}g}"


def full_text(value: object) -> str:
    """Text that round-trips ``value`` exactly (copy to the clipboard)."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if value.is_integer() and abs(value) < 1e15:
            return str(int(value))
        return repr(value)
    return "" if value is None else str(value)


def to_tsv(rows: list[list[str]]) -> str:
    """Tab-separated text as Excel and LibreOffice put on the clipboard (CRLF rows).

    A cell holding a tab, a newline or a quote is quoted, with quotes doubled.
    """

    def cell(text: str) -> str:
        if any(ch in text for ch in '\t\n\r"'):
            return '"' + text.replace('"', '""') + '"'
        return text

    return "".join("\t".join(cell(t) for t in row) + "\r\n" for row in rows)


def from_tsv(text: str) -> list[list[str]]:
    """Parse clipboard text from a spreadsheet into rows of cells (inverse of :func:`to_tsv`).

    Handles CRLF, LF and CR rows, a final newline or none, and quoted cells
    with embedded tabs, newlines and doubled quotes.
    """
    rows: list[list[str]] = []
    row: list[str] = []
    cell: list[str] = []
    i, n = 0, len(text)
    quoted_cell_start = True
    while i < n:
        ch = text[i]
        if ch == '"' and quoted_cell_start:
            # A quoted cell: read to the closing quote.
            i += 1
            while i < n:
                if text[i] == '"':
                    if i + 1 < n and text[i + 1] == '"':
                        cell.append('"')
                        i += 2
                        continue
                    i += 1
                    break
                cell.append(text[i])
                i += 1
            quoted_cell_start = False
            continue
        quoted_cell_start = False
        if ch == "\t":
            row.append("".join(cell))
            cell = []
            quoted_cell_start = True
        elif ch in "\r\n":
            if ch == "\r" and i + 1 < n and text[i + 1] == "\n":
                i += 1
            row.append("".join(cell))
            rows.append(row)
            row, cell = [], []
            quoted_cell_start = True
        else:
            cell.append(ch)
        i += 1
    if cell or row:
        row.append("".join(cell))
        rows.append(row)
    return rows


# ---- Columns


@dataclass(frozen=True)
class Column:
    """One column of a sheet.

    ``kind`` is how the cell parses (see the module constants); ``unit`` the
    unit of a length column; ``choices`` the allowed texts of a choice cell.
    """

    key: str
    title: str
    kind: str = NUMBER
    editable: bool = True
    unit: str = ""
    choices: tuple[str, ...] = ()
    tip: str = ""


# ---- The shared model


@dataclass(frozen=True)
class InvalidCell:
    """A cell holding typed text the project refused: where it is, the text and why."""

    model: CoreTableModel
    """The :class:`CoreTableModel` of the cell."""
    row: int
    column: int
    text: str
    message: str
    """``"Robot, row 2, d: 'abc' is not a number"``: the cell's name and the reason."""


class CoreTableModel(QAbstractTableModel):
    """A sheet over part of the open project (see the module docstring).

    Subclasses implement the ``_`` hooks of the "Subclass API" section: they
    read from and build :class:`~robotol.core.model.Project` values and hold no state
    of their own beyond what they show.
    """

    sig_edit_rejected = Signal(str)
    """An edit or paste was refused; the message names the cell and the reason."""
    sig_invalid_changed = Signal()
    """A cell's invalid entry was set or cleared (see :meth:`invalid_cells`)."""

    #: Whether rows can be inserted and removed (and a paste may append rows).
    resizable = False

    #: Answers of :attr:`ask_grow`: add the rows, paste what fits, or paste nothing.
    GROW_ADD, GROW_CLIP, GROW_CANCEL = "add", "clip", "cancel"

    def __init__(self, document: ProjectDocument, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self._document = document
        self._angle_unit = "deg"
        self._pending: dict[tuple[int, int], tuple[str, str]] = {}
        self._in_structural_change = False
        self._shape = (0, 0)
        self._obj: Any = None
        #: ``ask_grow(sheet name, rows to add) -> GROW_ADD | GROW_CLIP | GROW_CANCEL``: asked
        #: before a paste runs past the last row (the window asks the user; None adds them).
        self.ask_grow: Callable[[str, int], str] | None = None
        self._load(document.project)
        self._shape = (self._row_count(), len(self._columns()))
        #: What the cells showed at the last refresh (None: unknown, e.g. after rows moved).
        self._shown: ShownCells | None = self._shown_cells(self._shape)
        document.sig_project_changed.connect(self._on_project_changed)
        document.sig_project_loaded.connect(self._on_project_loaded)

    # ---- Public API

    @property
    def document(self) -> ProjectDocument:
        return self._document

    @property
    def angle_unit(self) -> str:
        return self._angle_unit

    def set_angle_unit(self, unit: str) -> None:
        """Show and read angles in ``"deg"`` or ``"rad"``."""
        if unit not in ("deg", "rad"):
            raise ValueError(f"angle unit must be 'deg' or 'rad', got {unit!r}")
        if unit != self._angle_unit:
            self._angle_unit = unit
            self._refresh(force_reset=True)

    def pending(self, row: int, column: int) -> tuple[str, str] | None:
        """``(typed text, reason)`` of an invalid cell, or None."""
        return self._pending.get((row, column))

    def pending_cells(self) -> dict[tuple[int, int], tuple[str, str]]:
        return dict(self._pending)

    def invalid_cells(self) -> list[InvalidCell]:
        """The cells holding refused text, row by row."""
        return [InvalidCell(self, row, column, text, reason)
                for (row, column), (text, reason) in sorted(self._pending.items())]

    def set_pending(self, cell: tuple[int, int], pending: Pending) -> None:
        """Set or clear the invalid text of a cell (used by the undo commands)."""
        if pending is None:
            self._pending.pop(cell, None)
        else:
            self._pending[cell] = pending
        self.sig_invalid_changed.emit()
        row, column = cell
        if 0 <= row < self.rowCount() and 0 <= column < self.columnCount():
            index = self.index(row, column)
            self.dataChanged.emit(index, index, [ROLE.DisplayRole, ROLE.EditRole,
                                                 ROLE.ForegroundRole, ROLE.ToolTipRole])

    def cell_name(self, row: int, column: int) -> str:
        """How messages name a cell: sheet, row and column."""
        return f"{self.sheet_name}, {self._row_title(row)}, {self._columns()[column].title}"

    @property
    def sheet_name(self) -> str:
        return type(self).__name__

    def column_spec(self, column: int) -> Column:
        return self._columns()[column]

    def cell_kind(self, row: int, column: int) -> str:
        """How the cell parses: LENGTH, ANGLE, NUMBER, INTEGER, TEXT or CHOICE."""
        return self._cell_kind(row, column)

    def cell_choices(self, row: int, column: int) -> tuple[str, ...]:
        """The allowed texts of a CHOICE cell (for the delegate's combo box)."""
        return self._cell_choices(row, column)

    def is_angle_cell(self, row: int, column: int) -> bool:
        return self._cell_kind(row, column) == ANGLE

    def paste_block(self, top: int, left: int, rows: list[list[str]]) -> int:
        """Paste a block of texts with its top-left cell at ``(top, left)`` as one undoable edit.

        Valid cells are applied; invalid ones keep their text in red with the
        reason. Cells beyond the last column are dropped; a resizable sheet
        grows to take extra rows if :attr:`ask_grow` says so (else the paste is
        clipped to the last row, or cancelled). Returns the number of refused cells.
        """
        if not rows:
            return 0
        project = self._document.project
        needed = top + len(rows) - self._row_count_of(project)
        if needed > 0:
            answer = self.GROW_CLIP if not self.resizable else (
                self.GROW_ADD if self.ask_grow is None else self.ask_grow(self.sheet_name, needed))
            if answer == self.GROW_CANCEL:
                return 0
            if answer != self.GROW_ADD:
                rows = rows[: len(rows) - needed]
                if not rows:
                    return 0
            else:
                try:
                    project = self._insert_rows(project, self._row_count_of(project), needed)
                except ValueError as exc:
                    self._reject(f"{self.sheet_name}: cannot add rows for the paste: {exc}")
                    return len(rows)
        changes: list[CellChange] = []
        refused: list[str] = []
        n_columns = len(self._columns())
        for dr, texts in enumerate(rows):
            for dc, text in enumerate(texts):
                row, column = top + dr, left + dc
                if column >= n_columns or not self._columns()[column].editable:
                    continue
                before = self._pending.get((row, column))
                try:
                    project = self._apply_text(project, row, column, text)
                except ValueError as exc:
                    message = f"{self.cell_name(row, column)}: {exc}"
                    refused.append(message)
                    changes.append(CellChange(self, (row, column), before, (str(text), message)))
                else:
                    if before is not None:
                        changes.append(CellChange(self, (row, column), before, None))
        n_cells = sum(len(r) for r in rows)
        self._document.apply(project, f"Paste {len(rows)}×{max(len(r) for r in rows)} cells "
                                      f"in {self.sheet_name}", changes)
        if refused:
            more = f" (and {len(refused) - 1} more)" if len(refused) > 1 else ""
            self.sig_edit_rejected.emit(refused[0] + more)
        return len(refused) if n_cells else 0

    def clear_cells(self, cells: list[tuple[int, int]]) -> list[str]:
        """Empty ``cells`` (the Delete key) as one undoable edit; returns why cells were kept.

        A cell whose value may be empty (a tolerance) is cleared; a red cell
        loses its typed text; a read-only cell, or one that needs a value (a
        nominal length), keeps it, and the reasons go out through
        :attr:`sig_edit_rejected` (the first, and how many more).
        """
        project = self._document.project
        changes: list[CellChange] = []
        kept: list[str] = []
        for row, column in cells:
            if not (0 <= row < self.rowCount() and 0 <= column < self.columnCount()):
                continue
            before = self._pending.get((row, column))
            if before is not None:
                changes.append(CellChange(self, (row, column), before, None))
                continue
            if not self.flags(self.index(row, column)) & Qt.ItemFlag.ItemIsEditable:
                kept.append(f"{self.cell_name(row, column)} is read-only")
                continue
            try:
                project = self._with_value(project, row, column, self._parse(row, column, ""))
            except ValueError:
                kept.append(f"{self.cell_name(row, column)} needs a value; it was kept")
        if cells:
            self._document.apply(project, f"Clear {len(cells)} cell(s) in {self.sheet_name}", changes)
        if kept:
            more = f" (and {len(kept) - 1} more)" if len(kept) > 1 else ""
            self.sig_edit_rejected.emit(kept[0] + more)
        return kept

    # ---- Qt model API

    def rowCount(self, parent: Index = QModelIndex()) -> int:  # noqa: B008
        return 0 if parent.isValid() else self._shape[0]

    def columnCount(self, parent: Index = QModelIndex()) -> int:  # noqa: B008
        return 0 if parent.isValid() else self._shape[1]

    def headerData(self, section: int, orientation: Qt.Orientation, role: int = ROLE.DisplayRole) -> object:
        if orientation == Qt.Orientation.Horizontal:
            if not 0 <= section < self.columnCount():
                return None
            column = self._columns()[section]
            if role == ROLE.DisplayRole:
                return self._header_text(section)
            if role == ROLE.ToolTipRole:
                return column.tip or self._header_text(section)
            return None
        if not 0 <= section < self.rowCount():
            return None
        if role == ROLE.DisplayRole:
            return self._row_title(section)
        return None

    def flags(self, index: Index) -> Qt.ItemFlag:
        if not index.isValid():
            return Qt.ItemFlag.NoItemFlags
        flags = Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable
        if self._columns()[index.column()].editable and self._cell_editable(index.row(), index.column()):
            flags |= Qt.ItemFlag.ItemIsEditable
        return flags

    def data(self, index: Index, role: int = ROLE.DisplayRole) -> object:
        if not index.isValid():
            return None
        row, column = index.row(), index.column()
        pending = self._pending.get((row, column))
        if pending is not None:
            if role in (ROLE.DisplayRole, ROLE.EditRole):
                return pending[0]
            if role == ROLE.ToolTipRole:
                return pending[1]
            if role == ROLE.ForegroundRole:
                return QBrush(INVALID_FOREGROUND)
            if role == ROLE.BackgroundRole:
                return QBrush(INVALID_BACKGROUND)
        if role == ROLE.DisplayRole:
            return self._display(row, column)
        if role == ROLE.EditRole:
            return self._shown_value(row, column)
        if role == ROLE.ToolTipRole:
            value = self._shown_value(row, column)
            if isinstance(value, float):
                return full_text(value)
            return value if isinstance(value, str) and len(value) > 24 else None
        if role == ROLE.TextAlignmentRole:
            if self._cell_kind(row, column) in (LENGTH, ANGLE, NUMBER, INTEGER):
                return int(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
            return int(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignVCenter)
        if role == ROLE.ForegroundRole and not (self.flags(index) & Qt.ItemFlag.ItemIsEditable):
            return QBrush(QColor(128, 128, 128))
        return None

    def setData(self, index: Index, value: object, role: int = ROLE.EditRole) -> bool:
        if not index.isValid() or role != ROLE.EditRole:
            return False
        if not self.flags(index) & Qt.ItemFlag.ItemIsEditable:
            return False
        row, column = index.row(), index.column()
        before_pending = self._pending.get((row, column))
        project = self._document.project
        try:
            new_project = self._apply_text(project, row, column, value)
        except ValueError as exc:
            message = f"{self.cell_name(row, column)}: {exc}"
            text = value if isinstance(value, str) else full_text(value)
            self._document.apply(project, f"Invalid entry in {self.cell_name(row, column)}",
                                 [CellChange(self, (row, column), before_pending, (text, message))])
            self._reject(message)
            return False
        cells = [CellChange(self, (row, column), before_pending, None)] if before_pending else []
        if new_project == project and not cells:
            return True
        self._document.apply(new_project, f"Edit {self.cell_name(row, column)}", cells)
        return True

    def insertRows(self, row: int, count: int, parent: Index = QModelIndex()) -> bool:  # noqa: B008
        if parent.isValid() or not self.resizable or count < 1 or not 0 <= row <= self.rowCount():
            return False
        try:
            project = self._insert_rows(self._document.project, row, count)
        except ValueError as exc:
            self._reject(f"{self.sheet_name}: cannot insert rows: {exc}")
            return False
        self._shift_pending(row, count)
        self.beginInsertRows(QModelIndex(), row, row + count - 1)
        self._in_structural_change = True
        try:
            self._document.apply(project, f"Insert {count} row(s) in {self.sheet_name}")
        finally:
            self._in_structural_change = False
        self._load(self._document.project)
        self._shape = (self._row_count(), len(self._columns()))
        self._shown = None
        self.endInsertRows()
        return True

    def removeRows(self, row: int, count: int, parent: Index = QModelIndex()) -> bool:  # noqa: B008
        if (parent.isValid() or not self.resizable or count < 1 or row < 0
                or row + count > self.rowCount()):
            return False
        try:
            project = self._remove_rows(self._document.project, row, count)
        except ValueError as exc:
            self._reject(f"{self.sheet_name}: cannot delete rows: {exc}")
            return False
        for r in range(row, row + count):
            for c in range(self.columnCount()):
                self._pending.pop((r, c), None)
        self._shift_pending(row + count, -count)
        self.beginRemoveRows(QModelIndex(), row, row + count - 1)
        self._in_structural_change = True
        try:
            self._document.apply(project, f"Delete {count} row(s) in {self.sheet_name}")
        finally:
            self._in_structural_change = False
        self._load(self._document.project)
        self._shape = (self._row_count(), len(self._columns()))
        self._shown = None
        self.endRemoveRows()
        return True

    # ---- Subclass API

    def _load(self, project: Project) -> None:
        """Cache the core object this sheet shows from ``project`` (in ``self._obj``)."""
        raise NotImplementedError

    def _columns(self) -> list[Column]:
        raise NotImplementedError

    def _row_count(self) -> int:
        raise NotImplementedError

    def _row_count_of(self, project: Project) -> int:
        """Rows the sheet would have for ``project`` (for a paste that grows the sheet)."""
        return self._row_count()

    def _row_title(self, row: int) -> str:
        return str(row + 1)

    def _value(self, row: int, column: int) -> object:
        """The core value of a cell (mm, rad, text)."""
        raise NotImplementedError

    def _with_value(self, project: Project, row: int, column: int, value: object) -> Project:
        """``project`` with the cell set to ``value`` (core units); ValueError if invalid."""
        raise NotImplementedError

    def _cell_kind(self, row: int, column: int) -> str:
        return self._columns()[column].kind

    def _cell_editable(self, row: int, column: int) -> bool:
        return True

    def _cell_choices(self, row: int, column: int) -> tuple[str, ...]:
        return self._columns()[column].choices

    def _insert_rows(self, project: Project, row: int, count: int) -> Project:
        raise ValueError("this sheet has a fixed number of rows")

    def _remove_rows(self, project: Project, row: int, count: int) -> Project:
        raise ValueError("this sheet has a fixed number of rows")

    def _parse(self, row: int, column: int, value: object) -> Any:
        """Typed text (or a number) → the core value of the cell; ValueError if unreadable."""
        kind = self._cell_kind(row, column)
        if kind == TEXT:
            return str(value).strip()
        if kind == CHOICE:
            choices = self._cell_choices(row, column)
            text = str(value).strip().lower()
            matches = [c for c in choices if c.lower() == text] or \
                      [c for c in choices if text and c.lower().startswith(text)]
            if len(matches) != 1:
                raise ValueError(f"{value!r} is not one of {', '.join(choices)}")
            return matches[0]
        number = float(value) if isinstance(value, int | float) else parse_number(str(value))
        if not math.isfinite(number):
            raise ValueError(f"{value!r} is not a finite number")
        if kind == INTEGER:
            if not number.is_integer():
                raise ValueError(f"{value!r} is not a whole number")
            return int(number)
        if kind == ANGLE:
            return self._angle_from_shown(number)
        return number

    def _parse_angle_limit(self, row: int, column: int, value: Any) -> float | None:
        """An optional angle limit cell: blank is None, else an angle > 0 and at most π (rad)."""
        if is_blank(value):
            return None
        limit = CoreTableModel._parse(self, row, column, value)  # the angle kind: rad
        if not 0 < limit <= math.pi:
            raise ValueError(f"the orientation limit must be > 0 and at most "
                             f"{format_number(self._angle_to_shown(math.pi))} {self._angle_unit_text()} "
                             f"(empty for none), got {value!r}")
        return limit

    # ---- Private API

    def _apply_text(self, project: Project, row: int, column: int, value: object) -> Project:
        if (isinstance(value, str) and self._cell_kind(row, column) not in (TEXT, CHOICE)
                and project is self._document.project
                and value.strip() in (self._display(row, column),
                                      full_text(self._shown_value(row, column)))):
            # The shown or copied text of the cell itself: keep the exact stored value
            # (degrees -> radians would change the last bits).
            return project
        return self._with_value(project, row, column, self._parse(row, column, value))

    def _reject(self, message: str) -> None:
        self.sig_edit_rejected.emit(message)

    def _angle_from_shown(self, value: float) -> float:
        return math.radians(value) if self._angle_unit == "deg" else value

    def _angle_to_shown(self, value: float) -> float:
        return math.degrees(value) if self._angle_unit == "deg" else value

    def _angle_unit_text(self) -> str:
        return DEGREE if self._angle_unit == "deg" else "rad"

    def _header_text(self, column: int) -> str:
        spec = self._columns()[column]
        if spec.kind == ANGLE:
            return f"{spec.title} [{self._angle_unit_text()}]"
        if spec.unit:
            return f"{spec.title} [{spec.unit}]"
        return spec.title

    def _shown_value(self, row: int, column: int) -> object:
        value = self._value(row, column)
        if isinstance(value, float) and self._cell_kind(row, column) == ANGLE:
            return self._angle_to_shown(value)
        return value

    def _display(self, row: int, column: int) -> str:
        value = self._shown_value(row, column)
        if isinstance(value, bool):
            return "yes" if value else "no"
        if isinstance(value, float):
            return format_number(value)
        return "" if value is None else str(value)

    def _shift_pending(self, from_row: int, delta: int) -> None:
        shifted = {}
        for (r, c), pending in self._pending.items():
            shifted[(r + delta if r >= from_row else r, c)] = pending
        self._pending = shifted

    def _refresh(self, force_reset: bool = False) -> None:
        """Show the project as it now stands: a reset when the shape changed (or ``force_reset``),
        else ``dataChanged`` for the cells whose contents changed, row by row.

        A view repaints only what ``dataChanged`` names, so an edit repaints its cell, not the
        sheet (a whole visible sheet asks ``data()`` of every cell for every role: 30–60 ms of the
        GUI thread beside the live check's worker, issue 27 item 1).
        """
        self._load(self._document.project)
        shape = (self._row_count(), len(self._columns()))
        before = self._shown
        self._shown = self._shown_cells(shape)
        if force_reset or shape != self._shape:
            self.beginResetModel()
            self._shape = shape
            self.endResetModel()
            return
        if before is None:  # what was shown is unknown: every cell
            if shape[0] and shape[1]:
                self.dataChanged.emit(self.index(0, 0), self.index(shape[0] - 1, shape[1] - 1),
                                      [ROLE.DisplayRole, ROLE.EditRole])
                self.headerDataChanged.emit(Qt.Orientation.Vertical, 0, shape[0] - 1)
            return
        (titles_before, cells_before), (titles, cells) = before, self._shown
        for row, (old, new) in enumerate(zip(cells_before, cells, strict=True)):
            changed = [column for column, (a, b) in enumerate(zip(old, new, strict=True)) if a != b]
            if changed:
                self.dataChanged.emit(self.index(row, changed[0]), self.index(row, changed[-1]),
                                      [ROLE.DisplayRole, ROLE.EditRole])
        changed_titles = [row for row, (a, b) in enumerate(zip(titles_before, titles, strict=True)) if a != b]
        if changed_titles:
            self.headerDataChanged.emit(Qt.Orientation.Vertical, changed_titles[0], changed_titles[-1])

    def _shown_cells(self, shape: tuple[int, int]) -> ShownCells:
        """The row titles and, cell by cell, what ``data()`` derives its roles from: the core value,
        the cell's kind and whether it is editable (the text and the shown value follow from them
        and the angle unit, whose change resets the sheet; the invalid entries are not here:
        :meth:`set_pending` tells their changes itself)."""
        rows, columns = shape
        titles = tuple(self._row_title(row) for row in range(rows))
        cells = tuple(tuple((self._value(row, column), self._cell_kind(row, column),
                             self._cell_editable(row, column))
                            for column in range(columns)) for row in range(rows))
        return titles, cells

    def _on_project_changed(self, project: Project) -> None:
        if self._in_structural_change:
            return
        self._refresh()

    def _on_project_loaded(self, project: Project) -> None:
        self._pending.clear()
        self._refresh(force_reset=True)
