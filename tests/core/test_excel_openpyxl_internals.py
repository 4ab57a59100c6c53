"""Pins the openpyxl behaviour robotol.core.io.excel.openpyxl_internals relies on.

If one of these fails after an openpyxl upgrade, fix openpyxl_internals (and
VERIFIED_OPENPYXL) before anything else: the workbook writer depends on it.
"""

from __future__ import annotations

import os
import re
import zipfile
from pathlib import Path

import openpyxl
import pytest
from openpyxl import Workbook, load_workbook
from openpyxl.cell import WriteOnlyCell
from openpyxl.formatting.rule import FormulaRule
from openpyxl.styles import PatternFill

from robotol.core.io.excel.openpyxl_internals import (
    VERIFIED_OPENPYXL,
    discard_sheets,
    set_number_text,
    sheet_part,
    splice_rows,
)

INEXACT = 0.1 + 0.2  # 0.30000000000000004; "%.16g" gives "0.3"


def _sheet_xml(path: Path, part: str) -> str:
    with zipfile.ZipFile(path) as package:
        return package.read(part).decode("utf-8")


def _book_with_header(title: str = "Data") -> tuple[Workbook, object]:
    """A write-only sheet shaped like a Combinations sheet: note, header, frozen panes, a rule."""
    wb = Workbook(write_only=True)
    wb.create_sheet("First")
    ws = wb.create_sheet(title)
    ws.freeze_panes = "B3"
    ws.append(["note"])
    ws.append(["k", "x", "outside"])
    ws.conditional_formatting.add("A3:C5", FormulaRule(
        formula=["$C3=TRUE"], fill=PatternFill("solid", fgColor="F8CBAD", bgColor="F8CBAD")))
    return wb, ws


def test_openpyxl_is_a_verified_version() -> None:
    major_minor = ".".join(openpyxl.__version__.split(".")[:2])
    assert major_minor in VERIFIED_OPENPYXL, (
        f"openpyxl {openpyxl.__version__}: re-check robotol.core.io.excel.openpyxl_internals against it")


def test_openpyxl_writes_16_digits_and_set_number_text_writes_the_given_text(tmp_path: Path) -> None:
    wb = Workbook(write_only=True)
    ws = wb.create_sheet("S")
    plain_cell = WriteOnlyCell(ws, value=INEXACT)
    exact_cell = WriteOnlyCell(ws, value=INEXACT)
    set_number_text(exact_cell, repr(INEXACT))
    ws.append([plain_cell, exact_cell])
    path = tmp_path / "n.xlsx"
    wb.save(path)
    xml = _sheet_xml(path, sheet_part(ws))
    assert '<c r="A1" t="n"><v>0.3</v></c>' in xml  # why the override exists
    assert '<c r="B1" t="n"><v>0.30000000000000004</v></c>' in xml
    values = next(load_workbook(path, read_only=True)["S"].iter_rows(values_only=True))
    assert values == (0.3, INEXACT)


def test_sheet_part_names_the_saved_part(tmp_path: Path) -> None:
    wb, ws = _book_with_header()
    path = tmp_path / "p.xlsx"
    wb.save(path)
    assert sheet_part(ws) == "xl/worksheets/sheet2.xml"
    assert "<t>note</t>" in _sheet_xml(path, sheet_part(ws))


def test_write_only_sheet_xml_has_the_shape_splice_rows_expects(tmp_path: Path) -> None:
    wb, ws = _book_with_header()
    path = tmp_path / "shape.xlsx"
    wb.save(path)
    xml = _sheet_xml(path, sheet_part(ws))
    assert xml.count("</sheetData>") == 1
    assert "</sheetPr>" in xml
    assert not re.search(r"<dimension\b", xml)  # write-only mode writes none
    assert xml.index("<sheetData>") < xml.index("</sheetData>") < xml.index("<conditionalFormatting")


