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

and, of the user's, cell comments (on their sheets and kept columns) and defined names that
refer to no RoboTol sheet.

Everything else of the user's has no place in the new workbook and is *lost*: a cell whose row's
key is gone, a cell on a RoboTol sheet outside the cells RoboTol wrote and outside the user's
columns (a note with no header above it, a cell on Combinations or Read me), a comment on one of
RoboTol's cells, a chart, image or shape, a merged range, a defined name that refers to a RoboTol
sheet, and a sheet with one of RoboTol's titles in a workbook RoboTol did not write. The export
then refuses (:class:`WorkbookMergeError`, listing every loss; nothing is written) unless
``force``, which writes and returns the list of what it dropped. The cells RoboTol wrote are
recorded in the custom property ``RoboTol cells`` (JSON ``{sheet: [[first row, last row, last
column], …]}``); a workbook without it (older) is checked for lost rows of the user's columns only.
Column widths of the user's sheets are not kept.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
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
    from zipfile import ZipFile

    from openpyxl.cell.cell import Cell, MergedCell
    from openpyxl.workbook.workbook import Workbook
    from openpyxl.worksheet.worksheet import Worksheet

#: The custom document property that records RoboTol's header row and headers per sheet.
COLUMNS_PROPERTY = "RoboTol columns"

#: The custom document property that records the cells RoboTol wrote per sheet (runs of rows).
EXTENT_PROPERTY = "RoboTol cells"

#: The custom document property that records what the Solver sheet and the tolerance sheet held at
#: export (JSON ``{"robot": name, "h": {pid: [Solver's h, the sheet's half-width]}}``, mm and rad).
SOLVER_BASE_PROPERTY = "RoboTol solver base"

#: The fill of RoboTol's header cells (``WorkbookWriter.header_fill``).
HEADER_FILL = "305496"

#: Every sheet title RoboTol writes (the Combinations sheets continue as ``Combinations 2`` …).
ROBOTOL_SHEETS = frozenset(
    t.lower() for t in ("Read me", SETTINGS, ROBOT, REQUIREMENT, FRAMES, POSES, PARAMETER_SETTINGS, DELTA,
                        RESULTS, WORKSPACE, ACCURACY_MAP, COMBINATIONS, ALLOCATION, AUTOFIX, TRANSFER,
                        DELTA_DESIGN, SOLVER, EXACT, "Delta geometry", "Delta features", "Delta poses"))

#: Losses listed in a refusal message before "and N more" (``--force`` lists every one).
LISTED_CELLS = 200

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
    comment: tuple[str, str] | None = None  # (text, author) of the cell's comment


@dataclass(frozen=True)
class KeptName:
    """A defined name of the user's: its name, the sheet it is local to (None: global), its text."""

    name: str
    sheet: str | None
    text: str
    hidden: bool = False


@dataclass
class ExtraColumns:
    """The user's columns of one RoboTol table sheet: headers and cells by row key."""

    sheet: str
    headers: list[KeptCell]
    rows: dict[tuple[str, int], list[KeptCell | None]] = field(default_factory=dict)
    used: set[tuple[str, int]] = field(default_factory=set)
    indices: tuple[int, ...] = ()  # 1-based columns of the user's headers
    header_row: int = 1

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
    names: list[KeptName] = field(default_factory=list)
    #: What has no place in the new workbook, in words (``cell Robot!Y3 ('note')``, ``chart on 'My calc'``).
    lost: list[str] = field(default_factory=list)

    def describe(self) -> str:
        """``sheet 'My calc'; column 'comment' of Robot`` (empty when there is nothing)."""
        parts = [f"sheet {s.title!r}" for s in self.sheets]
        for extra in self.columns.values():
            parts += [f"column {shown_header(h)!r} of {extra.sheet}" for h in extra.headers]
        parts += [f"name {n.name!r}" for n in self.names]
        return "; ".join(parts)

    def losses(self) -> list[str]:
        """Everything the new workbook has no place for.

        :attr:`lost` and the cells of the user's columns whose rows RoboTol no longer writes (known
        once the new sheets are written).
        """
        cells = [f"cell {c.where} ({c.value!r})" for extra in self.columns.values() for c in extra.lost()]
        return [*self.lost, *cells]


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


