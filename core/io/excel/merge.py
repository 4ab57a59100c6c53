"""Exporting onto an existing workbook: RoboTol's sheets are rewritten, the user's own are kept.

A designer keeps working in the exported workbook: adds a sheet of their own ("My calc") or a
column next to RoboTol's ("comment" on the Robot sheet). Re-exporting over it rewrites every
sheet RoboTol writes and keeps

* every other sheet (values, formulas as formulas, number formats, hidden state), after
  RoboTol's sheets;
* every column a RoboTol table sheet has beyond RoboTol's own headers, after RoboTol's
  columns, on the row of the same key (the row's first cell and its occurrence: robot
  ``robot-a``'s third row is joint 3 on the Robot sheet, pose 3 on the Poses sheet).

RoboTol's own headers are recorded in the custom document property ``RoboTol columns``
(JSON ``{sheet: [header row, [headers]]}``); a workbook without it (older or hand-made)
counts the header cells in RoboTol's header fill as RoboTol's.

A user cell that would have no place in the new workbook (its row's key is gone, or it
sits on a sheet whose rows RoboTol streams, such as Combinations) is *lost*; the export
refuses (:class:`WorkbookMergeError`, listing the cells) unless ``force``. Charts, images,
merged cells and column widths of the user's sheets are not kept.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robotol.core.io.excel.schema import (
    ACCURACY_MAP,
    ALLOCATION,
    AUTOFIX,
    COMBINATIONS,
    DELTA,
    DELTA_DESIGN,
    EXACT,
    FRAMES,
    PARAMETER_SETTINGS,
    POSES,
    REQUIREMENT,
    RESULTS,
    ROBOT,
    SETTINGS,
    SOLVER,
    TRANSFER,
    WORKSPACE,
    WorkbookError,
)

if TYPE_CHECKING:
    from openpyxl.cell.cell import Cell, MergedCell
    from openpyxl.workbook.workbook import Workbook
    from openpyxl.worksheet.worksheet import Worksheet

#: The custom document property that records RoboTol's header row and headers per sheet.
COLUMNS_PROPERTY = "RoboTol columns"

#: The fill of RoboTol's header cells (``WorkbookWriter.header_fill``).
HEADER_FILL = "305496"

#: Every sheet title RoboTol writes (the Combinations sheets continue as ``Combinations 2`` …).
ROBOTOL_SHEETS = frozenset(
    t.lower() for t in ("Read me", SETTINGS, ROBOT, REQUIREMENT, FRAMES, POSES, PARAMETER_SETTINGS, DELTA,
                        RESULTS, WORKSPACE, ACCURACY_MAP, COMBINATIONS, ALLOCATION, AUTOFIX, TRANSFER,
                        DELTA_DESIGN, SOLVER, EXACT, "Delta geometry", "Delta features", "Delta poses"))

#: Cells listed in a refusal message before "and N more".
LISTED_CELLS = 8

_CONTINUED = re.compile(rf"^{COMBINATIONS} \d+$", re.IGNORECASE)


class WorkbookMergeError(WorkbookError):
    """Exporting over a workbook would lose cells of the user's; the message lists them."""


def is_robotol_sheet(title: str) -> bool:
    """True for a sheet title RoboTol writes (and so rewrites on export)."""
    return title.lower() in ROBOTOL_SHEETS or bool(_CONTINUED.match(title))


@dataclass(frozen=True)
class KeptCell:
    """A user cell kept over a re-export.

    Its value (a formula as ``=…`` text), data type (``f`` formula, ``s`` text, …), number
    format and reference in the old workbook (``Robot!W3``).
    """

    value: Any
    data_type: str
    number_format: str
    where: str


@dataclass
class ExtraColumns:
    """The user's columns of one RoboTol table sheet: headers and cells by row key."""

    sheet: str
    headers: list[KeptCell]
    rows: dict[tuple[str, int], list[KeptCell | None]] = field(default_factory=dict)
    used: set[tuple[str, int]] = field(default_factory=set)

    def cells_for(self, key: tuple[str, int]) -> list[KeptCell | None]:
        """The user's cells on the row of ``key`` (Nones if the row had none); marks them kept."""
        self.used.add(key)
        return self.rows.get(key, [None] * len(self.headers))

    def lost(self) -> list[KeptCell]:
        """Non-empty cells on rows whose key the new table no longer has."""
        return [c for key, cells in self.rows.items() if key not in self.used for c in cells if c is not None]


@dataclass(frozen=True)
class UserSheet:
    """A sheet of the user's: its title, hidden state and rows of cells (None for an empty cell)."""

    title: str
    state: str
    rows: tuple[tuple[KeptCell | None, ...], ...]


@dataclass
class UserContent:
    """What an existing workbook holds of the user's: own sheets and extra columns by sheet."""

    sheets: list[UserSheet] = field(default_factory=list)
    columns: dict[str, ExtraColumns] = field(default_factory=dict)

    def describe(self) -> str:
        """``sheet 'My calc'; column 'comment' of Robot`` (empty when there is nothing)."""
        parts = [f"sheet {s.title!r}" for s in self.sheets]
        for extra in self.columns.values():
            parts += [f"column {shown_header(h)!r} of {extra.sheet}" for h in extra.headers]
        return "; ".join(parts)


def shown_header(cell: KeptCell) -> str:
    """A header cell's text."""
    return "" if cell.value is None else str(cell.value)


def row_key(value: object) -> str:
    """The key text of a row's first cell (numbers compare by value: ``1`` and ``1.0`` agree)."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, (int, float)):
        return repr(float(value))
    return str(value).strip()


def keyed(first_values: Iterable[object]) -> list[tuple[str, int]]:
    """``(key, occurrence)`` of every row from the rows' first values."""
    seen: dict[str, int] = {}
    keys = []
    for value in first_values:
        key = row_key(value)
        seen[key] = seen.get(key, 0) + 1
        keys.append((key, seen[key]))
    return keys


