"""The window's tables with the keys a spreadsheet user's hands expect.

* :class:`SheetView` — the editable sheets (D-H table, poses, settings,
  family, delta): Delete/Backspace clear the selection in one undo step, Enter
  and Tab commit and move down / right (Shift reverses), F2 edits, typing
  starts an edit, Ctrl+A selects all, Ctrl+C / Ctrl+V copy and paste ranges as
  tab-separated text (Excel and LibreOffice exchange that). A keystroke or
  entry the sheet refuses says why through :attr:`SheetView.sig_message`.
* :func:`install_result_keys` — the read-only result tables: Ctrl+C copies
  the selection with its column headers, Ctrl+A selects all, and a key that
  would edit says the table is read-only.

Undo (Ctrl+Z) and Redo (Ctrl+Y, Ctrl+Shift+Z) are the window's actions
(:mod:`robotol.app.gui.actions`); the sheets leave those keys to them.
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import (
    QAbstractItemModel,
    QEvent,
    QItemSelection,
    QItemSelectionModel,
    QModelIndex,
    QObject,
    Qt,
    QTimer,
    Signal,
)
from PySide6.QtGui import QGuiApplication, QKeyEvent, QKeySequence
from PySide6.QtWidgets import (
    QAbstractItemDelegate,
    QAbstractItemView,
    QHeaderView,
    QTableView,
    QWidget,
)

from robotol.app.gui.delegates import SheetDelegate
from robotol.app.gui.models.base import CoreTableModel, from_tsv, full_text, to_tsv

ROLE = Qt.ItemDataRole
_KEY = Qt.Key
_ENTER_KEYS = (_KEY.Key_Return, _KEY.Key_Enter)
_CLEAR_KEYS = (_KEY.Key_Delete, _KEY.Key_Backspace)
_Hint = QAbstractItemDelegate.EndEditHint


class SheetView(QTableView):
    """A table view that behaves like a spreadsheet (see the module docstring)."""

    sig_message = Signal(str)
    """A key or entry was refused, or did less than asked; the text says why (for the status bar)."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        delegate = SheetDelegate(self)
        delegate.sig_refused.connect(self.sig_message)
        self.setItemDelegate(delegate)
        self.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectItems)
        self.setEditTriggers(QAbstractItemView.EditTrigger.DoubleClicked
                             | QAbstractItemView.EditTrigger.EditKeyPressed
                             | QAbstractItemView.EditTrigger.AnyKeyPressed)
        self.setAlternatingRowColors(True)
        self.setCornerButtonEnabled(True)
        self.setWordWrap(False)
        self.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Interactive)
        self.horizontalHeader().setDefaultSectionSize(92)
        self.horizontalHeader().setStretchLastSection(False)
        self.verticalHeader().setDefaultSectionSize(24)
        #: Smallest width per column, px (e.g. a settings sheet's value column).
        self.column_minimums: dict[int, int] = {}
        #: Font, header and texts of each column when :meth:`grow_columns` last measured it.
        self._grown: dict[int, tuple[object, ...]] = {}
        #: Columns whose cells the model said changed since :meth:`grow_columns` (None: all).
        self._touched: set[int] | None = None
        self._fit_timer = QTimer(self)
        self._fit_timer.setSingleShot(True)
        self._fit_timer.setInterval(0)
        self._fit_timer.timeout.connect(self.fit_columns)

    def setModel(self, model: QAbstractItemModel | None) -> None:
        old = self.model()
        if old is not None:
            for signal in (old.modelReset, old.rowsInserted, old.columnsInserted):
                signal.disconnect(self._fit_timer.start)
            old.dataChanged.disconnect(self._touch_columns)
            for signal in (old.modelReset, old.layoutChanged, old.rowsInserted, old.rowsRemoved,
                           old.columnsInserted, old.columnsRemoved, old.headerDataChanged):
                signal.disconnect(self._touch_all_columns)
        super().setModel(model)
        self._grown, self._touched = {}, None
        if model is not None:
            # Refit once the contents change shape (another project, pasted rows…).
            for signal in (model.modelReset, model.rowsInserted, model.columnsInserted):
                signal.connect(self._fit_timer.start)
            model.dataChanged.connect(self._touch_columns)
            for signal in (model.modelReset, model.layoutChanged, model.rowsInserted, model.rowsRemoved,
                           model.columnsInserted, model.columnsRemoved, model.headerDataChanged):
                signal.connect(self._touch_all_columns)

    # ---- Public API

    def sheet_model(self) -> CoreTableModel | None:
        model = self.model()
        return model if isinstance(model, CoreTableModel) else None

    def selected_block(self) -> tuple[int, int, int, int] | None:
        """``(top, left, bottom, right)`` bounding the selection, or the current cell."""
        indexes = self.selectionModel().selectedIndexes() if self.selectionModel() else []
        if not indexes:
            current = self.currentIndex()
            if not current.isValid():
                return None
            return current.row(), current.column(), current.row(), current.column()
        rows = [i.row() for i in indexes]
        columns = [i.column() for i in indexes]
        return min(rows), min(columns), max(rows), max(columns)

    def selected_cells(self) -> list[tuple[int, int]]:
        """``(row, column)`` of every selected cell (the current cell if none), row by row."""
        selection = self.selectionModel()
        indexes = selection.selectedIndexes() if selection is not None else []
        if not indexes:
            current = self.currentIndex()
            return [(current.row(), current.column())] if current.isValid() else []
        return sorted((i.row(), i.column()) for i in indexes)

    def fit_columns(self, minimum: int = 56, maximum: int = 220) -> None:
        """Columns as wide as their contents and headers, between ``minimum`` and ``maximum`` px."""
        model = self.model()
        if model is None:
            return
        self.resizeColumnsToContents()
        stretch = self.horizontalHeader().stretchLastSection()
        for column in range(model.columnCount()):
            if stretch and column == model.columnCount() - 1:
                continue
            width = max(minimum, min(maximum, self.columnWidth(column) + 8))
            self.setColumnWidth(column, max(width, self.column_minimums.get(column, 0)))

    def grow_columns(self, maximum: int = 220) -> None:
        """Widen (never narrow) the columns whose contents no longer fit, up to ``maximum`` px.

        After an edit or an Apply a value may need more room than the column was fitted to
        ("±0.199999" where "±0.2" stood): it is shown whole, not cut.

        Only the columns whose cells the model changed since the last call are looked at (all of
        them after a reset, a change of shape or of font), and of those only the ones whose header
        or texts differ from when they were last grown are measured (measuring asks the model for
        every role of every cell: 40–60 ms per edit on the GUI thread for the three sheets, beside
        the live check's worker; reading a column's texts costs a call per cell too).
        """
        model = self.model()
        if model is None:
            return
        stretch = self.horizontalHeader().stretchLastSection()
        columns, font = model.columnCount(), self.font().key()
        touched, self._touched = self._touched, set()
        if touched is None or any(texts[0] != font for texts in self._grown.values()):
            touched = set(range(columns))  # another font (or shape): every column again
        for column in sorted(touched):
            if stretch and column == columns - 1 or column >= columns:
                continue
            texts = (font, model.headerData(column, Qt.Orientation.Horizontal),
                     *(model.index(row, column).data() for row in range(model.rowCount())))
            if self._grown.get(column) == texts:
                continue
            self._grown[column] = texts
            needed = min(maximum, max(self.sizeHintForColumn(column),
                                      self.horizontalHeader().sectionSizeHint(column)) + 8)
            if self.columnWidth(column) < needed:
                self.setColumnWidth(column, needed)

    def _touch_columns(self, top_left: QModelIndex, bottom_right: QModelIndex) -> None:
        """The model changed these cells: their columns are measured at the next :meth:`grow_columns`."""
        if self._touched is not None:
            self._touched.update(range(top_left.column(), bottom_right.column() + 1))

    def _touch_all_columns(self) -> None:
        self._touched = None

    def copy_selection(self) -> str:
        """Put the selected block on the clipboard as tab-separated text; returns the text.

        Numbers go out with full precision in the shown unit, so a paste back
        (here, in Excel or in LibreOffice) gives the same values.
        """
        model = self.model()
        block = self.selected_block()
        if model is None or block is None:
            return ""
        text = to_tsv(_block_texts(self, block, _copy_text))
        QGuiApplication.clipboard().setText(text)
        return text

    def paste(self, text: str | None = None) -> int:
        """Paste tab-separated text (the clipboard's by default) at the current cell.

        A single value pasted onto a selected block fills the block. Returns the
        number of cells the model refused (they stay red with the reason).
        """
        model = self.sheet_model()
        if model is None:
            return 0
        text = QGuiApplication.clipboard().text() if text is None else text
        rows = from_tsv(text)
        if not rows:
            self.sig_message.emit("Nothing to paste: the clipboard holds no text")
            return 0
        block = self.selected_block()
        top, left = (block[0], block[1]) if block else (0, 0)
        if block and len(rows) == 1 and len(rows[0]) == 1:
            _, _, bottom, right = block
            rows = [[rows[0][0]] * (right - left + 1) for _ in range(bottom - top + 1)]
        refused = model.paste_block(top, left, rows)
        n_rows, n_columns = len(rows), max(len(r) for r in rows)
        bottom = min(top + n_rows, model.rowCount()) - 1
        right = min(left + n_columns, model.columnCount()) - 1
        if bottom >= top and right >= left:
            self._select_block(top, left, bottom, right)
        return refused

    def clear_selection(self) -> list[str]:
        """Empty the selected cells in one undo step (Delete); returns why cells were kept."""
        model = self.sheet_model()
        if model is None:
            return []
        return model.clear_cells(self.selected_cells())

    def insert_rows(self) -> bool:
        """Insert as many rows as are selected, above the first selected one."""
        model = self.model()
        if model is None:
            return False
        block = self.selected_block()
        row, count = (block[0], block[2] - block[0] + 1) if block else (model.rowCount(), 1)
        return bool(model.insertRows(row, count))

    def delete_rows(self) -> bool:
        """Delete the rows of the selection."""
        model = self.model()
        block = self.selected_block()
        if model is None or block is None:
            return False
        return bool(model.removeRows(block[0], block[2] - block[0] + 1))

    def move_current(self, rows: int, columns: int) -> None:
        """Move the current cell (and the selection with it), staying inside the sheet."""
        model = self.model()
        current = self.currentIndex()
        if model is None or not current.isValid():
            return
        row = min(max(current.row() + rows, 0), model.rowCount() - 1)
        column = min(max(current.column() + columns, 0), model.columnCount() - 1)
        self.setCurrentIndex(model.index(row, column))

    # ---- Qt events

    def keyPressEvent(self, event: QKeyEvent) -> None:
        if event.matches(QKeySequence.StandardKey.Copy):
            self.copy_selection()
            event.accept()
            return
        if event.matches(QKeySequence.StandardKey.Paste):
            self.paste()
            event.accept()
            return
        modifiers = event.modifiers() & ~Qt.KeyboardModifier.KeypadModifier
        if event.key() in _CLEAR_KEYS and modifiers == Qt.KeyboardModifier.NoModifier:
            self.clear_selection()
            event.accept()
            return
        if (event.key() in _ENTER_KEYS and self.state() != QAbstractItemView.State.EditingState
                and modifiers in (Qt.KeyboardModifier.NoModifier, Qt.KeyboardModifier.ShiftModifier)):
            # (An editor's Enter reaches here too; closeEditor moves after its commit.)
            self.move_current(-1 if modifiers else 1, 0)
            event.accept()
            return
        current = self.currentIndex()
        if (event.key() == _KEY.Key_F2 and current.isValid()
                and not current.flags() & Qt.ItemFlag.ItemIsEditable):
            self._say_read_only(current)
            event.accept()
            return
        if (event.text() and event.text().isprintable() and current.isValid()
                and not modifiers & (Qt.KeyboardModifier.ControlModifier | Qt.KeyboardModifier.AltModifier)
                and not current.flags() & Qt.ItemFlag.ItemIsEditable):
            self._say_read_only(current)
            event.accept()
            return
        super().keyPressEvent(event)

    def closeEditor(self, editor: QWidget, hint: QAbstractItemDelegate.EndEditHint) -> None:
        # Excel: Enter commits and moves down, Tab commits and moves right — without
        # opening the next cell's editor (Qt's default for Tab).
        moves = {_Hint.SubmitModelCache: (1, 0), _Hint.EditNextItem: (0, 1),
                 _Hint.EditPreviousItem: (0, -1)}
        move = moves.get(hint)
        super().closeEditor(editor, _Hint.NoHint if move else hint)
        if move is not None:
            shift = QGuiApplication.keyboardModifiers() & Qt.KeyboardModifier.ShiftModifier
            rows, columns = move
            self.move_current(-rows if shift and rows else rows, columns)

    # ---- Private API

    def _say_read_only(self, index: QModelIndex) -> None:
        model = self.sheet_model()
        name = model.cell_name(index.row(), index.column()) if model is not None else "This cell"
        self.sig_message.emit(f"{name} is read-only")

    def _select_block(self, top: int, left: int, bottom: int, right: int) -> None:
        model = self.model()
        selection = self.selectionModel()
        if model is None or selection is None:
            return
        block = QItemSelection(model.index(top, left), model.index(bottom, right))
        selection.select(block, QItemSelectionModel.SelectionFlag.ClearAndSelect)
        selection.setCurrentIndex(model.index(top, left), QItemSelectionModel.SelectionFlag.NoUpdate)