@dataclass(frozen=True)
class SheetParts:
    """What a sheet's package parts hold beside cells: comments by cell, drawings and merged ranges."""

    comments: dict[str, tuple[str, str]] = field(default_factory=dict)  # ref -> (text, author)
    charts: int = 0
    images: int = 0
    shapes: int = 0
    merged: tuple[str, ...] = ()

    def drawn(self, title: str) -> list[str]:
        """The charts, images, shapes and merged ranges of sheet ``title``, in words (none is kept)."""
        out = [f"{n} {what}(s) on sheet {title!r}" for n, what in
               ((self.charts, "chart"), (self.images, "image"), (self.shapes, "drawn shape")) if n]
        out += [f"merged range {title}!{ref}" for ref in self.merged]
        return out


@dataclass(frozen=True)
class PackageParts:
    """The parts of a workbook package openpyxl's read-only mode does not give: per sheet, and names."""

    sheets: dict[str, SheetParts]
    names: tuple[KeptName, ...]


_MAIN = "{http://schemas.openxmlformats.org/spreadsheetml/2006/main}"
_REL = "{http://schemas.openxmlformats.org/officeDocument/2006/relationships}id"
_PKG = "{http://schemas.openxmlformats.org/package/2006/relationships}"
_MERGE = re.compile(rb"<(?:\w+:)?mergeCell\b[^>]*?\bref=\"([^\"]+)\"")
_NOTE_MERGE = re.compile(r"A1:[A-Z]{1,3}1")  # a wrapped note RoboTol merges across row 1
_CHART = re.compile(rb"<(?:\w+:)?chart\b[^>]*?\bid=")
_PICTURE = re.compile(rb"<(?:\w+:)?pic\b")
_SHAPE = re.compile(rb"<(?:\w+:)?sp\b")


def _part(base: str, target: str) -> str:
    import posixpath

    if target.startswith("/"):
        return target.lstrip("/")
    return posixpath.normpath(posixpath.join(posixpath.dirname(base), target))


def _relationships(archive: ZipFile, part: str) -> dict[str, tuple[str, str]]:
    """``rId -> (type suffix, part path)`` of ``part``'s relationships (empty without any)."""
    import posixpath

    from defusedxml import ElementTree  # type: ignore[import-untyped]

    rels = posixpath.join(posixpath.dirname(part), "_rels", posixpath.basename(part) + ".rels")
    if rels not in archive.namelist():
        return {}
    root = ElementTree.fromstring(archive.read(rels))
    return {r.get("Id", ""): (r.get("Type", "").rsplit("/", 1)[-1], _part(part, r.get("Target", "")))
            for r in root.iter(f"{_PKG}Relationship") if r.get("TargetMode") != "External"}


def scan_package(path: str | os.PathLike[str]) -> PackageParts:
    """Comments, charts, images, shapes and merged ranges per sheet, and the defined names.

    Read from the package (zip) itself: openpyxl's read-only mode does not load them.
    """
    import zipfile

    from defusedxml import ElementTree

    with zipfile.ZipFile(path) as archive:
        book = ElementTree.fromstring(archive.read("xl/workbook.xml"))
        rels = _relationships(archive, "xl/workbook.xml")
        titles: list[str] = []
        sheets: dict[str, SheetParts] = {}
        for sheet in book.iter(f"{_MAIN}sheet"):
            title = sheet.get("name", "")
            titles.append(title)
            kind, part = rels.get(sheet.get(_REL, ""), ("", ""))
            if kind != "worksheet" or part not in archive.namelist():
                continue
            sheets[title] = _sheet_parts(archive, part)
        names = []
        for node in book.iter(f"{_MAIN}definedName"):
            local = node.get("localSheetId")
            sheet_title = titles[int(local)] if local is not None and local.isdigit() and \
                int(local) < len(titles) else None
            names.append(KeptName(node.get("name", ""), sheet_title, node.text or "",
                                  node.get("hidden") in ("1", "true")))
    return PackageParts(sheets, tuple(names))


