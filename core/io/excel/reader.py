"""The workbook reader's cells: found by header, read as numbers, text, choices, with every error collected.

:class:`WorkbookReader` wraps an openpyxl read-only workbook. It finds a sheet's
header row by label (any column order, units in brackets), reads cells as
numbers (also text with a decimal comma), whole numbers, text, choices and
booleans, refuses formulas and error values, and collects every problem as
``Sheet!A1: problem`` so one :class:`robotol.core.io.excel.schema.WorkbookError`
lists them all. The sheets are read by :mod:`robotol.core.io.excel.read_robots`,
:mod:`robotol.core.io.excel.read_settings` and :mod:`robotol.core.io.excel.solver_sheet`.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypeVar

from robotol.core.io.excel.openpyxl_internals import failure_words, part_size, worksheet_part
from robotol.core.io.excel.schema import (
    EXACT,
    PARAMETER_KIND,
    HeaderUnit,
    UnitKind,
    WorkbookError,
    normalise_label,
    parse_unit,
    split_header,
)
from robotol.core.model import Tolerance
from robotol.core.progress import Cancelled, ProgressCallback, report

if TYPE_CHECKING:
    from openpyxl.workbook.workbook import Workbook
    from openpyxl.worksheet.worksheet import Worksheet

#: One of the texts a choice cell accepts (a ``Literal`` type keeps its values).
Choice = TypeVar("Choice", bound=str)

#: Rows searched for a sheet's header row (another program may put a title above it).
HEADER_SEARCH_ROWS = 20
#: Errors listed in one message before "… and N more".
MAX_LISTED_ERRORS = 12
#: Rows read from one sheet: every sheet RoboTol imports is far shorter (the survey poses
#: of all robots at most), and the Combinations sheets are never read.
MAX_SHEET_ROWS = 200_000
#: Unpacked bytes of one worksheet RoboTol reads (the Poses sheet of 64 joints × 10,000 poses
#: is about 30 MB); larger sheets (a Combinations sheet) may be in the file but are not read.
MAX_READ_SHEET_BYTES = 64 * 2**20
#: Seconds a whole import may take before it is refused (a hostile file can be slow to parse).
IMPORT_TIME_LIMIT = 120.0
#: Rows between two looks at the clock and the progress callback.
ROWS_PER_TICK = 500

_BOOLEAN_FORMULAS = {"=TRUE()": True, "=FALSE()": False}
_DECIMAL_COMMA = re.compile(r"^[+-]?\d*,\d+(?:[eE][+-]?\d+)?$")


class ReadAborted(Exception):
    """Stop reading: errors have been collected."""


@dataclass
class ReadCell:
    """One cell read: where it is, its value and openpyxl's data type.

    ``formula`` is the formula of a cell read through its cached value.
    """

    sheet: str
    coordinate: str
    value: Any
    data_type: str
    formula: str | None = None

    @property
    def where(self) -> str:
        """The cell's reference ``Sheet!A1``, for error messages."""
        return f"{self.sheet}!{self.coordinate}"

    @property
    def empty(self) -> bool:
        """True for a blank cell or one holding only whitespace."""
        return self.value is None or (isinstance(self.value, str) and not self.value.strip())


@dataclass
class HeaderColumn:
    """A column found by its header: index (from 0), header text, label, unit text, header cell."""

    index: int
    header: str
    label: str
    unit: str | None
    coordinate: str


@dataclass
class SheetTable:
    """The non-empty rows under a sheet's header row, with the columns by label."""

    sheet: str
    header_row: int
    columns: dict[str, HeaderColumn]
    rows: list[tuple[int, list[ReadCell]]] = field(default_factory=list)

    def cell(self, row: list[ReadCell], label: str) -> ReadCell | None:
        """The cell of ``row`` in the column labelled ``label`` (None if there is none)."""
        column = self.columns.get(label)
        if column is None or column.index >= len(row):
            return None
        return row[column.index]


