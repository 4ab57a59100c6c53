"""The workbook's free-layout sheets: Workspace, Accuracy map and Read me.

Unlike the tables of :mod:`robotol.core.io.excel.tables`, these sheets place
cells themselves (a summary block, a grid with colour scales, a contents list).
Angles in the book's unit (``WorkbookWriter.angle_unit``: ° or rad), lengths in mm;
results are read only through their ``to_dict()`` forms.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from robotol.core.io.excel.schema import ACCURACY_MAP, WORKSPACE, Column, UnitKind
from robotol.core.io.excel.tables import Converted, angle, parameter_column, parameter_value, study_of
from robotol.core.model import Project, SerialRobot, parse_parameter_id
from robotol.core.units import angle_symbol, to_shown

if TYPE_CHECKING:
    from robotol.core.io.excel.openpyxl_internals import WriteOnlyWorksheet
    from robotol.core.io.excel.writer import WorkbookWriter


def joint_column(robot: SerialRobot | None, number: int, label: str | None = None,
                 width: float = 12) -> Column:
    """A column of joint ``number``'s values (from 1): ``[°]``/``[rad]`` revolute, ``[mm]`` prismatic.

    Without the robot (or past its last joint) the header says ``[°|mm]`` (``[rad|mm]``).
    """
    kind: UnitKind = "joint"
    if robot is not None and 1 <= number <= robot.dof:
        kind = "angle" if robot.joints[number - 1].joint_type == "revolute" else "length"
    return Column(label or f"q{number}", kind, width, "0.000000")


def joint_display(robot: SerialRobot | None, number: int, value: float,
                  unit: str = "deg") -> Converted | float:
    """Joint ``number``'s value (rad / mm) in the unit of :func:`joint_column` (angles in ``unit``)."""
    if robot is not None and 1 <= number <= robot.dof and robot.joints[number - 1].joint_type == "prismatic":
        return value
    return angle(value, unit)


def _deviation_column(robot: SerialRobot | None, pid: str, label: str) -> Column:
    """:func:`parameter_column`, with a joint variable's unit from its joint type when known."""
    try:
        name, index = parse_parameter_id(pid)
    except ValueError:
        return parameter_column(pid, label)
    return joint_column(robot, index + 1, label) if name == "q" else parameter_column(pid, label)


def _header_row(book: WorkbookWriter, ws: WriteOnlyWorksheet, columns: Sequence[Column]) -> list[object]:
    return [book.header(ws, c.heading(book.angle_unit)) for c in columns]


def _value_row(book: WorkbookWriter, ws: WriteOnlyWorksheet, columns: Sequence[Column | None],
               values: Sequence[object]) -> list[object]:
    return [book.value_cell(ws, v, c, None) for c, v in zip(columns, values, strict=True)]