def _sheet_parts(archive: ZipFile, part: str) -> SheetParts:
    from defusedxml import ElementTree

    data = archive.read(part)
    merged = tuple(m.decode() for m in _MERGE.findall(data))
    comments: dict[str, tuple[str, str]] = {}
    charts = images = shapes = 0
    for kind, target in _relationships(archive, part).values():
        if target not in archive.namelist():
            continue
        if kind == "comments":
            root = ElementTree.fromstring(archive.read(target))
            authors = [a.text or "" for a in root.iter(f"{_MAIN}author")]
            for node in root.iter(f"{_MAIN}comment"):
                text = "".join(t.text or "" for t in node.iter(f"{_MAIN}t"))
                author_id = node.get("authorId", "")
                known = author_id.isdigit() and int(author_id) < len(authors)
                author = authors[int(author_id)] if known else ""
                comments[node.get("ref", "")] = (text, author)
        elif kind == "drawing":
            drawing = archive.read(target)
            charts += len(_CHART.findall(drawing))
            images += len(_PICTURE.findall(drawing))
            shapes += len(_SHAPE.findall(drawing))
    return SheetParts(comments, charts, images, shapes, merged)


def read_user_content(path: str | os.PathLike[str]) -> UserContent:
    """The user's sheets, extra columns, comments and names of the workbook at ``path``.

    Also what of the user's a re-export would have no place for (:attr:`UserContent.lost`).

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
        package = scan_package(shown)
    except Exception as exc:  # zipfile.BadZipFile, KeyError, XML errors: not a readable workbook
        raise WorkbookMergeError(f"{shown} exists and is not a workbook RoboTol can read "
                                 f"({type(exc).__name__}); nothing was written") from None
    try:
        recorded = _recorded_columns(wb)
        extents = _recorded_extents(wb)
        creator = str(getattr(wb.properties, "creator", "") or "")
        foreign = not recorded and not extents and not creator.startswith("RoboTol")
        content = UserContent()
        for ws in wb.worksheets:
            if hasattr(ws, "reset_dimensions"):  # read-only: do not trust the stored dimension
                ws.reset_dimensions()
            parts = package.sheets.get(ws.title, SheetParts())
            if is_robotol_sheet(ws.title) and not foreign:  # RoboTol merges a note over row 1 itself
                parts = replace(parts, merged=tuple(m for m in parts.merged if not _NOTE_MERGE.fullmatch(m)))
            content.lost += parts.drawn(ws.title)
            if not is_robotol_sheet(ws.title):
                content.sheets.append(_user_sheet(ws, parts.comments))
            elif foreign:
                filled = sum(1 for row in ws.iter_rows(values_only=True) for v in row if _filled(v))
                if filled:
                    content.lost.append(f"sheet {ws.title!r} of a workbook RoboTol did not write "
                                        f"({filled} cell(s); RoboTol writes a sheet of that name)")
            elif ws.title.lower() != EXACT.lower():
                extra = None
                if not recorded or ws.title in recorded:
                    extra = _extra_columns(ws, recorded.get(ws.title), parts.comments)
                    if extra is not None:
                        content.columns[ws.title.lower()] = extra
                content.lost += _stray(ws, extents.get(ws.title), extra, parts.comments)
        titles = {ws.title for ws in wb.worksheets}
        for name in package.names:
            if name.name.startswith("_xlnm.") and (name.sheet is None or is_robotol_sheet(name.sheet)):
                continue  # print titles, print areas and filters: page set-up, RoboTol's or rewritten
            if name.sheet is not None and name.sheet.lower() == SOLVER.lower():
                continue  # the Solver model's names are RoboTol's
            local_to_robotol = name.sheet is not None and is_robotol_sheet(name.sheet)
            if local_to_robotol or _refers_to_robotol(name.text, titles):
                content.lost.append(f"defined name {name.name!r} ({name.text}), which refers to a sheet "
                                    "RoboTol rewrites")
            else:
                content.names.append(name)
        return content
    finally:
        wb.close()


def _filled(value: object) -> bool:
    return value is not None and not (isinstance(value, str) and not value.strip())


def _refers_to_robotol(text: str, titles: set[str]) -> bool:
    """True when a defined name's formula text names one of RoboTol's sheets."""
    for title in titles:
        if is_robotol_sheet(title) and (f"'{title}'!" in text or f"{title}!" in text):
            return True
    return False


def _in_extent(runs: Sequence[tuple[int, int, int]], row: int, column: int) -> bool:
    return any(first <= row <= last and column <= width for first, last, width in runs)


def _stray(ws: Worksheet, runs: Sequence[tuple[int, int, int]] | None, extra: ExtraColumns | None,
           comments: Mapping[str, tuple[str, str]]) -> list[str]:
    """The user's cells (and comments) on a RoboTol sheet that no kept column holds, in words."""
    from openpyxl.utils import get_column_letter

    kept_columns = set(extra.indices) if extra is not None else set()
    header_row = extra.header_row if extra is not None else 1
    lost = []

    def kept(row: int, column: int) -> bool:
        return column in kept_columns and row >= header_row

    if runs is not None:
        for r, row in enumerate(ws.iter_rows(values_only=True), start=1):
            for c, value in enumerate(row, start=1):
                if _filled(value) and not _in_extent(runs, r, c) and not kept(r, c):
                    lost.append(f"cell {ws.title}!{get_column_letter(c)}{r} ({value!r})")
    from openpyxl.utils.cell import column_index_from_string, coordinate_from_string

    for ref, (text, _) in comments.items():
        letters, r = coordinate_from_string(ref)
        if not kept(r, column_index_from_string(letters)):
            lost.append(f"comment on {ws.title}!{ref} ({text.strip()[:40]!r})")
    return lost