def read_user_content(path: str | os.PathLike[str]) -> UserContent:
    """The user's sheets and extra columns of the workbook at ``path`` (RoboTol's or any).

    Parameters
    ----------
    path : path-like
        An existing ``.xlsx``.

    Returns
    -------
    UserContent

    Raises
    ------
    WorkbookMergeError
        The file is not a workbook openpyxl can read.
    """
    from openpyxl import load_workbook

    shown = os.fspath(path)
    try:
        wb = load_workbook(shown, read_only=True, data_only=False)
    except Exception as exc:  # zipfile.BadZipFile, KeyError, XML errors: not a readable workbook
        raise WorkbookMergeError(f"{shown} exists and is not a workbook RoboTol can read "
                                 f"({type(exc).__name__}); nothing was written") from None
    try:
        recorded = _recorded_columns(wb)
        content = UserContent()
        for ws in wb.worksheets:
            if hasattr(ws, "reset_dimensions"):  # read-only: do not trust the stored dimension
                ws.reset_dimensions()
            if not is_robotol_sheet(ws.title):
                content.sheets.append(_user_sheet(ws))
            elif ws.title.lower() != EXACT.lower() and (not recorded or ws.title in recorded):
                extra = _extra_columns(ws, recorded.get(ws.title))
                if extra is not None:
                    content.columns[ws.title.lower()] = extra
        return content
    finally:
        wb.close()


def _recorded_columns(wb: Workbook) -> dict[str, tuple[int, list[str]]]:
    for prop in getattr(wb, "custom_doc_props", ()):
        if prop.name == COLUMNS_PROPERTY and isinstance(prop.value, str):
            try:
                doc = json.loads(prop.value)
                return {str(k): (int(v[0]), [str(h) for h in v[1]]) for k, v in doc.items()}
            except (ValueError, TypeError, IndexError, KeyError):
                return {}
    return {}


def _kept(ws: Worksheet, cell: Cell | MergedCell) -> KeptCell | None:
    value = getattr(cell, "value", None)
    if value is None or (isinstance(value, str) and not value.strip()):
        return None
    number_format = getattr(cell, "number_format", "General") or "General"
    return KeptCell(value, getattr(cell, "data_type", "s"), number_format, f"{ws.title}!{cell.coordinate}")


def _user_sheet(ws: Worksheet) -> UserSheet:
    rows = []
    for row in ws.iter_rows():
        cells = tuple(_kept(ws, c) for c in row)
        rows.append(cells)
    while rows and not any(rows[-1]):
        rows.pop()
    return UserSheet(ws.title, getattr(ws, "sheet_state", "visible") or "visible", tuple(rows))


def _is_header_cell(cell: Cell | MergedCell) -> bool:
    fill = getattr(cell, "fill", None)
    colour = getattr(getattr(fill, "fgColor", None), "rgb", None)
    return isinstance(colour, str) and colour.upper().endswith(HEADER_FILL)


def _extra_columns(ws: Worksheet, recorded: tuple[int, list[str]] | None) -> ExtraColumns | None:
    """The columns of a RoboTol sheet beyond RoboTol's headers (None when there are none)."""
    head = [list(r) for r in ws.iter_rows(min_row=1, max_row=3)]
    if recorded is not None:
        header_row, headers = recorded
        own = set(headers)
    else:  # no record: RoboTol's header cells are those in its header fill
        header_row = next((k + 1 for k, r in enumerate(head) if r and _is_header_cell(r[0])), 0)
        if not header_row:
            return None
        own = {str(c.value) for c in head[header_row - 1] if _is_header_cell(c)}
    if header_row > len(head):
        return None
    header_cells = head[header_row - 1]
    columns = [k for k, c in enumerate(header_cells)
               if c.value is not None and str(c.value).strip() and str(c.value) not in own]
    if not columns:
        return None
    extra = ExtraColumns(ws.title, [_kept(ws, header_cells[k]) for k in columns])  # type: ignore[misc]
    rows = list(ws.iter_rows(min_row=header_row + 1))
    for key, row in zip(keyed(r[0].value if r else None for r in rows), rows, strict=True):
        cells = [_kept(ws, row[k]) if k < len(row) else None for k in columns]
        if any(cells):
            extra.rows[key] = cells
    return extra


def refuse_lost(content: UserContent, target: Path, force: bool) -> None:
    """Raise :class:`WorkbookMergeError` listing the user's cells the new workbook has no place for."""
    if force:
        return
    lost = [c for extra in content.columns.values() for c in extra.lost()]
    if not lost:
        return
    listed = ", ".join(f"{c.where} ({c.value!r})" for c in lost[:LISTED_CELLS])
    more = f" and {len(lost) - LISTED_CELLS} more" if len(lost) > LISTED_CELLS else ""
    raise WorkbookMergeError(
        f"{target}: re-exporting would lose {len(lost)} cell(s) of your own columns whose rows RoboTol "
        f"no longer writes: {listed}{more}; nothing was written")


def record_columns(headers: Mapping[str, tuple[int, Sequence[str]]]) -> str:
    """The JSON text of the ``RoboTol columns`` property."""
    return json.dumps({title: [row, list(cols)] for title, (row, cols) in headers.items()},
                      separators=(",", ":"))


__all__ = ["COLUMNS_PROPERTY", "ExtraColumns", "KeptCell", "UserContent", "UserSheet", "WorkbookMergeError",
           "is_robotol_sheet", "keyed", "read_user_content", "record_columns", "refuse_lost", "row_key"]
