"""The workbook writer: a write-only openpyxl workbook with RoboTol's styles and cells.

:class:`WorkbookWriter` streams sheets (openpyxl's write-only mode, bounded
memory), writes numbers with ``repr`` precision (openpyxl's own writer keeps
only 16 significant digits), keeps text that looks like a formula as text
(quote prefix), logs the exact radians of converted cells for the hidden
``_exact`` sheet, and saves atomically (a temporary file moved into place).
Bulk rows registered with :meth:`WorkbookWriter.add_spliced_rows` are
serialised straight into the saved package. openpyxl's private parts are used
only through :mod:`robotol.core.io.excel.openpyxl_internals`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, overload

import numpy as np

from robotol.core.io.excel.merge import (
    COLUMNS_PROPERTY,
    EXTENT_PROPERTY,
    SOLVER_BASE_PROPERTY,
    ExtraColumns,
    KeptCell,
    KeptName,
    UserSheet,
    record_columns,
    record_extents,
    row_key,
)
from robotol.core.io.excel.openpyxl_internals import (
    SplicedRows,
    discard_sheets,
    set_number_text,
    sheet_part,
    splice_package,
)
from robotol.core.io.excel.schema import EXACT, FORMULA_PREFIXES, Column, safe_sheet_title
from robotol.core.io.excel.tables import Converted, Table, plain

#: The workbook's one font family (named on every styled cell: a font without a name is
#: rendered in whatever the reader picks, e.g. LibreOffice's Cambria).
FONT_NAME = "Calibri"

#: Display format of a number in a column that names none (aligned, up to 6 decimals).
DEFAULT_NUMBER_FORMAT = "0.0#####"
#: A boolean prints TRUE or FALSE in every program (LibreOffice shows a bare boolean as 1 / 0).
BOOLEAN_FORMAT = '"TRUE";"TRUE";"FALSE"'
INTEGER_FORMAT = "0"

#: Tables with more data rows than this get an AutoFilter on their header row.
AUTOFILTER_ROWS = 15

#: Column width (character units) that prints across one landscape A4 page at no less than about
#: 85 % scale: LibreOffice prints about 107 width units on a landscape page at 100 % (narrow
#: margins; measured from its PDF of robot A's workbook), a portrait page about 73.
PAGE_WIDTH = 125
#: Characters of a note line: a note wraps onto rows this wide at most (italic text is narrower).
NOTE_LINE = 150
#: A text cell longer than this many times its column width wraps (and its row grows).
WRAP_FACTOR = 1.05

#: Rows of a long table that print (its first rows: the Combinations sheet lists the worst first).
PRINTED_ROWS = 60

#: Decimals a fixed-decimal format gains for an angle shown in rad rather than degrees
#: (1 rad = 57.3°: ±0.0225° keeps its digits as ±0.000392699 rad).
RADIAN_EXTRA_DECIMALS = 3

if TYPE_CHECKING:
    from openpyxl.cell.cell import Cell
    from openpyxl.styles import Font

    from robotol.core.io.excel.openpyxl_internals import WriteOnlyWorksheet


def note_rows(note: str, width: float, rows: int | None = None) -> list[str]:
    """``note`` wrapped onto lines that print within the table's ``width`` (characters).

    ``rows`` fixes the count: the lines widen until they fit and blank lines pad them.
    """
    import textwrap

    if not note:
        return [""] * rows if rows else []
    chars = int(min(max(width, 60.0), NOTE_LINE))
    lines = textwrap.wrap(note, chars)
    while rows is not None and len(lines) > rows:
        chars += 10
        lines = textwrap.wrap(note, chars)
    return lines + [""] * ((rows or 0) - len(lines))


#: Points of one printed line of a note (11 pt text with its leading) and the padding of its cell.
NOTE_LINE_HEIGHT = 15.0
NOTE_PADDING = 4.0


def wrapped_note(note: str, widths: Sequence[float], key_columns: int = 0) -> tuple[int, float]:
    """The columns a wrapped one-row note merges over and its row height (points).

    The note spans the columns of the first printed page (a sheet wider than
    :data:`PAGE_WIDTH` prints over several, its ``key_columns`` repeated), and its
    row holds every line of the note wrapped at that width (characters), so the
    whole note prints on row 1.
    """
    import textwrap

    total = sum(widths)
    page = total
    if total > PAGE_WIDTH:  # as print_wide splits it: the key columns plus an even share
        key = sum(widths[:key_columns])
        pages = max(2, math.ceil((total - key) / max(PAGE_WIDTH - key, 1.0)))
        page = min(PAGE_WIDTH, key + (total - key) / pages)
    columns, width = 0, 0.0
    for w in widths:
        if columns and width + w > page:
            break
        columns, width = columns + 1, width + w
    lines = len(textwrap.wrap(note, max(int(width) - 2, 10))) if note else 1
    return columns, NOTE_LINE_HEIGHT * max(lines, 1) + NOTE_PADDING


def radian_format(number_format: str) -> str:
    """A degree column's fixed-decimal format with :data:`RADIAN_EXTRA_DECIMALS` more decimals.

    ``"0.000000"`` → ``"0.000000000"``, ``"0.0#####"`` → ``"0.0########"``; any other
    format (``"0"``, ``"#,##0"``, ``"0.0%"``) is kept.
    """
    match = re.fullmatch(r"0\.(0+)(#*)", number_format)
    if match is None:
        return number_format
    zeros, hashes = match.groups()
    if hashes:
        return f"0.{zeros}{hashes}{'#' * RADIAN_EXTRA_DECIMALS}"
    return f"0.{zeros}{'0' * RADIAN_EXTRA_DECIMALS}"


class WorkbookWriter:
    """A write-only openpyxl workbook with RoboTol's styles and the exact-value log.

    ``header_font``, ``header_fill``, ``header_alignment``, ``header_border`` and
    ``note_font`` are the styles of a header cell and a note cell.
    """

    def __init__(self) -> None:
        from openpyxl import Workbook
        from openpyxl.styles import Alignment, Border, Font, PatternFill, Side

        self.wb = Workbook(write_only=True)
        self.font_name = FONT_NAME
        self.header_font = Font(name=FONT_NAME, bold=True, color="FFFFFF")
        self.title_font = Font(name=FONT_NAME, bold=True, size=13)
        self.header_fill = PatternFill("solid", fgColor="305496")
        self.header_alignment = Alignment(horizontal="center", vertical="center", wrap_text=True)
        self.header_border = Border(bottom=Side(style="thin", color="000000"))
        self.note_font = Font(name=FONT_NAME, italic=True, color="595959")
        self.wrapped = Alignment(wrap_text=True, vertical="top")
        #: Column widths of every table sheet written, by title (for its print set-up).
        self.column_widths: dict[str, list[float]] = {}
        #: Printed in every sheet's page header (set by the export).
        self.project_name = ""
        self.exact: list[tuple[str, str, float, float]] = []
        self.titles: list[str] = []
        #: Bulk rows streamed into the saved package, by sheet title.
        self.spliced: dict[str, SplicedRows] = {}
        #: Values of formula cells, by sheet title and coordinate.
        self.cached: dict[str, dict[str, float]] = {}
        #: The user's columns of the workbook written over, by lower-case sheet title.
        self.user_columns: dict[str, ExtraColumns] = {}
        #: RoboTol's header row and headers of every table sheet written (``RoboTol columns``).
        self.headers_written: dict[str, tuple[int, list[str]]] = {}
        #: Width of RoboTol's own cells in every row appended, by sheet title (``RoboTol cells``).
        self.row_widths: dict[str, list[int]] = {}
        #: Spliced rows of each sheet: (first row, last row, last column), for ``RoboTol cells``.
        self.spliced_extent: dict[str, tuple[int, int, int]] = {}
        self._kept_ids: set[int] = set()
        #: What the Solver sheet and the tolerance sheet held at export (``RoboTol solver base``).
        self.solver_base: dict[str, object] | None = None
        #: Unit of the angles on the free-layout sheets (``"deg"`` or ``"rad"``; set by the export).
        self.angle_unit = "deg"
        #: ``RoboTol 0.1.0`` and the export time (ISO 8601, UTC), for the Read me sheet.
        self.written_by = "RoboTol"
        self.written_at = ""

    def create(self, title: str) -> WriteOnlyWorksheet:
        """A new sheet titled ``title`` (made a valid, unused title)."""
        title = safe_sheet_title(title, self.titles)
        self.titles.append(title)
        ws = self.wb.create_sheet(title)
        self.page_setup(ws)
        self._record_widths(ws)
        return ws

    def _record_widths(self, ws: WriteOnlyWorksheet) -> None:
        """Make ``ws.append`` note the width of RoboTol's own cells of each row (not the user's kept ones)."""
        widths = self.row_widths.setdefault(ws.title, [])
        append = ws.append
        kept = self._kept_ids

        def recording_append(row: Iterable[object]) -> None:
            cells = list(row)
            width = 0
            for k, cell in enumerate(cells, start=1):
                if cell is not None and id(cell) not in kept:
                    width = k
            widths.append(width)
            kept.difference_update(id(c) for c in cells)
            append(cells)

        ws.append = recording_append  # type: ignore[method-assign]

    def page_setup(self, ws: WriteOnlyWorksheet, *, landscape: bool = True) -> None:
        """A4, fit to one page wide, narrow margins, header (project, sheet) and footer (page)."""
        from openpyxl.worksheet.page import PageMargins
        from openpyxl.worksheet.properties import PageSetupProperties

        ws.page_setup.paperSize = 9  # A4 (Worksheet.PAPERSIZE_A4)
        ws.page_setup.orientation = "landscape" if landscape else "portrait"
        ws.page_setup.fitToWidth = 1
        ws.page_setup.fitToHeight = 0
        if ws.sheet_properties.pageSetUpPr is None:
            ws.sheet_properties.pageSetUpPr = PageSetupProperties()
        ws.sheet_properties.pageSetUpPr.fitToPage = True
        ws.page_margins = PageMargins(left=0.4, right=0.4, top=0.6, bottom=0.6, header=0.25, footer=0.25)
        ws.print_options.horizontalCentered = True
        project = self.project_name.replace("&", "&&")
        for part in (ws.oddHeader, ws.evenHeader):
            part.left.text, part.left.size, part.left.font = f"RoboTol: {project}", 9, f"{FONT_NAME},Regular"
            part.right.text, part.right.size, part.right.font = "&A", 9, f"{FONT_NAME},Bold"
        for part in (ws.oddFooter, ws.evenFooter):
            part.center.text, part.center.size, part.center.font = "Page &P of &N", 9, f"{FONT_NAME},Regular"

    def print_wide(self, ws: WriteOnlyWorksheet, width: float, key: float, key_columns: int) -> None:
        """A sheet ``width`` characters wide prints over as many pages as keep it at ≥ 85 % scale.

        Its first ``key_columns`` (``key`` characters) are repeated on each page.
        """
        from openpyxl.utils import get_column_letter

        if width <= PAGE_WIDTH:
            return
        ws.page_setup.fitToWidth = max(2, math.ceil((width - key) / max(PAGE_WIDTH - key, 1.0)))
        if key_columns:
            ws.print_title_cols = f"A:{get_column_letter(key_columns)}"

    def print_table(self, ws: WriteOnlyWorksheet, header_row: int, last_row: int, last_column: str,
                    width: float = 0.0, key_columns: int = 0) -> None:
        """Page setup of a table: header rows on every page, AutoFilter on long tables.

        A wide table (``width`` in character units) prints over several pages with its
        ``key_columns`` repeated; a long table prints its first :data:`PRINTED_ROWS` rows.
        """
        ws.print_title_rows = f"1:{header_row}"
        key = sum(self.column_widths.get(ws.title, [])[:key_columns]) if key_columns else 0.0
        self.print_wide(ws, width, key, key_columns)
        if last_row - header_row > AUTOFILTER_ROWS:
            ws.auto_filter.ref = f"A{header_row}:{last_column}{last_row}"
        # Always a print area of the table's own columns: text running over from a cell (a long
        # note) then never shrinks the printed scale.
        ws.print_area = f"A1:{last_column}{header_row + min(PRINTED_ROWS, max(last_row - header_row, 1))}"

    # ---- cells

    def number(self, ws: WriteOnlyWorksheet, value: float | int, number_format: str | None = None,
               ) -> Cell:
        """A numeric cell written with full precision (``repr``), not openpyxl's 16 digits."""
        from openpyxl.cell import WriteOnlyCell

        cell = WriteOnlyCell(ws, value=value)
        if number_format:
            cell.number_format = number_format
        if isinstance(value, float):
            if not math.isfinite(value):
                raise ValueError(f"sheet {ws.title!r}: cannot write the non-finite number {value}")
            set_number_text(cell, repr(value))  # openpyxl writes "%.16g"; repr round-trips exactly
        elif not isinstance(value, bool):
            set_number_text(cell, str(int(value)))
        return cell

    def boolean(self, ws: WriteOnlyWorksheet, value: bool) -> Cell:
        """A boolean cell that prints TRUE / FALSE (:data:`BOOLEAN_FORMAT`)."""
        from openpyxl.cell import WriteOnlyCell

        cell = WriteOnlyCell(ws, value=value)
        cell.number_format = BOOLEAN_FORMAT
        return cell

    def number_style(self, title: str, number_format: str, angular: bool = False) -> int:
        """The cell style index (``s=``) of ``number_format`` for cells streamed into sheet ``title``.

        An angle's format gains digits on a radian sheet (:func:`radian_format`).
        """
        from openpyxl.cell import WriteOnlyCell

        if angular and self.angle_unit == "rad":
            number_format = radian_format(number_format)
        cell = WriteOnlyCell(self.wb[title])
        cell.number_format = number_format
        return int(cell.style_id)

    def text(self, ws: WriteOnlyWorksheet, value: str, font: Font | None = None) -> Cell:
        """A text cell; text that looks like a formula stays text (quote prefix)."""
        from openpyxl.cell import WriteOnlyCell

        cell = WriteOnlyCell(ws)
        cell.value = value  # validates characters; "=…" would be typed as a formula
        cell.data_type = "s"
        if value.startswith(FORMULA_PREFIXES):
            cell.quotePrefix = True
        if font is not None:
            cell.font = font
        return cell

    def header(self, ws: WriteOnlyWorksheet, text: str) -> Cell:
        """A header cell (bold white on blue, centred, wrapped)."""
        cell = self.text(ws, text)
        cell.font = self.header_font
        cell.fill = self.header_fill
        cell.alignment = self.header_alignment
        cell.border = self.header_border
        return cell

    @overload
    def value_cell(self, ws: WriteOnlyWorksheet, value: Converted | float | str, column: Column | None,
                   coordinate: Callable[[], str] | None) -> Cell: ...

    @overload
    def value_cell(self, ws: WriteOnlyWorksheet, value: object, column: Column | None,
                   coordinate: Callable[[], str] | None) -> Cell | None: ...

    def value_cell(self, ws: WriteOnlyWorksheet, value: object, column: Column | None,
                   coordinate: Callable[[], str] | None) -> Cell | None:
        """The cell of ``value`` in ``column``'s number format.

        A :class:`Converted` value shows its display value and, when
        ``coordinate`` is given and the display loses bits, logs the exact value
        at ``coordinate()`` for the ``_exact`` sheet.
        """
        if value is None:
            return None
        fmt = column.number_format if column is not None else None
        numeric = isinstance(value, (int, float, np.number, Converted)) and not isinstance(value, bool)
        if fmt is None and numeric:
            floating = isinstance(value, (float, np.floating, Converted))
            fmt = DEFAULT_NUMBER_FORMAT if floating else INTEGER_FORMAT
        if isinstance(value, Converted):
            if value.factor == 1.0 and fmt is not None:  # an angle shown in rad: ~57x smaller numbers
                fmt = radian_format(fmt)
            # Logged when the display loses bits, or when a 15-digit re-save would change it.
            lossy = value.shown * value.factor != value.exact or float(f"{value.shown:.15g}") != value.shown
            if coordinate is not None and lossy:
                self.exact.append((ws.title, coordinate(), value.shown, value.exact))
            return self.number(ws, value.shown, fmt)
        if isinstance(value, (bool, np.bool_)):
            return self.boolean(ws, bool(value))
        if isinstance(value, (int, float, np.integer, np.floating)):
            return self.number(ws, value.item() if isinstance(value, np.generic) else value, fmt)
        return self.text(ws, str(value))

    # ---- sheets

    def write_table(self, table: Table, outside_rows: int | None = None) -> tuple[str, int]:
        """Stream one table into a new sheet; returns (sheet title, data rows written)."""
        from openpyxl.formatting.rule import FormulaRule
        from openpyxl.styles import PatternFill
        from openpyxl.utils import get_column_letter
        from openpyxl.worksheet.datavalidation import DataValidation

        ws = self.create(table.name)
        self.column_widths[ws.title] = [c.width for c in table.columns]
        for k, column in enumerate(table.columns, start=1):
            ws.column_dimensions[get_column_letter(k)].width = column.width
        # One note row: readers (and the designer's own formulas) find the header on row 2. A
        # table sets ``note_rows`` to wrap a long note onto more rows within its printed width.
        note_lines = note_rows(table.note, sum(c.width for c in table.columns), table.note_rows) \
            if table.note_rows else ([table.note] if table.note else [])
        header_row = len(note_lines) + 1
        ws.freeze_panes = f"{get_column_letter(table.freeze_columns + 1)}{header_row + 1}"
        if table.note_wrapped and len(note_lines) == 1:
            widths = [c.width for c in table.columns]
            columns, height = wrapped_note(table.note, widths, table.freeze_columns)
            note_cell = self.text(ws, table.note, self.note_font)
            note_cell.alignment = self.wrapped
            ws.row_dimensions[1].height = height
            if columns > 1:
                ws.merged_cells.add(f"A1:{get_column_letter(columns)}1")
            ws.append([note_cell])
            note_lines = []
        for line in note_lines:
            ws.append([self.text(ws, line, self.note_font) if line else None])
        ws.row_dimensions[header_row].height = 30  # two lines of a wrapped header
        extra = self.user_columns.get(ws.title.lower())
        headers = table.headers
        self.headers_written[ws.title] = (header_row, headers)
        ws.append([self.header(ws, h) for h in headers]
                  + ([self.kept_cell(ws, h) for h in extra.headers] if extra is not None else []))
        letters = [get_column_letter(k) for k in range(1, len(table.columns) + 1)]
        row_number = header_row
        seen: dict[str, int] = {}

        def coordinate_at(k: int, r: int) -> Callable[[], str]:
            """The A1 reference of column ``k``, row ``r``, made only when a value needs it."""
            return lambda: f"{letters[k]}{r}"

        for row in table.rows:
            row_number += 1
            cells: list[Cell | None] = []
            lines = 1
            for k, value in enumerate(row):
                value_column = table.columns[k] if k < len(table.columns) else None
                coordinate = coordinate_at(k, row_number) if table.importable else None
                cell = self.value_cell(ws, value, value_column if table.styled else None, coordinate)
                if cell is not None and isinstance(value, str) and value_column is not None \
                        and len(value) > WRAP_FACTOR * value_column.width:
                    cell.alignment = self.wrapped      # a long text wraps inside its column
                    lines = max(lines, math.ceil(len(value) / max(value_column.width - 1, 1)))
                cells.append(cell)
            if lines > 1:
                ws.row_dimensions[row_number].height = 15 * lines
            if extra is not None:  # the user's columns, on the row of the same key
                key = row_key(plain(row[0]) if len(row) else None)
                seen[key] = seen.get(key, 0) + 1
                cells += [None] * (len(table.columns) - len(cells))
                kept = extra.cells_for((key, seen[key]))
                cells += [None if c is None else self.kept_cell(ws, c) for c in kept]
            ws.append(cells)
        last = max(row_number, header_row + 1)
        self.print_table(ws, header_row, row_number if outside_rows is None else header_row + outside_rows,
                         letters[-1], sum(c.width for c in table.columns), table.freeze_columns)
        for k, choices in table.validations.items():
            dv = DataValidation(type="list", formula1='"' + ",".join(choices) + '"', allow_blank=True,
                                showErrorMessage=True, errorTitle="RoboTol",
                                error=f"choose one of: {', '.join(choices)}")
            dv.add(f"{letters[k]}{header_row + 1}:{letters[k]}{max(last, header_row + 200)}")
            ws.data_validations.append(dv)
        last_flagged = row_number if outside_rows is None else header_row + outside_rows
        if table.outside_column is not None and last_flagged > header_row:
            flag = letters[table.outside_column]
            ws.conditional_formatting.add(
                f"A{header_row + 1}:{letters[-1]}{last_flagged}",
                FormulaRule(formula=[f"${flag}{header_row + 1}=TRUE"],
                            fill=PatternFill("solid", fgColor="F8CBAD", bgColor="F8CBAD")))
        return ws.title, row_number - header_row

    def kept_cell(self, ws: WriteOnlyWorksheet, kept: KeptCell) -> Cell:
        """A cell of the user's, written back as it was: a formula stays a formula, text stays text."""
        from openpyxl.cell import WriteOnlyCell

        value = kept.value
        fmt = None if kept.number_format == "General" else kept.number_format
        if isinstance(value, float) and not isinstance(value, bool):
            return self._mark_kept(ws, self.number(ws, value, fmt), kept)
        if kept.data_type != "f" and isinstance(value, str):
            return self._mark_kept(ws, self.text(ws, value), kept)
        cell = WriteOnlyCell(ws, value)
        if fmt is not None:
            cell.number_format = fmt
        return self._mark_kept(ws, cell, kept)

    def _mark_kept(self, ws: WriteOnlyWorksheet, cell: Cell, kept: KeptCell) -> Cell:
        """Note ``cell`` as the user's (not RoboTol's) and give it the user's comment back."""
        if kept.comment is not None:
            from openpyxl.comments import Comment

            cell.comment = Comment(kept.comment[0], kept.comment[1] or "")
        self._kept_ids.add(id(cell))
        return cell

    def record_headers(self) -> None:
        """Record RoboTol's headers of every table sheet in the ``RoboTol columns`` property."""
        from openpyxl.packaging.custom import StringProperty

        prop = StringProperty(name=COLUMNS_PROPERTY, value=record_columns(self.headers_written))
        self.wb.custom_doc_props.append(prop)  # type: ignore[attr-defined]
        extent = StringProperty(name=EXTENT_PROPERTY,
                                value=record_extents(self.row_widths, self.spliced_extent))
        self.wb.custom_doc_props.append(extent)  # type: ignore[attr-defined]
        if self.solver_base is not None:
            import json

            base = StringProperty(name=SOLVER_BASE_PROPERTY,
                                  value=json.dumps(self.solver_base, separators=(",", ":")))
            self.wb.custom_doc_props.append(base)  # type: ignore[attr-defined]

    def write_user_sheets(self, sheets: Sequence[UserSheet]) -> list[str]:
        """The user's own sheets of the workbook written over, after RoboTol's; returns their titles."""
        titles = []
        for sheet in sheets:
            title = safe_sheet_title(sheet.title, self.titles)
            self.titles.append(title)
            ws = self.wb.create_sheet(title)
            ws.sheet_state = sheet.state
            for row in sheet.rows:
                cells = [None if c is None else self.kept_cell(ws, c) for c in row]
                ws.append(cells)
                self._kept_ids.difference_update(id(c) for c in cells)
            titles.append(title)
        return titles

    def write_user_names(self, names: Sequence[KeptName]) -> None:
        """The user's defined names of the workbook written over (global, or local to a user sheet)."""
        from openpyxl.workbook.defined_name import DefinedName

        for kept in names:
            name = DefinedName(kept.name, attr_text=kept.text, hidden=kept.hidden or None)
            if kept.sheet is None:
                self.wb.defined_names[kept.name] = name
            elif kept.sheet in self.wb.sheetnames:
                self.wb[kept.sheet].defined_names[kept.name] = name

    def add_spliced_rows(self, title: str, rows: Callable[[], Iterator[str]], last_row: int,
                         last_column: str) -> None:
        """Stream ``rows()`` (``<row>`` XML blocks) into sheet ``title`` when the workbook is saved.

        They follow the rows appended to it; ``last_row`` and ``last_column``
        bound its cells.
        """
        from openpyxl.utils import column_index_from_string

        self.spliced[title] = (rows, last_row, last_column)
        first = len(self.row_widths.get(title, ())) + 1
        self.spliced_extent[title] = (first, last_row, column_index_from_string(last_column))

    def add_cached_values(self, title: str, values: dict[str, float]) -> None:
        """Give the formula cells of sheet ``title`` these values (by coordinate) in the saved file."""
        self.cached.setdefault(title, {}).update(values)

    def write_exact(self) -> None:
        """The hidden ``_exact`` sheet: sheet, cell, shown value and exact value of converted cells."""
        ws = self.create(EXACT)
        ws.sheet_state = "hidden"
        ws.append(["sheet", "cell", "shown", "exact"])
        for sheet, cell, shown, exact in self.exact:
            # The exact value as text: a spreadsheet program's re-save rounds numbers to 15 digits.
            ws.append([sheet, cell, self.number(ws, shown), self.text(ws, repr(float(exact)))])

    def save(self, tmp: Path) -> None:
        """Write the workbook to ``tmp`` (a temporary path of :func:`.atomic_file.replacing`).

        With spliced sheets openpyxl first writes ``tmp.raw``, a name the atomic writer
        removes with ``tmp`` itself.
        """
        if not self.spliced and not self.cached:
            self.wb.save(tmp)
            return
        raw = tmp.with_name(tmp.name + ".raw")
        self.wb.save(raw)
        parts = {sheet_part(self.wb[title]): rows for title, rows in self.spliced.items()}
        cached = {sheet_part(self.wb[title]): values for title, values in self.cached.items()}
        splice_package(raw, tmp, parts, cached)
        raw.unlink()

    def discard(self) -> None:
        """Close and delete the sheets' temporary files after a failure."""
        discard_sheets(self.wb)