def _recorded_extents(wb: Workbook) -> dict[str, list[tuple[int, int, int]]]:
    for prop in getattr(wb, "custom_doc_props", ()):
        if prop.name == EXTENT_PROPERTY and isinstance(prop.value, str):
            try:
                doc = json.loads(prop.value)
                return {str(k): [(int(a), int(b), int(c)) for a, b, c in v] for k, v in doc.items()}
            except (ValueError, TypeError):
                return {}
    return {}


def record_extents(widths: Mapping[str, Sequence[int]],
                   spliced: Mapping[str, tuple[int, int, int]] = {}) -> str:  # noqa: B006 (read only)
    """The JSON text of the ``RoboTol cells`` property: per sheet, runs of rows of one width."""
    doc: dict[str, list[list[int]]] = {}
    for title, row_widths in widths.items():
        runs: list[list[int]] = []
        for row, width in enumerate(row_widths, start=1):
            if runs and runs[-1][2] == width and runs[-1][1] == row - 1:
                runs[-1][1] = row
            else:
                runs.append([row, row, width])
        if title in spliced:
            runs.append(list(spliced[title]))
        doc[title] = runs
    return json.dumps(doc, separators=(",", ":"))


def _recorded_columns(wb: Workbook) -> dict[str, tuple[int, list[str]]]:
    for prop in getattr(wb, "custom_doc_props", ()):
        if prop.name == COLUMNS_PROPERTY and isinstance(prop.value, str):
            try:
                doc = json.loads(prop.value)
                return {str(k): (int(v[0]), [str(h) for h in v[1]]) for k, v in doc.items()}
            except (ValueError, TypeError, IndexError, KeyError):
                return {}
    return {}