def test_splice_rows_appends_rows_and_a_dimension(tmp_path: Path) -> None:
    wb, ws = _book_with_header()
    raw, path = tmp_path / "raw.xlsx", tmp_path / "spliced.xlsx"
    wb.save(raw)

    def rows():
        yield '<row r="3"><c r="A3"><v>1</v></c><c r="B3"><v>0.30000000000000004</v></c>' \
              '<c r="C3" t="b"><v>1</v></c></row>'
        yield '<row r="4"><c r="A4"><v>2</v></c><c r="B4"><v>-1.5</v></c><c r="C4" t="b"><v>0</v></c></row>'

    splice_rows(raw, path, {sheet_part(ws): (rows, 4, "C")})
    read = load_workbook(path, read_only=True)["Data"]
    assert read.calculate_dimension() == "A1:C4"
    assert list(read.iter_rows(values_only=True)) == [
        ("note", None, None), ("k", "x", "outside"), (1, INEXACT, True), (2, -1.5, False)]
    full = load_workbook(path)["Data"]
    assert full.freeze_panes == "B3"
    assert len(list(full.conditional_formatting)) == 1


def test_discard_sheets_deletes_the_temporary_files() -> None:
    wb = Workbook(write_only=True)
    ws = wb.create_sheet("S")
    ws.append([1, 2, 3])
    temporary = ws._writer.out  # the internal discard_sheets cleans up
    assert os.path.exists(temporary)
    discard_sheets(wb)
    assert not os.path.exists(temporary)


@pytest.mark.parametrize("empty", [True, False])
def test_discard_sheets_ignores_sheets_never_written(empty: bool) -> None:
    wb = Workbook(write_only=True)
    ws = wb.create_sheet("S")
    if not empty:
        ws.append(["x"])
    discard_sheets(wb)
    discard_sheets(wb)  # twice: best effort, never raises


def test_write_only_sheet_buffers_go_beside_the_atomic_temporary(tmp_path):
    """openpyxl makes a write-only sheet's buffer through _writer.create_temporary_file."""
    from openpyxl import Workbook
    from openpyxl.worksheet import _writer

    from robotol.core.io.excel.openpyxl_internals import temporary_files_beside

    tmp = tmp_path / ".book.xlsx.1.abcd.robotol-tmp"
    known = set(_writer.ALL_TEMP_FILES)
    with temporary_files_beside(tmp):
        wb = Workbook(write_only=True)
        ws = wb.create_sheet("rows")
        ws.append([1.0, 2.0])
        buffers = sorted(p.name for p in tmp_path.iterdir())
        made = set(_writer.ALL_TEMP_FILES) - known
        wb.save(tmp_path / "book.xlsx")
    assert buffers == [tmp.name + ".sheet-1"]
    assert made == {str(tmp_path / (tmp.name + ".sheet-1"))}  # none in the system's temp folder
    assert sorted(p.name for p in tmp_path.iterdir()) == ["book.xlsx"]  # openpyxl removed it
    assert _writer.create_temporary_file.__module__ == "openpyxl.worksheet._writer"  # restored


def test_the_values_twin_shares_the_shared_strings_and_reads_cached_values(tmp_path):
    """ExcelReader.read_strings and ReadOnlyWorksheet._shared_strings, as load_values_twin uses them."""
    import zipfile

    from openpyxl import Workbook, load_workbook

    from robotol.core.io.excel.openpyxl_internals import load_values_twin

    path = tmp_path / "book.xlsx"
    wb = Workbook()
    wb.active.title = "S"
    wb.active["A1"] = "text"
    wb.active["B1"] = "=1+1"
    wb.save(path)
    with zipfile.ZipFile(path) as package:  # give the formula a cached value, as Excel would
        parts = {name: package.read(name) for name in package.namelist()}
    sheet = next(name for name in parts if name.startswith("xl/worksheets/"))
    parts[sheet] = parts[sheet].replace(b"<f>1+1</f><v></v>", b"<f>1+1</f><v>2</v>").replace(
        b"<f>1+1</f><v />", b"<f>1+1</f><v>2</v>")
    with zipfile.ZipFile(path, "w") as package:
        for name, data in parts.items():
            package.writestr(name, data)
    with open(path, "rb") as first, open(path, "rb") as second:
        formulas = load_workbook(first, read_only=True, data_only=False)
        twin = load_values_twin(second, formulas)
        assert twin["S"]._shared_strings is formulas["S"]._shared_strings  # parsed once
        assert [c.value for c in next(formulas["S"].iter_rows())] == ["text", "=1+1"]
        assert [c.value for c in next(twin["S"].iter_rows())] == ["text", 2]
        formulas.close()
        twin.close()
