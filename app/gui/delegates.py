"""Cell editors of the sheets (the view with the spreadsheet keys is :mod:`robotol.app.gui.table_view`).

:class:`SheetDelegate` gives a line edit for numbers and text (the editor
opens with the full-precision value, an empty cell with an empty editor; an
unchanged editor commits nothing) and a combo box for choice cells. Numbers
are not forced through a strict validator, because a decimal comma must be
accepted and an invalid entry must be *shown* red with its reason rather than
silently refused; the validator only keeps letters out of numeric cells, and
says so through :attr:`SheetDelegate.sig_refused` instead of swallowing them.
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import QAbstractItemModel, QModelIndex, QObject, QPersistentModelIndex, Qt, Signal
from PySide6.QtGui import QValidator
from PySide6.QtWidgets import QComboBox, QLineEdit, QStyledItemDelegate, QStyleOptionViewItem, QWidget

from robotol.app.gui.models.base import (
    ANGLE,
    CHOICE,
    INTEGER,
    LENGTH,
    NUMBER,
    CoreTableModel,
    full_text,
)

ROLE = Qt.ItemDataRole
NUMERIC_KINDS = frozenset({LENGTH, ANGLE, NUMBER, INTEGER})
#: Characters a numeric cell may hold while typing: digits, signs, both decimal
#: separators, exponent, and the ``±`` / ``/`` of a tolerance cell.
NUMBER_CHARACTERS = frozenset("0123456789+-\u2212.,eE \u00b1/")


class NumberCharValidator(QValidator):
    """Keeps letters out of a numeric cell; whether the number is valid is the model's call.

    ``on_refused(characters)`` hears of each refused keystroke (to say why in
    the status bar).
    """

    def __init__(self, parent: QObject | None = None,
                 on_refused: Callable[[str], None] | None = None) -> None:
        super().__init__(parent)
        self._on_refused = on_refused

    def validate(self, text: str, pos: int) -> object:
        if all(ch in NUMBER_CHARACTERS for ch in text):
            return QValidator.State.Acceptable
        if self._on_refused is not None:
            self._on_refused("".join(dict.fromkeys(ch for ch in text if ch not in NUMBER_CHARACTERS)))
        return QValidator.State.Invalid


class SheetDelegate(QStyledItemDelegate):
    """Editors for :class:`~robotol.app.gui.models.base.CoreTableModel` cells."""

    sig_refused = Signal(str)
    """A keystroke was refused; the text names the cell and why."""

    # ---- QStyledItemDelegate

    def createEditor(self, parent: QWidget, option: QStyleOptionViewItem,
                     index: QModelIndex | QPersistentModelIndex) -> QWidget:
        found = index.model()
        model = found if isinstance(found, CoreTableModel) else None
        kind = model.cell_kind(index.row(), index.column()) if model is not None else ""
        if kind == CHOICE and model is not None:
            combo = QComboBox(parent)
            combo.addItems(list(model.cell_choices(index.row(), index.column())))
            combo.setFrame(False)
            return combo
        editor = QLineEdit(parent)
        editor.setFrame(False)
        if kind in NUMERIC_KINDS and model is not None:
            name = model.cell_name(index.row(), index.column())
            editor.setValidator(NumberCharValidator(editor, lambda chars: self.sig_refused.emit(
                f"{name}: {chars!r} refused — the cell takes a number (digits, sign, "
                f"decimal point or comma, e, ±, /)")))
            editor.setAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
        return editor

    def setEditorData(self, editor: QWidget, index: QModelIndex | QPersistentModelIndex) -> None:
        value = index.data(ROLE.EditRole)
        if isinstance(editor, QComboBox):
            position = editor.findText(str(value))
            editor.setCurrentIndex(max(position, 0))
            return
        if isinstance(editor, QLineEdit):
            # An empty cell (no tolerance) opens empty, not as "0".
            text = "" if index.data(ROLE.DisplayRole) == "" else full_text(value)
            editor.setText(text)
            editor.setProperty("initial_text", text)
            return
        super().setEditorData(editor, index)

    def setModelData(self, editor: QWidget, model: QAbstractItemModel,
                     index: QModelIndex | QPersistentModelIndex) -> None:
        if isinstance(editor, QComboBox):
            if editor.currentText() != str(index.data(ROLE.EditRole)):
                model.setData(index, editor.currentText(), ROLE.EditRole)
            return
        if isinstance(editor, QLineEdit):
            text = editor.text()
            if text == editor.property("initial_text"):
                return  # nothing typed: keep the full-precision value as it is
            model.setData(index, text, ROLE.EditRole)
            return
        super().setModelData(editor, model, index)