# ---- Result tables


class ResultTableKeys(QObject):
    """Event filter giving a read-only result table Ctrl+C with headers and a read-only message.

    ``sig_message`` says why a key did nothing (a result table is read-only).
    """

    sig_message = Signal(str)

    def __init__(self, view: QAbstractItemView) -> None:
        super().__init__(view)
        self._view = view

    def copy_selection(self) -> str:
        """The selected block, under its column headers, as tab-separated text on the clipboard."""
        text = copy_with_headers(self._view)
        if text:
            QGuiApplication.clipboard().setText(text)
        return text

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:
        if event.type() != QEvent.Type.KeyPress or not isinstance(event, QKeyEvent):
            return False
        if event.matches(QKeySequence.StandardKey.Copy):
            self.copy_selection()
            return True
        if event.matches(QKeySequence.StandardKey.Paste) or event.key() in _CLEAR_KEYS + (_KEY.Key_F2,):
            self.sig_message.emit("Result tables are read-only: copy (Ctrl+C) and paste into a sheet")
            return True
        return False


def install_result_keys(view: QAbstractItemView) -> ResultTableKeys:
    """Give a result table the copy, select-all and read-only keys; returns the filter.

    Ctrl+A already selects everything in any view whose selection mode allows
    it; a single-row table is switched to extended selection so it can.
    """
    if view.selectionMode() == QAbstractItemView.SelectionMode.SingleSelection:
        view.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
    keys = ResultTableKeys(view)
    view.installEventFilter(keys)
    return keys


