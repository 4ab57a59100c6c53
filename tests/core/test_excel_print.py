"""The workbook prints legibly (issue 26): every number carries a number format, booleans print one
way (TRUE / FALSE), and every wide sheet is spread over enough pages to print at >= 85 % scale.

The page model (``PAGE_WIDTH`` width units per landscape page at 85 %) was measured on LibreOffice's
PDF of robot A's workbook (about 107 units per page at 100 %); every page of that PDF printed at
92-100 % (word heights against the 100 % pages').
"""

from __future__ import annotations

import math

import openpyxl
import pytest
from openpyxl.utils import column_index_from_string

from robotol.core.io.excel import export_workbook
from robotol.core.io.excel.writer import BOOLEAN_FORMAT, PAGE_WIDTH
from robotol.core.io.project import load_sample
from robotol.core.serial.check import check_study


@pytest.fixture(scope="module")
def book(tmp_path_factory: pytest.TempPathFactory) -> openpyxl.Workbook:
    project = load_sample("robot-a")
    path = tmp_path_factory.mktemp("print") / "a.xlsx"
    export_workbook(project, path, check=check_study(project.main, levels=2), combination_levels=2,
                    max_combination_rows=30)
    return openpyxl.load_workbook(path)


def test_every_number_has_a_format_and_booleans_print_one_way(book: openpyxl.Workbook) -> None:
    unformatted, booleans = [], set()
    for ws in book.worksheets:
        if ws.sheet_state == "hidden":
            continue
        for row in ws.iter_rows():
            for c in row:
                if isinstance(c.value, bool):
                    booleans.add(c.number_format)
                elif isinstance(c.value, (int, float)) and c.number_format == "General":
                    unformatted.append(f"{ws.title}!{c.coordinate}")
    assert unformatted == []                       # Combinations' numbers too (-0.0225172413 before)
    assert booleans == {BOOLEAN_FORMAT}            # Results, Settings and Combinations alike


def test_wide_sheets_are_spread_over_pages_that_print_at_85_percent(book: openpyxl.Workbook) -> None:
    for ws in book.worksheets:
        if ws.sheet_state == "hidden":
            continue
        widths = [ws.column_dimensions[c].width or 13 for c in ws.column_dimensions]
        key = 0.0
        if ws.print_title_cols:
            last = ws.print_title_cols.split(":")[-1].strip("$")
            key = sum(ws.column_dimensions[c].width or 13 for c in ws.column_dimensions
                      if column_index_from_string(c) <= column_index_from_string(last))
        pages = ws.page_setup.fitToWidth or 1
        per_page = key + (sum(widths) - key) / pages
        assert per_page <= PAGE_WIDTH + 1e-9 or math.isclose(per_page, PAGE_WIDTH), (ws.title, per_page)
    assert book["Settings"].print_area.endswith("$A$1:$C$13")   # a long note never shrinks the page
    notes = next(c for c in book["Settings"]["B"] if c.value and len(str(c.value)) > 60)
    assert notes.alignment.wrap_text                             # the long notes cell wraps