class WorkbookReader:
    """Reads cells of an openpyxl workbook opened read-only; collects errors as ``where: problem``."""

    def __init__(self, workbook: Workbook, source: str, *, time_limit: float = IMPORT_TIME_LIMIT,
                 progress: ProgressCallback | None = None, cached: Workbook | None = None) -> None:
        self.wb = workbook
        #: The same workbook opened with ``data_only=True``: the values a spreadsheet program
        #: saved for its formula cells (None: formulas are refused).
        self.cached = cached
        self.source = source
        self.errors: list[str] = []
        self.sheets = {normalise_label(name): name for name in workbook.sheetnames}
        self.exact: dict[tuple[str, str], tuple[float, float]] = {}
        #: Where each tolerance was read, by (robot name, parameter id): ``Robot!H3:I3``.
        self.tolerance_cells: dict[tuple[str, str], str] = {}
        self._deadline = time.monotonic() + time_limit
        self._time_limit = time_limit
        self._progress = progress
        self._rows_read = 0

    # ---- errors

    def error(self, where: str, problem: str) -> None:
        """Collect ``where: problem``; :meth:`raise_if_errors` reports them together."""
        self.errors.append(f"{where}: {problem}")

    def raise_if_errors(self) -> None:
        """Raise one :class:`WorkbookError` listing the errors collected so far, if any."""
        if self.errors:
            listed = self.errors[:MAX_LISTED_ERRORS]
            more = len(self.errors) - len(listed)
            text = "\n  ".join(listed) + (f"\n  … and {more} more" if more > 0 else "")
            head = "cannot import the workbook" if len(self.errors) > 1 else "cannot import"
            if len(self.errors) == 1:
                raise WorkbookError(f"{self.source}: {listed[0]}")
            raise WorkbookError(f"{self.source}: {head} ({len(self.errors)} problems):\n  {text}")

    # ---- sheets and tables

    def has_sheet(self, name: str) -> bool:
        """True if the workbook has sheet ``name`` (case and spacing ignored)."""
        return normalise_label(name) in self.sheets

    def rows(self, name: str) -> Iterator[tuple[int, list[ReadCell]]]:
        """Every row of sheet ``name`` as ``(row number from 1, cells)``.

        Formulas are never evaluated: a formula cell reads as the value the spreadsheet
        program that saved the file computed for it (its cached value); one without a
        cached value keeps its formula, which :meth:`checked` refuses.
        """
        title = self.sheets[normalise_label(name)]
        ws = self.wb[title]
        part = worksheet_part(ws)
        size = part_size(self.wb, part) if part is not None else None
        if size is not None and size > MAX_READ_SHEET_BYTES:
            raise WorkbookError(f"{self.source}: sheet {title!r} ({part}) unpacks to "
                                f"{size / 1e6:,.0f} MB, more than the "
                                f"{MAX_READ_SHEET_BYTES / 1e6:,.0f} MB RoboTol reads from one sheet")
        last = "its first cell"
        try:
            for r, cells in self._rows(ws, title):
                last = f"cell {cells[-1].coordinate}" if cells else f"row {r}"
                yield r, cells
        except (ReadAborted, WorkbookError, Cancelled):
            raise
        except Exception as exc:  # noqa: BLE001 - openpyxl parses lazily: a damaged part fails here
            where = f"sheet {title!r}" + (f" ({part})" if part else "")
            raise WorkbookError(f"{self.source}: {where}, after {last}: {failure_words(exc)}") from None

    def _rows(self, ws: Worksheet, title: str) -> Iterator[tuple[int, list[ReadCell]]]:
        from openpyxl.utils import get_column_letter

        if hasattr(ws, "reset_dimensions"):
            ws.reset_dimensions()  # another program's dimension record may be wrong
        cached_rows: Iterator[Sequence[object]] = iter(())
        if self.cached is not None:
            cached_ws = self.cached[title]
            if hasattr(cached_ws, "reset_dimensions"):
                cached_ws.reset_dimensions()
            cached_rows = cached_ws.iter_rows()
        for r, raw in enumerate(ws.iter_rows(), start=1):
            self._tick(title, r)
            cached_raw = next(cached_rows, ())
            cells = []
            for c, cell in enumerate(raw, start=1):
                value, data_type = getattr(cell, "value", None), getattr(cell, "data_type", "n")
                formula = None
                if data_type == "f" and isinstance(value, str) and value.upper() in _BOOLEAN_FORMULAS:
                    # LibreOffice saves a boolean as the constant formula =TRUE() / =FALSE():
                    # a literal, read as such (nothing is evaluated).
                    value, data_type = _BOOLEAN_FORMULAS[value.upper()], "b"
                elif data_type == "f":
                    formula = str(value)
                    saved = cached_raw[c - 1] if c - 1 < len(cached_raw) else None
                    saved_value = getattr(saved, "value", None)
                    if saved_value is not None:
                        value, data_type = saved_value, getattr(saved, "data_type", "n")
                cells.append(ReadCell(title, f"{get_column_letter(c)}{r}", value, data_type, formula))
            yield r, cells

    def _tick(self, title: str, row: int) -> None:
        """Bound a sheet's rows and the import's time; report progress (rows read, open-ended)."""
        if row > MAX_SHEET_ROWS:
            self.error(title, f"more than {MAX_SHEET_ROWS:,} rows; RoboTol imports at most that many "
                              "from one sheet")
            raise ReadAborted
        self._rows_read += 1
        if row > 1 and self._rows_read % ROWS_PER_TICK:
            return  # look at the clock at each sheet's first row and every ROWS_PER_TICK rows
        if time.monotonic() > self._deadline:
            self.error(title, f"reading took longer than {self._time_limit:g} s at row {row:,}; "
                              "the workbook is too large or damaged")
            raise ReadAborted
        # The total is unknown until the end: report rows against the row cap.
        report(self._progress, min(self._rows_read, MAX_SHEET_ROWS - 1), MAX_SHEET_ROWS)

    def table(self, name: str, required: Sequence[str], *, required_sheet: bool = True) -> SheetTable | None:
        """The rows under a sheet's header row, with columns found by label."""
        if not self.has_sheet(name):
            if required_sheet:
                self.error(name, f"the workbook has no sheet {name!r} (sheets: "
                                 f"{', '.join(self.wb.sheetnames)})")
                raise ReadAborted
            return None
        title = self.sheets[normalise_label(name)]
        table: SheetTable | None = None
        for r, cells in self.rows(name):
            if table is None:
                labels: dict[str, HeaderColumn] = {}
                repeated = []
                for k, cell in enumerate(cells):
                    if isinstance(cell.value, str) and cell.value.strip():
                        label, unit = split_header(cell.value)
                        if label in labels:
                            repeated.append((labels[label].coordinate, cell.coordinate, label))
                            continue
                        labels[label] = HeaderColumn(k, cell.value.strip(), label, unit, cell.coordinate)
                if all(req in labels for req in required):
                    for first, again, label in repeated:
                        self.error(f"{title}!{again}", f"column {label!r} appears twice (also "
                                                       f"{title}!{first}); keep one of them")
                    table = SheetTable(title, r, labels)
                elif r >= HEADER_SEARCH_ROWS:
                    break
                continue
            if any(not c.empty for c in cells):
                table.rows.append((r, cells))
        if table is None:
            self.error(title, "found no header row with the columns "
                              f"{', '.join(repr(x) for x in required)} in its first "
                              f"{HEADER_SEARCH_ROWS} rows")
            raise ReadAborted
        return table

    def unit(self, table: SheetTable, label: str, kind: UnitKind) -> HeaderUnit | None:
        """The unit in column ``label``'s header (None without one; an error if not a ``kind`` unit)."""
        column = table.columns.get(label)
        if column is None:
            return None
        try:
            return parse_unit(column.unit, kind)
        except ValueError as exc:
            self.error(f"{table.sheet}!{column.coordinate}", f"header {column.header!r} {exc}")
            return None

    # ---- cell values

    def checked(self, cell: ReadCell) -> bool:
        """False (and an error) for a formula or an error value in a cell that is read."""
        if cell.data_type == "f":
            self.error(cell.where, f"holds a formula ({cell.value}) with no value computed for it "
                                   "(RoboTol never evaluates formulas): save the workbook in Excel or "
                                   "LibreOffice first, or enter the value itself")
            return False
        if cell.data_type == "e":
            computed = f" (computed by {cell.formula})" if cell.formula else ""
            self.error(cell.where, f"holds the error value {cell.value}{computed}")
            return False
        return True

    def number(self, cell: ReadCell | None, what: str, *, required: bool = True,
               factor: float = 1.0) -> float | None:
        """The finite number in ``cell`` times ``factor`` (to mm, rad), else None and an error.

        An empty cell that is not ``required`` is None without an error.
        """
        if cell is None or cell.empty:
            if required:
                where = cell.where if cell is not None else what
                self.error(where, f"{what} is empty: a number is needed")
            return None
        if not self.checked(cell):
            return None
        value = cell.value
        if isinstance(value, bool):
            self.error(cell.where, f"{what} must be a number, got {value}")
            return None
        if isinstance(value, (int, float)):
            number = float(value)
        else:
            text = str(value).strip().replace("\u2212", "-").replace("\u00a0", "").replace(" ", "")
            if _DECIMAL_COMMA.match(text):
                text = text.replace(",", ".")
            try:
                number = float(text)
            except ValueError:
                self.error(cell.where, f"{what} must be a number, got {shown(value)}")
                return None
        if not math.isfinite(number):
            self.error(cell.where, f"{what} must be finite, got {shown(value)}")
            return None
        exact = self.exact.get((cell.sheet.lower(), cell.coordinate))
        if exact is not None and same_to_15_digits(exact[0], number) and agrees(exact[0] * factor, exact[1]):
            return exact[1]  # an unedited converted cell, in the unit it was written in
        return number * factor if factor != 1.0 else number

    def integer(self, cell: ReadCell | None, what: str, *, required: bool = True) -> int | None:
        """The whole number in ``cell``, or None and an error."""
        number = self.number(cell, what, required=required)
        if number is None:
            return None
        if number != int(number):
            assert cell is not None
            self.error(cell.where, f"{what} must be a whole number, got {shown(cell.value)}")
            return None
        return int(number)

    def text(self, cell: ReadCell | None, what: str, *, required: bool = True) -> str | None:
        """The text of ``cell`` (None and, if ``required``, an error when empty)."""
        if cell is None or cell.empty:
            if required:
                self.error(cell.where if cell is not None else what, f"{what} is empty")
            return None
        if not self.checked(cell):
            return None
        value = cell.value
        if isinstance(value, float) and value.is_integer():
            return str(int(value))
        return str(value)

    def choice(self, cell: ReadCell | None, what: str, choices: Sequence[Choice], default: Choice) -> Choice:
        """The entry of ``choices`` that ``cell`` names (any case); ``default`` if empty or unknown."""
        text = self.text(cell, what, required=False)
        if text is None:
            return default
        key = text.strip().lower()
        if key not in choices:
            assert cell is not None
            self.error(cell.where, f"{what} must be one of {', '.join(choices)}, got {text!r}")
            return default
        return choices[choices.index(key)]

    def boolean(self, cell: ReadCell | None, what: str) -> bool | None:
        """TRUE / FALSE (also 1 / 0, yes / no) in ``cell``; None when empty or unreadable."""
        if cell is None or cell.empty:
            return None
        if not self.checked(cell):
            return None
        value = cell.value
        if isinstance(value, bool):
            return value
        if isinstance(value, (int, float)) and value in (0, 1):
            return bool(value)
        key = str(value).strip().lower()
        if key in ("true", "yes", "1", "wahr", "vrai"):
            return True
        if key in ("false", "no", "0", "falsch", "faux"):
            return False
        self.error(cell.where, f"{what} must be TRUE or FALSE, got {shown(value)}")
        return None

    def factor(self, unit: HeaderUnit | None, kind: str, cell: ReadCell, column: str) -> float:
        """Conversion factor of a cell: ``kind`` is 'angle' or 'length'."""
        if unit is None:
            return 1.0
        value = unit.angle if kind == "angle" else unit.length
        if value is None:
            self.error(cell.where, f"column {column!r} has the unit [{unit.text}], which names no "
                                   f"{'angle' if kind == 'angle' else 'length'} unit for this row")
            return 1.0
        return value

    # ---- the exact values of converted cells

    def read_exact(self) -> None:
        """Read the hidden ``_exact`` sheet: the exact values behind rounded, converted cells."""
        if not self.has_sheet(EXACT):
            return
        for _, cells in self.rows(EXACT):
            if len(cells) < 4:
                continue
            sheet, coordinate, shown, exact = (c.value for c in cells[:4])
            if isinstance(exact, str):  # written as text (repr), so a re-save cannot round it
                try:
                    exact = float(exact)
                except ValueError:
                    continue
            if (isinstance(sheet, str) and isinstance(coordinate, str)
                    and isinstance(shown, (int, float)) and isinstance(exact, (int, float))
                    and not isinstance(shown, bool) and not isinstance(exact, bool)
                    and math.isfinite(exact)):
                self.exact[(sheet.lower(), coordinate.upper())] = (float(shown), float(exact))


