"""Result panels: the exact check, allocation / auto-fix, similarity transfer and delta design.

Also the small table helpers the panels share (read-only ``QTableWidget`` s
for tables of tens of rows; the half-million-row combinations table has its
own model in :mod:`robotol.app.gui.models.combinations_model`).
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from typing import Any

from PySide6.QtCore import Qt
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QAbstractItemView, QApplication, QTableWidget, QTableWidgetItem, QWidget

#: Role holding a numeric cell's raw value (QTableWidgetItem shares Display and Edit roles).
VALUE_ROLE = Qt.ItemDataRole.UserRole
PASS_COLOUR = QColor(26, 127, 55)
FAIL_COLOUR = QColor(176, 0, 32)
#: Backgrounds of the pass / FAIL cells: with them the coloured text reads in a dark palette too.
PASS_BACKGROUND = QColor(220, 245, 227)
FAIL_BACKGROUND = QColor(253, 228, 232)
#: Verdict banners set their own background, so they read the same in a light and a dark palette.
PASS_STYLE = ("color: #0f5323; background-color: #dcf5e3; border: 1px solid #1a7f37; "
              "border-radius: 3px; padding: 3px 6px; font-weight: bold;")
#: A transfer's verdict when its auto-fix made it pass (coloured as a pass).
PASS_AFTER_FIX = "pass after auto-fix"
#: Widest a text (non-number) column of a result table starts, px: a long list ("d1, a1, d2, …",
#: in full in its tooltip) must not push the answer columns after it out of a 1024-pixel window.
MAX_TEXT_COLUMN_WIDTH = 170
FAIL_STYLE = ("color: #7a0016; background-color: #fde4e8; border: 1px solid #b00020; "
              "border-radius: 3px; padding: 3px 6px; font-weight: bold;")


def make_table() -> QTableWidget:
    """A read-only, row-selecting table without a vertical header."""
    table = QTableWidget(0, 0)
    table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
    table.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
    table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
    table.verticalHeader().setVisible(False)
    table.setAlternatingRowColors(True)
    table.horizontalHeader().setStretchLastSection(True)
    table.setWordWrap(False)
    return table


def fill_table(table: QTableWidget, headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    """Replace the table's content: numbers right-aligned, their raw value under :data:`VALUE_ROLE`.

    A cell may be a plain value, or a ``(text, value)`` pair to show ``text``
    while keeping ``value``; ``"pass"`` / ``"FAIL"`` cells are coloured.
    """
    table.blockSignals(True)
    table.clear()
    table.setColumnCount(len(headers))
    table.setHorizontalHeaderLabels(list(headers))
    table.setRowCount(len(rows))
    for r, row in enumerate(rows):
        for c, cell in enumerate(row):
            text, value = cell if isinstance(cell, tuple) else (None, cell)
            item = QTableWidgetItem()
            item.setFlags(Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                item.setText(str(value) if text is None else text)
            else:
                item.setData(VALUE_ROLE, value)
                item.setText(text if text is not None else f"{value:g}")
                item.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
            item.setToolTip(item.text())
            if item.text() in ("pass", "FAIL", "yes", "no", PASS_AFTER_FIX):
                item.setTextAlignment(Qt.AlignmentFlag.AlignCenter)
            if item.text() in ("pass", PASS_AFTER_FIX):
                item.setForeground(PASS_COLOUR)
                item.setBackground(PASS_BACKGROUND)
            elif item.text() == "FAIL":
                item.setForeground(FAIL_COLOUR)
                item.setBackground(FAIL_BACKGROUND)
            table.setItem(r, c, item)
    table.resizeColumnsToContents()
    last = len(headers) - 1
    for c in range(len(headers)):
        numeric = any(_is_number(row[c][1] if isinstance(row[c], tuple) else row[c])
                      for row in rows if c < len(row))
        if not numeric and c != last and table.columnWidth(c) > MAX_TEXT_COLUMN_WIDTH:
            table.setColumnWidth(c, MAX_TEXT_COLUMN_WIDTH)  # elided; the tooltip has the whole text
    table.blockSignals(False)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def tolerance_text(lower: float, upper: float, digits: int = 6) -> str:
    """``±0.150000`` for a symmetric interval, ``[-0.100000, +0.200000]`` otherwise."""
    if abs(lower + upper) <= 1e-12 * max(abs(lower), abs(upper), 1e-300):
        return f"±{upper:.{digits}f}"
    return f"[{lower:+.{digits}f}, {upper:+.{digits}f}]"


def table_texts(table: QTableWidget) -> list[list[str]]:
    """Every cell's text, row by row (for tests and exports)."""
    def text(r: int, c: int) -> str:
        item = table.item(r, c)
        return item.text() if item is not None else ""

    return [[text(r, c) for c in range(table.columnCount())] for r in range(table.rowCount())]


def header_texts(table: QTableWidget) -> list[str]:
    items = (table.horizontalHeaderItem(c) for c in range(table.columnCount()))
    return [item.text() if item is not None else "" for item in items]


def show_standalone(build: Callable[[], QWidget], title: str, size: tuple[int, int] = (1500, 950)) -> int:
    """A panel on its own (``python -m robotol.app.gui.panels.NAME``): ``build()`` makes it once Qt exists."""
    app = QApplication.instance() or QApplication(sys.argv[:1])
    widget = build()
    widget.setWindowTitle(f"RoboTol — {title}")
    widget.resize(*size)
    widget.show()
    return int(app.exec())
