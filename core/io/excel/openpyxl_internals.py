"""Every use of openpyxl's private parts, in one place (verified with openpyxl 3.1).

The workbook writer needs three things openpyxl's public API does not give:

* **full-precision numbers**: openpyxl's cell writer serialises a float with
  ``"%.16g"``, which loses the last bit of some doubles; :func:`set_number_text`
  puts the ``repr`` text into the cell's private ``_value``, which the writer
  copies verbatim into ``<v>``;
* **streamed bulk rows**: :func:`splice_rows` copies a saved package and writes
  pre-serialised ``<row>`` elements into a worksheet part's ``<sheetData>``,
  relying on the shape of openpyxl's write-only output (one ``</sheetData>``, an
  optional self-closing ``<dimension>``, an optional ``</sheetPr>``) and on
  :func:`sheet_part` (``ws.path`` after the save) naming the part;
* **cached values of formulas**: openpyxl writes a formula cell as ``<f>…</f>`` with an empty
  ``<v/>``; :func:`splice_package` fills ``<v>`` with the value RoboTol computed, so previewers,
  pandas and ``data_only`` readers see numbers (Excel and LibreOffice still recalculate on load:
  openpyxl sets ``fullCalcOnLoad``). A coordinate it cannot find is an error, never skipped;
* **clean-up after a failure**: :func:`discard_sheets` closes and deletes the
  temporary files of write-only sheets (``ws._rows``, ``ws._writer``);
* **temporary files a kill can leave**: write-only sheets buffer their rows in files that
  ``openpyxl.worksheet._writer.create_temporary_file`` makes in the system's temporary
  folder, where a SIGKILL strands them; :func:`temporary_files_beside` makes them beside
  the atomic writer's temporary file instead, named after it, so they are removed with it
  and swept after a kill like it.

``tests/core/test_excel_openpyxl_internals.py`` pins each of these behaviours, so an
openpyxl upgrade that changes them fails there first.
"""

from __future__ import annotations

import contextlib
import itertools
import re
import zipfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import IO, TYPE_CHECKING

if TYPE_CHECKING:
    from typing import Literal

    from openpyxl import Workbook
    from openpyxl.cell.cell import Cell
    from openpyxl.formatting.formatting import ConditionalFormattingList
    from openpyxl.workbook.child import _WorkbookChild
    from openpyxl.workbook.defined_name import DefinedNameDict
    from openpyxl.worksheet._write_only import WriteOnlyWorksheet as _WriteOnlyWorksheet
    from openpyxl.worksheet.cell_range import MultiCellRange
    from openpyxl.worksheet.datavalidation import DataValidationList
    from openpyxl.worksheet.dimensions import ColumnDimension, DimensionHolder, RowDimension
    from openpyxl.worksheet.filters import AutoFilter
    from openpyxl.worksheet.header_footer import HeaderFooterItem
    from openpyxl.worksheet.page import PageMargins, PrintOptions, PrintPageSetup
    from openpyxl.worksheet.properties import WorksheetProperties

    class WriteOnlyWorksheet(_WriteOnlyWorksheet):
        """openpyxl's write-only sheet, for type checkers, with the attributes RoboTol uses.

        Its ``__init__`` sets them through ``Worksheet._setup``; types-openpyxl
        leaves them out of its stub.
        """

        column_dimensions: DimensionHolder[str, ColumnDimension]
        row_dimensions: DimensionHolder[int, RowDimension]
        data_validations: DataValidationList
        conditional_formatting: ConditionalFormattingList
        sheet_state: Literal["visible", "hidden", "veryHidden"]
        page_setup: PrintPageSetup
        sheet_properties: WorksheetProperties
        page_margins: PageMargins
        print_options: PrintOptions
        auto_filter: AutoFilter
        defined_names: DefinedNameDict
        merged_cells: MultiCellRange
        oddHeader: _HeaderFooterPart  # noqa: N815 - openpyxl's names
        evenHeader: _HeaderFooterPart  # noqa: N815
        oddFooter: _HeaderFooterPart  # noqa: N815
        evenFooter: _HeaderFooterPart  # noqa: N815

    class _HeaderFooterPart(HeaderFooterItem):
        left: _HeaderFooterPart.Text  # type: ignore[assignment]
        center: _HeaderFooterPart.Text  # type: ignore[assignment]
        right: _HeaderFooterPart.Text  # type: ignore[assignment]

        class Text:
            text: str | None
            size: float | None
            font: str | None