def read_tolerance_columns(reader: WorkbookReader, table: SheetTable, row: list[ReadCell],
                           names: Sequence[str], robot: str, number: int,
                           value: Callable[..., float | None]) -> dict[str, Tolerance]:
    """The ``NAME lower`` / ``NAME upper`` deviation columns of one joint row (mm, rad).

    The one reader of tolerance columns (the Robot and the Chain robot sheets): ``value(label,
    kind, default=None)`` reads a cell in the sheet's unit; each problem is collected naming the
    cells (``Robot!N5:O5``) and the robot's joint; a parameter without either cell has none.
    """
    tolerances: dict[str, Tolerance] = {}
    for pname in names:
        kind = PARAMETER_KIND[pname]
        lower = value(f"{pname} lower", kind, default=None)
        upper = value(f"{pname} upper", kind, default=None)
        if lower is None and upper is None:
            continue
        cells = [table.cell(row, f"{pname} {s}") for s in ("lower", "upper")]
        present = [c for c in cells if c is not None]
        span = present[0].where + "".join(f":{c.coordinate}" for c in present[1:])
        if lower is None or upper is None:
            if any(c is None or c.empty for c in cells):  # not a bad cell: that one is reported
                reader.error(span, f"robot {robot!r} joint {number}: {pname} tolerance needs both "
                                   "the lower and the upper deviation")
            continue
        if lower > upper and len(present) == 2:  # in the sheet's units, not mm/rad
            reader.error(span, f"robot {robot!r} joint {number}: {pname} tolerance lower deviation "
                               f"{shown(present[0].value)} exceeds upper deviation "
                               f"{shown(present[1].value)}")
            continue
        try:
            tolerances[pname] = Tolerance(lower, upper)
            reader.tolerance_cells[(robot, f"{pname}{number}")] = span
        except ValueError as exc:
            reader.error(span, f"robot {robot!r} joint {number}: {pname} {exc}")
    return tolerances


def shown(value: object) -> str:
    """A cell's value as a message shows it: text quoted, a date as ``2024-01-05``, a number as is."""
    import datetime as dt

    if isinstance(value, dt.datetime):
        return value.date().isoformat() if value.time() == dt.time() else value.isoformat(sep=" ")
    if isinstance(value, (dt.date, dt.time, dt.timedelta)):
        return str(value) if isinstance(value, dt.timedelta) else value.isoformat()
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


def agrees(converted: float, exact: float) -> bool:
    """True if a shown value times its header's factor is the exact value logged for it.

    The log's exact value belongs to the unit the cell was written in; a header whose
    unit was changed since (``[°]`` to ``[rad]``) no longer agrees, and the cell is read as shown.
    """
    return abs(converted - exact) <= 1e-9 * max(abs(converted), abs(exact))


def same_to_15_digits(written: float, read: float) -> bool:
    """True if ``read`` is ``written`` or its rewrite with 15 significant digits.

    That is how LibreOffice and Excel save a double: such a cell still shows what RoboTol
    wrote, unedited.
    """
    return read == written or f"{read:.15g}" == f"{written:.15g}"