def write_workspace_sheet(book: WorkbookWriter, project: Project, doc: Mapping[str, Any]) -> str:
    """The Workspace sheet from ``WorkspaceResult.to_dict()``; returns the sheet title.

    Row 1 a note, row 2 the header and row 3 the summary: the worst pose found
    (q in the book's angle unit / mm), its exact largest distance, r, the verdict, its combination
    counts, the screen's counts and the worst combination's deviations. Below, if
    the result lists them, one row per pose checked exactly (worst first), rows
    outside r highlighted.
    """
    from openpyxl.formatting.rule import FormulaRule
    from openpyxl.styles import PatternFill
    from openpyxl.utils import get_column_letter

    study = study_of(project, doc.get("robot"))
    robot = study.robot if study is not None else None
    unit = book.angle_unit
    worst = doc.get("worst") or {}
    q = list(worst.get("q") or [])
    deviations = dict(worst.get("worst") or {})
    radius = doc.get("radius")
    q_columns = [joint_column(robot, i) for i in range(1, len(q) + 1)]
    summary = [Column("robot", width=16), *q_columns,
               Column("max distance", "length", 14, "0.000000"), Column("radius r", "length", 10),
               Column("verdict", width=8), Column("levels", width=7),
               Column("combinations", width=13, number_format="#,##0"),
               Column("outside", width=9), Column("outside", "percent", 10, "0.000"),
               Column("poses screened", width=12, number_format="#,##0"),
               Column("exceeding r (screen bound)", width=14, number_format="#,##0"),
               Column("exceeding r (triangle bound)", width=14, number_format="#,##0"),
               Column("screen bound", width=12), Column("max screen bound", "length", 14, "0.000000"),
               Column("seed", width=7), Column("local-search checks", width=11)]
    summary += [_deviation_column(robot, pid, f"worst {pid}") for pid in deviations]
    values: list[object] = [doc.get("robot"),
                         *(joint_display(robot, i, v, unit) for i, v in enumerate(q, start=1)),
                         worst.get("max_distance"), radius,
                         None if doc.get("passed") is None else ("PASS" if doc["passed"] else "FAIL"),
                         doc.get("levels"), worst.get("combinations"), worst.get("outside"),
                         worst.get("outside_percent"), doc.get("screened"), doc.get("exceeding"),
                         doc.get("exceeding_worst_case"), doc.get("bound"), doc.get("max_bound"),
                         doc.get("seed"), doc.get("evaluations")]
    values += [parameter_value(robot, pid, v, unit) for pid, v in deviations.items()]
    candidates = list(doc.get("candidates") or [])
    n_dof = max([len(q)] + [len(c.get("q") or []) for c in candidates])
    candidate_columns = [Column("candidate", width=16), Column("origin", width=10),
                         *(joint_column(robot, i) for i in range(1, n_dof + 1)),
                         Column("linear bound", "length", 14, "0.000000"),
                         Column("max distance", "length", 14, "0.000000"), Column("outside r", width=9)]

    ws = book.create(WORKSPACE)
    widths = [max(a.width if a is not None else 0, b.width if b is not None else 0)
              for a, b in _zip_longest(summary, candidate_columns)]
    for k, width in enumerate(widths, start=1):
        ws.column_dimensions[get_column_letter(k)].width = width
    ws.freeze_panes = "B3"
    bound = doc.get("bound")
    note = (f"Worst pose of robot {doc.get('robot')!r} found over the joint ranges "
            f"(core.workspace.find_worst_pose): {doc.get('screened', 0):,} random poses screened by the "
            f"linear {bound} bound (seed {doc.get('seed')}), the most critical checked exactly at "
            f"{doc.get('levels')} levels (serial paper Eqs. 5-6), then a local search. The worst pose "
            "found is a real pose checked exactly: a lower bound of the true worst over the ranges.")
    ws.append([book.text(ws, note, book.note_font)])
    ws.append(_header_row(book, ws, summary))
    ws.append(_value_row(book, ws, summary, values))
    if candidates:
        ws.append([])
        ws.append([book.text(ws, "Poses checked exactly, worst first (screen: a screened pose; survey: "
                                 "a survey pose of the study; refined: the end of a local search). "
                                 "Rows outside r are highlighted.", book.note_font)])
        ws.append(_header_row(book, ws, candidate_columns))
        first = 7
        for k, candidate in enumerate(candidates, start=1):
            cq = list(candidate.get("q") or [])
            distance = candidate.get("max_distance")
            outside = None if distance is None or radius is None else bool(distance > radius)
            row = [k, candidate.get("origin"),
                   *(joint_display(robot, i, v, unit) for i, v in enumerate(cq, start=1)),
                   *([None] * (n_dof - len(cq))), candidate.get("bound"), distance, outside]
            ws.append(_value_row(book, ws, candidate_columns, row))
        flag = get_column_letter(len(candidate_columns))
        ws.conditional_formatting.add(
            f"A{first}:{flag}{first + len(candidates) - 1}",
            FormulaRule(formula=[f"${flag}{first}=TRUE"],
                        fill=PatternFill("solid", fgColor="F8CBAD", bgColor="F8CBAD")))
    return ws.title


def _zip_longest(a: Sequence[Column], b: Sequence[Column]) -> Iterator[tuple[Column | None, Column | None]]:
    for k in range(max(len(a), len(b))):
        yield (a[k] if k < len(a) else None, b[k] if k < len(b) else None)


def map_axis_units(angle_unit: str) -> dict[str, tuple[str, Callable[[float], float]]]:
    """Display unit and conversion of an accuracy map axis by its ``units`` entry."""
    return {"rad": (angle_symbol(angle_unit), lambda v: to_shown(v, True, angle_unit)),
            "mm": ("mm", float)}