#: openpyxl versions (major.minor) whose internals this module was checked against.
VERIFIED_OPENPYXL = ("3.1",)

#: A spliced part's bulk rows: (a generator of ``<row>`` XML blocks, last row, last column letter).
SplicedRows = tuple[Callable[[], Iterator[str]], int, str]


@contextlib.contextmanager
def temporary_files_beside(tmp: Path) -> Iterator[None]:
    """While the block runs, openpyxl's sheet buffers are files ``tmp.name + ".sheet-N"``.

    One export runs at a time (the GUI's job runner, a CLI process), so swapping the module
    function is safe; it is restored however the block ends.
    """
    from openpyxl.worksheet import _writer

    original = _writer.create_temporary_file
    counter = itertools.count(1)

    def beside(suffix: str = "") -> str:
        name = str(tmp.with_name(f"{tmp.name}.sheet-{next(counter)}{suffix}"))
        open(name, "w").close()  # noqa: SIM115 - openpyxl opens it by name, as it does its own
        _writer.ALL_TEMP_FILES.append(name)
        return name

    _writer.create_temporary_file = beside
    try:
        yield
    finally:
        _writer.create_temporary_file = original


def set_number_text(cell: Cell, text: str) -> None:
    """Make a numeric ``WriteOnlyCell`` write ``text`` as its ``<v>`` (e.g. ``repr`` of a float)."""
    cell._value = text  # type: ignore[attr-defined]  # a slot the stub leaves out


def sheet_part(ws: _WorkbookChild) -> str:
    """The package part name of a worksheet, e.g. ``xl/worksheets/sheet3.xml``.

    Valid only once the workbook has been saved (openpyxl numbers the parts while saving).
    """
    return str(ws.path).lstrip("/")


#: A formula cell as openpyxl's write-only writer serialises it (etree or lxml): ``<f>`` then an
#: empty ``<v>``.
_FORMULA_CELL = re.compile(r'(<c r="([A-Z]+[0-9]+)"[^>]*>)(<f>[^<]*</f>)(?:<v\s*/>|<v>\s*</v>)?(</c>)')


def fill_cached_values(xml: str, values: Mapping[str, float], part: str) -> str:
    """``xml`` (a worksheet part) with ``<v>repr(value)</v>`` in each formula cell named in ``values``."""
    found: set[str] = set()

    def fill(match: re.Match[str]) -> str:
        coordinate = match.group(2)
        if coordinate not in values:
            return match.group(0)
        found.add(coordinate)
        return f"{match.group(1)}{match.group(3)}<v>{float(values[coordinate])!r}</v>{match.group(4)}"

    out = _FORMULA_CELL.sub(fill, xml)
    missing = sorted(set(values) - found)
    if missing:
        raise RuntimeError(f"{part}: no formula cell {', '.join(missing[:5])} to hold a cached value "
                           "(openpyxl's cell output changed?)")
    return out


def splice_package(source: Path, target: Path, rows: Mapping[str, SplicedRows],
                   cached: Mapping[str, Mapping[str, float]]) -> None:
    """Copy ``source`` to ``target``, streaming bulk rows and filling formulas' cached values.

    Bulk rows go into the parts in ``rows`` (:func:`splice_rows`), cached values into the
    formula cells of the parts in ``cached`` (:func:`fill_cached_values`).
    """
    with zipfile.ZipFile(source) as src, zipfile.ZipFile(
            target, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=1) as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename in cached:
                data = fill_cached_values(data.decode("utf-8"), cached[item.filename],
                                          item.filename).encode("utf-8")
            if item.filename in rows:
                _write_spliced_part(dst, item.filename, data, rows[item.filename])
            else:
                dst.writestr(item, data, compress_type=zipfile.ZIP_DEFLATED, compresslevel=6)