def copy_with_headers(view: QAbstractItemView) -> str:
    """Tab-separated text of ``view``'s selected block (or all of it), its header row first."""
    model = view.model()
    if model is None or model.rowCount() == 0:
        return ""
    block = _selection_block(view) or (0, 0, model.rowCount() - 1, model.columnCount() - 1)
    top, left, bottom, right = block
    header = [str(model.headerData(c, Qt.Orientation.Horizontal, ROLE.DisplayRole) or "")
              for c in range(left, right + 1)]
    return to_tsv([header, *_block_texts(view, block, _shown_text)])


def _selection_block(view: QAbstractItemView) -> tuple[int, int, int, int] | None:
    selection = view.selectionModel()
    indexes = selection.selectedIndexes() if selection is not None else []
    if not indexes:
        return None
    rows = [i.row() for i in indexes]
    columns = [i.column() for i in indexes]
    return min(rows), min(columns), max(rows), max(columns)


def _block_texts(view: QAbstractItemView, block: tuple[int, int, int, int],
                 text_of: Callable[[QAbstractItemModel, QModelIndex], str]) -> list[list[str]]:
    """Texts of ``block``'s cells; unselected cells inside it are empty (Excel's rule)."""
    model = view.model()
    selection = view.selectionModel()
    top, left, bottom, right = block
    rows = []
    for row in range(top, bottom + 1):
        cells = []
        for column in range(left, right + 1):
            index = model.index(row, column)
            if selection is not None and selection.hasSelection() and not selection.isSelected(index):
                cells.append("")
            else:
                cells.append(text_of(model, index))
        rows.append(cells)
    return rows


def _copy_text(model: QAbstractItemModel, index: QModelIndex) -> str:
    return full_text(model.data(index, ROLE.EditRole))


def _shown_text(model: QAbstractItemModel, index: QModelIndex) -> str:
    value = model.data(index, ROLE.DisplayRole)
    return "" if value is None else str(value)