def write_accuracy_map_sheet(book: WorkbookWriter, project: Project, doc: Mapping[str, Any]) -> str:
    """The Accuracy map sheet from ``AccuracyMap.to_dict()``; returns the sheet title.

    Row 1 a note; row 2 the header: A2 names both joints and units, B2 … the x
    joint's values (the book's angle unit for a revolute joint, mm for a prismatic one); from row 3
    column A holds the y joint's values and the cells the linear worst-case error
    [mm] (``error_grid[i][j]`` at row 3 + i, column B + j, full precision). A
    three-colour scale shades the grid and cells above r are filled red (a rule
    of higher priority that stops the scale). Below the grid: the map's settings.

    Raises
    ------
    ValueError
        The grid's shape is not (len(y_values), len(x_values)), or an axis unit is unknown.
    """
    from openpyxl.formatting.rule import CellIsRule, ColorScaleRule
    from openpyxl.styles import Font, PatternFill
    from openpyxl.utils import get_column_letter

    jx, jy = int(doc["joint_x"]), int(doc["joint_y"])
    xs, ys = list(doc["x_values"]), list(doc["y_values"])
    grid = [list(row) for row in doc["error_grid"]]
    if len(grid) != len(ys) or any(len(row) != len(xs) for row in grid):
        raise ValueError(f"sheet {ACCURACY_MAP!r}: error_grid must have shape (len(y_values), "
                         f"len(x_values)) = ({len(ys)}, {len(xs)}), got {len(grid)} rows of "
                         f"{sorted({len(r) for r in grid})} values")
    units = list(doc.get("units") or ("rad", "rad"))
    try:
        axis_units = map_axis_units(book.angle_unit)
        (ux, fx), (uy, fy) = axis_units[units[0]], axis_units[units[1]]
    except (KeyError, IndexError):
        raise ValueError(f"sheet {ACCURACY_MAP!r}: axis units must be 'rad' or 'mm', got {units}") from None
    radius = doc.get("radius")
    study = study_of(project, doc.get("robot") or None)
    robot = study.robot if study is not None else None
    samples = int(doc.get("samples") or 0)
    cells = len(xs) * len(ys)
    exceeding = doc.get("exceeding_cells")
    if exceeding is None and radius is not None:
        exceeding = sum(v > radius for row in grid for v in row)

    ws = book.create(ACCURACY_MAP)
    ws.column_dimensions["A"].width = 26
    for k in range(2, len(xs) + 2):
        ws.column_dimensions[get_column_letter(k)].width = 10
    ws.freeze_panes = "B3"
    others = (f"each cell maximised over {samples} random settings of the other joints"
              if samples else "the other joints fixed (settings below)")
    note = (f"Accuracy map of robot {doc.get('robot')!r} (search.accuracy_map): linear "
            f"worst-case error [mm] of the tool point ({doc.get('bound')} bound) over q{jx} (columns, "
            f"[{ux}]) and q{jy} (rows, [{uy}]), {others}. Cells above r = {radius} mm are red "
            f"({exceeding} of {cells}). A first-order estimate: the exact check is the verdict.")
    ws.append([book.text(ws, note, book.note_font)])
    corner = f"rows: q{jy} [{uy}]; columns: q{jx} [{ux}]; cells: error [mm]"
    header = [book.header(ws, corner)]
    for value in xs:
        cell = book.number(ws, fx(float(value)), "0.000")
        cell.font, cell.fill, cell.alignment = book.header_font, book.header_fill, book.header_alignment
        cell.border = book.header_border
        header.append(cell)
    ws.append(header)
    label_font = Font(bold=True)
    for y, row in zip(ys, grid, strict=True):
        label = book.number(ws, fy(float(y)), "0.000")
        label.font = label_font
        ws.append([label, *(book.number(ws, float(v), "0.000000") for v in row)])
    last = f"{get_column_letter(len(xs) + 1)}{len(ys) + 2}"
    area = f"B3:{last}"
    if radius is not None and cells:
        ws.conditional_formatting.add(area, CellIsRule(
            operator="greaterThan", formula=[repr(float(radius))], stopIfTrue=True,
            fill=PatternFill("solid", fgColor="C00000", bgColor="C00000"),
            font=Font(bold=True, color="FFFFFF")))
    if cells:
        ws.conditional_formatting.add(area, ColorScaleRule(
            start_type="min", start_color="63BE7B", mid_type="percentile", mid_value=50,
            mid_color="FFEB84", end_type="max", end_color="F4B183"))
    ws.append([])
    ws.append([book.header(ws, "setting"), book.header(ws, "value")])
    fixed = list(doc.get("fixed_q") or [])
    settings: list[tuple[str, object]] = [
        ("robot", doc.get("robot")), ("joint x (columns)", jx), ("joint y (rows)", jy),
        ("radius r [mm]", radius), ("bound", doc.get("bound")),
        ("samples of the other joints", samples),
    ]
    if not samples:
        settings += [(joint_column(robot, i, f"other joints q{i}").heading(book.angle_unit),
                      joint_display(robot, i, v, book.angle_unit)) for i, v in enumerate(fixed, start=1)
                     if i not in (jx, jy)]
    worst_cell = list(doc.get("worst_cell") or [])
    settings += [("max error [mm]", doc.get("max_error"))]
    if len(worst_cell) == 2:
        settings += [(f"worst cell q{jx} [{ux}]", fx(float(worst_cell[0]))),
                     (f"worst cell q{jy} [{uy}]", fy(float(worst_cell[1])))]
    settings += [("cells above r", exceeding), ("cells", cells)]
    for key, value in settings:
        ws.append([book.text(ws, key), book.value_cell(ws, value, None, None)])
    return ws.title



