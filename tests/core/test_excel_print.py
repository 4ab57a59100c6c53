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


def test_the_combinations_note_wraps_in_full_on_row_one_of_the_first_page(
        book: openpyxl.Workbook, tmp_path_factory: pytest.TempPathFactory) -> None:
    """The note is merged across the first printed page's columns, wraps there, and its row is
    tall enough for all its lines (at least len/width lines of 15 pt); the header stays on row 2.
    Seen in LibreOffice's PDF of robot A's workbook: all three lines print above the header."""
    from openpyxl.utils import get_column_letter

    ws = book["Combinations"]
    note = str(ws["A1"].value)
    assert note.endswith("Outside rows are highlighted.")
    assert ws["A2"].value == "#"                                           # header on row 2
    assert ws["A1"].alignment.wrap_text
    (merged,) = [r for r in ws.merged_cells.ranges if r.min_row == 1]
    assert (merged.min_col, merged.max_row) == (1, 1)
    widths = [ws.column_dimensions[get_column_letter(k)].width for k in range(1, ws.max_column + 1)]
    spanned = sum(widths[:merged.max_col])
    pages = ws.page_setup.fitToWidth
    assert spanned <= widths[0] + (sum(widths) - widths[0]) / pages      # on the first page
    assert spanned > 60                                                   # and not a sliver of it
    lines = math.ceil(len(note) / (spanned - 2))
    assert lines >= 2                                                     # it does need to wrap
    assert 15 * lines <= ws.row_dimensions[1].height <= 409

    # A re-export over it keeps working: RoboTol's own note merge is not the user's merged range.
    from robotol.core.io.excel.merge import read_user_content

    path = tmp_path_factory.mktemp("again") / "a.xlsx"
    book.save(path)
    assert not [x for x in read_user_content(path).lost if "merged" in x]
    copy = openpyxl.load_workbook(path)
    copy["Combinations"].merge_cells("B5:C6")                             # but the user's is named
    copy.save(path)
    assert any("merged range Combinations!B5:C6" in x for x in read_user_content(path).lost)