def splice_rows(source: Path, target: Path, parts: Mapping[str, SplicedRows]) -> None:
    """Copy the package ``source`` to ``target``, streaming bulk rows into the parts named.

    Each part's ``<sheetData>`` gets its generated rows appended (after the rows
    openpyxl wrote) and a ``<dimension>`` covering ``A1`` to the last cell, so
    readers (openpyxl's read-only mode) need not scan the rows. Written chunk by
    chunk into the compressed part: bounded memory.
    """
    splice_package(source, target, parts, {})


def _write_spliced_part(dst: zipfile.ZipFile, name: str, data: bytes, spliced: SplicedRows) -> None:
    """Write part ``name`` (``data``) into ``dst`` with the generated rows of ``spliced`` appended."""
    rows, last_row, last_column = spliced
    xml = data.decode("utf-8")
    head, tail = xml.split("</sheetData>", 1)
    head = re.sub(r'<dimension ref="[^"]*"\s*/>', "", head)
    dimension = f'<dimension ref="A1:{last_column}{last_row}"/>'
    head = (head.replace("</sheetPr>", "</sheetPr>" + dimension, 1) if "</sheetPr>" in head
            else re.sub(r"(<worksheet[^>]*>)", r"\1" + dimension, head, count=1))
    with dst.open(name, "w", force_zip64=True) as stream:
        stream.write(head.encode("utf-8"))
        for block in rows():
            stream.write(block.encode("ascii"))
        stream.write(("</sheetData>" + tail).encode("utf-8"))


def discard_sheets(wb: Workbook) -> None:
    """Close and delete the temporary files of a write-only workbook's sheets (best effort)."""
    for ws in wb.worksheets:
        writer = getattr(ws, "_writer", None)
        if writer is None:
            continue
        rows = getattr(ws, "_rows", None)
        for closing in (rows.close if rows is not None else None, writer.close, writer.cleanup):
            if closing is None:
                continue
            try:
                closing()
            except Exception:  # noqa: BLE001 - best-effort clean-up after a failure
                pass


# ---- Reading: which part failed, in words


def worksheet_part(ws: object) -> str | None:
    """The package part a read-only worksheet streams from (``xl/worksheets/sheet3.xml``), if known."""
    path = getattr(ws, "_worksheet_path", None)
    return str(path).lstrip("/") if path else None


def part_size(wb: object, part: str) -> int | None:
    """Declared unpacked size of ``part`` in a read-only workbook's package (None if unknown)."""
    archive = getattr(wb, "_archive", None)
    try:
        return int(archive.getinfo(part).file_size)  # type: ignore[union-attr]
    except (AttributeError, KeyError):
        return None


#: The part each step of openpyxl's ``ExcelReader.read`` reads (its local ``action``).
_STEP_PARTS = {"read manifest": "[Content_Types].xml", "read strings": "xl/sharedStrings.xml",
               "read workbook": "xl/workbook.xml", "read properties": "docProps/core.xml",
               "read custom properties": "docProps/custom.xml", "read theme": "xl/theme/theme1.xml",
               "read stylesheet": "xl/styles.xml", "assign names": "xl/workbook.xml",
               "read worksheets": "xl/workbook.xml"}