def _kept(ws: Worksheet, cell: Cell | MergedCell,
          comments: Mapping[str, tuple[str, str]] | None = None) -> KeptCell | None:
    value = getattr(cell, "value", None)
    coordinate = getattr(cell, "coordinate", None)
    comment = comments.get(coordinate) if comments and coordinate else None
    if comment is None and (value is None or (isinstance(value, str) and not value.strip())):
        return None
    number_format = getattr(cell, "number_format", "General") or "General"
    return KeptCell(value, getattr(cell, "data_type", "s"), number_format, f"{ws.title}!{coordinate}",
                    comment)


def _user_sheet(ws: Worksheet, comments: Mapping[str, tuple[str, str]] | None = None) -> UserSheet:
    rows = []
    for row in ws.iter_rows():
        cells = tuple(_kept(ws, c, comments) for c in row)
        rows.append(cells)
    while rows and not any(rows[-1]):
        rows.pop()
    return UserSheet(ws.title, getattr(ws, "sheet_state", "visible") or "visible", tuple(rows))


def _is_header_cell(cell: Cell | MergedCell) -> bool:
    fill = getattr(cell, "fill", None)
    colour = getattr(getattr(fill, "fgColor", None), "rgb", None)
    return isinstance(colour, str) and colour.upper().endswith(HEADER_FILL)


def _extra_columns(ws: Worksheet, recorded: tuple[int, list[str]] | None,
                   comments: Mapping[str, tuple[str, str]] | None = None) -> ExtraColumns | None:
    """The columns of a RoboTol sheet beyond RoboTol's headers (None when there are none)."""
    top = max(3, recorded[0]) if recorded is not None else 3
    head = [list(r) for r in ws.iter_rows(min_row=1, max_row=top)]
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
    extra = ExtraColumns(ws.title, [_kept(ws, header_cells[k], comments) for k in columns],  # type: ignore[misc]
                         indices=tuple(k + 1 for k in columns), header_row=header_row)
    rows = list(ws.iter_rows(min_row=header_row + 1))
    for key, row in zip(keyed(r[0].value if r else None for r in rows), rows, strict=True):
        cells = [_kept(ws, row[k], comments) if k < len(row) and hasattr(row[k], "coordinate") else None
                 for k in columns]
        if any(cells):
            extra.rows[key] = cells
    return extra


def refuse_lost(content: UserContent, target: Path, force: bool) -> tuple[str, ...]:
    """Everything of the user's the new workbook has no place for.

    Raises :class:`WorkbookMergeError` listing it, or with ``force`` returns the list (what is dropped).
    """
    lost = content.losses()
    if force or not lost:
        return tuple(lost)
    listed = "; ".join(lost[:LISTED_CELLS])
    more = f"; and {len(lost) - LISTED_CELLS} more" if len(lost) > LISTED_CELLS else ""
    raise WorkbookMergeError(
        f"{target}: re-exporting would lose {len(lost)} thing(s) of yours that the new workbook has no "
        f"place for: {listed}{more}; nothing was written")


def record_columns(headers: Mapping[str, tuple[int, Sequence[str]]]) -> str:
    """The JSON text of the ``RoboTol columns`` property."""
    return json.dumps({title: [row, list(cols)] for title, (row, cols) in headers.items()},
                      separators=(",", ":"))


__all__ = [
    "COLUMNS_PROPERTY", "EXTENT_PROPERTY", "SOLVER_BASE_PROPERTY", "ExtraColumns", "KeptCell", "KeptName",
    "SheetParts", "UserContent", "UserSheet", "WorkbookMergeError", "is_robotol_sheet", "keyed",
    "read_user_content", "record_columns", "record_extents", "refuse_lost", "row_key", "scan_package",
]