def _units_line(unit: str) -> str:
    """The Read me's line on units, for the book's angle unit."""
    name, symbol = ("radians", "rad") if angle_symbol(unit) == "rad" else ("degrees", "°")
    other = "[°] (or [deg])" if symbol == "rad" else "[rad]"
    return (f"lengths in mm, angles in {name} [{symbol}] (the project's angle unit); [{symbol}|mm] = "
            f"{name} for a revolute joint, mm for a prismatic one. Import also accepts {other} and [m] "
            "in any header, so a sheet may be edited in either unit.")


def _survey(poses: int) -> str:
    return "at the survey pose" if poses == 1 else f"at the {poses} survey poses"


#: A workspace search that found no pose above r: real poses found, nothing proven.
SEARCHED_PASS = "NO POSE ABOVE r FOUND (searched, not certified)"


def write_readme(book: WorkbookWriter, ws: WriteOnlyWorksheet, project: Project,
                  checks: list[Mapping[str, Any]],
                  contents: list[tuple[str, str]], workspace: dict[str, Any] | None = None,
                  notes: Sequence[tuple[str, str]] = ()) -> None:
    """The Read me sheet ``ws``: units, how to import, the verdicts and the sheets' contents."""
    ws.append([book.header(ws, "RoboTol workbook"), book.header(ws, project.name)])
    lines = [
        ("written by", f"{book.written_by}, {book.written_at or 'time not recorded'} (UTC)"),
        ("units", _units_line(book.angle_unit)),
        ("import", "robotol import BOOK.xlsx -o OUT.robotol.json reads the project sheets by "
                   "header name; the other sheets are ignored. The hidden sheet _exact keeps "
                   "the exact radians of converted cells."),
    ]
    for doc in checks:
        lines.append((f"check {doc.get('robot')}",
                      f"{str(doc.get('verdict') or ('pass' if doc.get('passed') else 'fail')).upper()} "
                      f"{_survey(len(doc.get('poses') or []))}: max distance "
                      f"{doc.get('max_distance', float('nan')):.6f} mm for r = {doc.get('radius')} mm, "
                      f"{doc.get('levels')} levels"))
    if workspace is not None:
        worst = workspace.get("worst") or {}
        lines.append((f"workspace {workspace.get('robot')}",
                      f"{SEARCHED_PASS if workspace.get('passed') else 'FAIL'}: worst pose found has max "
                      f"distance {worst.get('max_distance', float('nan')):.6f} mm for r = "
                      f"{workspace.get('radius')} mm ({workspace.get('screened', 0):,} poses screened, "
                      f"{workspace.get('levels')} levels)"))
    lines += list(notes)
    for title, text in contents:
        lines.append((f"sheet {title}", text))
    from openpyxl.styles import Alignment

    wrapped = Alignment(wrap_text=True, vertical="top")
    row = 1
    for key, text in lines:
        row += 1
        # Readers do not grow a row to its wrapped text on their own: ~60 characters a line.
        ws.row_dimensions[row].height = 15 * max(1, -(-len(text) // 60))
        cell = book.text(ws, text)
        cell.alignment = wrapped
        label = book.text(ws, key)
        label.alignment = wrapped
        ws.append([label, cell])