def failed_part(exc: BaseException, parts: Iterator[str] | list[str]) -> str | None:
    """The package part openpyxl was reading when it raised ``exc``, when its frames show one.

    openpyxl's readers hold the part's name in a local variable (``path``, ``strings_path``,
    a relationship's ``target``) while they parse it, and ``ExcelReader.read`` its step in
    ``action``; the innermost frame that names a part of ``parts`` wins.
    """
    known = {name.lstrip("/"): name for name in parts}
    cause = exc.__cause__ if exc.__cause__ is not None else exc
    frames = []
    for error in (cause, exc):
        tb = error.__traceback__
        while tb is not None:
            frames.append(tb.tb_frame)
            tb = tb.tb_next
    step = None
    for frame in reversed(frames):
        for name, value in frame.f_locals.items():
            target = getattr(value, "target", None) if not isinstance(value, str) else value
            if isinstance(target, str) and target.lstrip("/") in known:
                return target.lstrip("/")
            if step is None and name == "action" and value in _STEP_PARTS \
                    and frame.f_code.co_name == "read":
                step = _STEP_PARTS[value]
    return step


def failure_words(exc: BaseException) -> str:
    """What openpyxl's exception ``exc`` says about the file, in words a user understands."""
    if exc.__cause__ is not None and str(exc).startswith("Unable to read workbook"):
        exc = exc.__cause__  # openpyxl's wrapper of the real failure
    message = str(exc)
    if isinstance(exc, IndexError):
        return "a cell or a style refers to an entry (a shared text or a style) that does not exist"
    if isinstance(exc, KeyError):
        if re.fullmatch(r"'rId\w*'", message):
            return (f"it refers to relationship {message}, which its relationships part "
                    "(.rels) does not define")
        return f"it refers to {message}, which the package does not contain"
    if isinstance(exc, SyntaxError):  # xml ParseError
        return f"its XML is not well-formed ({message[:120]})"
    if isinstance(exc, ValueError) and ("invalid literal for int()" in message
                                        or "could not convert string to float" in message):
        return ("a number the file format requires there (a row, a column, a style or a count) "
                "is not a whole number")
    if isinstance(exc, TypeError) and message.startswith("expected <class"):
        kind = message.removeprefix("expected <class '").split("'")[0]
        noun = {"int": "a whole number", "float": "a number", "str": "text", "bool": "true or false"}
        return f"an attribute that must be {noun.get(kind, kind)} holds something else"
    if isinstance(exc, (EOFError, zipfile.BadZipFile)) or type(exc).__name__ == "error":
        return f"the part cannot be unpacked ({message[:120]})"
    if isinstance(exc, TypeError):
        unexpected = re.search(r"unexpected keyword argument '([^']*)'", message)
        if unexpected:
            return f"an element has an attribute the file format does not define ({unexpected[1]!r})"
        missing = re.search(r"missing \d+ required positional arguments?: (.*)", message)
        if missing:
            return f"an element lacks an attribute the file format requires ({missing[1][:60]})"
    if isinstance(exc, ValueError):
        return f"an attribute holds a value the file format does not allow ({message[:120]})"
    return f"it is damaged ({type(exc).__name__}: {message[:120]})"


def load_values_twin(handle: IO[bytes], formulas: Workbook) -> Workbook:
    """The ``data_only`` twin of the read-only workbook ``formulas``, sharing its shared strings.

    The importer reads a workbook twice (formulas, and the values a spreadsheet program saved
    for them); openpyxl would parse the shared-strings table twice. Here the twin's reader takes
    the table the first reader parsed (``ReadOnlyWorksheet._shared_strings``), so it is parsed
    once; a workbook without sheets falls back to openpyxl's own reading.
    """
    from openpyxl.reader.excel import ExcelReader

    reader = ExcelReader(handle, read_only=True, keep_vba=False, data_only=True, keep_links=False)
    sheets = getattr(formulas, "worksheets", [])
    strings = getattr(sheets[0], "_shared_strings", None) if sheets else None
    if strings is not None:
        reader.read_strings = lambda: setattr(reader, "shared_strings", strings)  # type: ignore[method-assign]
    reader.read()
    return reader.wb
