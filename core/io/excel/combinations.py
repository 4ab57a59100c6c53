"""The Combinations sheets (serial paper Fig. 10): every combination of the tolerance levels at one pose.

Robot A at 3 levels has 3^12 = 531,441 rows. They are computed in chunks of
:data:`COMBINATION_CHUNK` and serialised as SpreadsheetML ``<row>`` elements
straight into the saved package
(:meth:`robotol.core.io.excel.writer.WorkbookWriter.add_spliced_rows`):
openpyxl would build a Python cell object and an XML element per cell (about
30 µs a cell), and the combination rows are plain numbers. A table longer than
a sheet continues on further sheets. Angles in the plan's unit (° or rad), lengths in mm.

By default (``selection="worst"``) a table longer than :data:`WORST_COMBINATION_ROWS`
keeps only that many rows: the combinations farthest from the nominal tool point,
worst first, each with its combination number ``#``, and a note with the full
count and how many lie outside r. Robot A's full table (531,441 rows) is ~49 MB;
``selection="all"`` still writes it.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from robotol.core.io.excel.schema import COMBINATIONS, EXCEL_MAX_ROWS, Column, write_unit
from robotol.core.io.excel.tables import Table
from robotol.core.io.excel.writer import BOOLEAN_FORMAT
from robotol.core.model import Project, RobotStudy, SerialRobot, is_angular, parse_parameter_id
from robotol.core.progress import ProgressCallback, report, wrap_progress
from robotol.core.units import number, to_shown

if TYPE_CHECKING:
    from robotol.core.io.excel.writer import WorkbookWriter

#: Combinations computed per chunk while streaming (bounds memory).
COMBINATION_CHUNK = 16_384

#: Rows the default (``"worst"``) Combinations sheet keeps of a longer table.
WORST_COMBINATION_ROWS = 1_000

#: What the Combinations sheet lists: the worst rows, every row, or no sheet.
COMBINATION_SELECTIONS = ("worst", "all", "none")


@dataclass(frozen=True)
class CombinationPlan:
    """Which combinations the Combinations sheet lists and how they are split over sheets."""

    study: RobotStudy
    pose_index: int
    levels: int
    total: int
    rows: int
    parameters: tuple[str, ...]
    #: True: the ``rows`` combinations farthest from the nominal point, worst first.
    worst_only: bool = False
    #: Unit of the angle values (``"deg"`` or ``"rad"``).
    angle_unit: str = "deg"


def combination_columns(robot: SerialRobot, parameters: Sequence[str],
                        oriented: bool = False) -> list[Column]:
    """``#``, each toleranced parameter (angle or mm), the tool point, distance, [angle,] outside.

    ``oriented`` (a study with an orientation limit) adds the tool frame's rotation-error angle.
    """
    columns = [Column("#", width=9, number_format="0")]
    for pid in parameters:
        angular = is_angular(robot, pid)
        columns.append(Column(pid, "angle" if angular else "length", 13,
                              ANGLE_FORMAT if angular else LENGTH_FORMAT))
    columns += [Column("Px", "length", 13, LENGTH_FORMAT), Column("Py", "length", 13, LENGTH_FORMAT),
                Column("Pz", "length", 13, LENGTH_FORMAT), Column("distance", "length", 13, LENGTH_FORMAT)]
    if oriented:
        columns.append(Column("angle", "angle", 13, ANGLE_FORMAT))
    columns.append(Column("outside", width=8))
    return columns


#: Rows of the Combinations sheet's note, above its header (one: readers find the header on row 2;
#: the full note is also on the Read me sheet).
COMBINATION_NOTE_ROWS = 1

#: Number formats of the Combinations sheet: lengths to 1 nm, angles to 1e-7 of the unit (in ° that is
#: 1.7 nrad; a radian sheet's format gains digits through ``radian_format``).
LENGTH_FORMAT = "0.000000"
ANGLE_FORMAT = "0.0000000"


def combination_angles(robot: SerialRobot, q: Sequence[float], deviations: np.ndarray,
                       parameters: Sequence[str]) -> np.ndarray:
    """Angle of each combination's tool-frame rotation error ``R_nomᵀ·R``, rad.

    ``deviations`` (k, P) of ``parameters``; the full transforms by forward kinematics.
    """
    from robotol.core.serial.kinematics import forward
    from robotol.core.serial.rotation_split import rotation_angle

    rotation = forward(robot, np.asarray(q, dtype=float))[:3, :3]
    frames = forward(robot, np.asarray(q, dtype=float),
                     {pid: deviations[:, m] for m, pid in enumerate(parameters)})
    return rotation_angle(np.einsum("ba,kbc->kac", rotation, frames[:, :3, :3]))


def combination_rows(
    plan: CombinationPlan, start: int, stop: int, progress: ProgressCallback | None = None,
    *, chunk: int = COMBINATION_CHUNK, exact_numbers: bool = True, indices: np.ndarray | None = None,
) -> Iterator[list[int | float | bool]]:
    """Rows ``start <= k < stop`` of the Fig. 10 table.

    Each row: the values of every toleranced parameter (nominal + deviation;
    pose value + deviation for ``q``), the tool point, its distance from the
    nominal point and whether it lies outside r.

    Values in display units (``plan.angle_unit``, mm). ``progress`` sees ``(rows done, stop - start)``.
    With ``indices`` row ``k`` is combination ``indices[k]`` (0-based).
    """
    from robotol.core.serial.check import combination_grid, combination_points
    from robotol.core.serial.kinematics import tool_position

    robot, q = plan.study.robot, plan.study.poses[plan.pose_index]
    grid = combination_grid(robot, plan.levels)
    nominal = np.array([
        q[parse_parameter_id(pid)[1]] if pid.startswith("q") else robot.nominal(pid)
        for pid in grid.parameters
    ])
    per_radian = to_shown(1.0, True, plan.angle_unit)
    scale = np.array([per_radian if is_angular(robot, pid) else 1.0 for pid in grid.parameters])
    p0 = tool_position(robot, np.asarray(q, dtype=float))
    radius, limit = plan.study.radius, plan.study.max_angle
    total = stop - start
    report(progress, 0, total)
    for c0 in range(start, stop, chunk):
        idx = np.arange(c0, min(stop, c0 + chunk), dtype=np.int64)
        if indices is not None:
            idx = indices[idx]
        deviations = grid.deviations(idx)
        values = (nominal + deviations) * scale
        points = combination_points(robot, q, idx, levels=plan.levels)
        distance = np.linalg.norm(points - p0, axis=1)
        outside = distance > radius
        columns = [values, points, distance]
        if limit is not None:
            angles = combination_angles(robot, q, deviations, grid.parameters)
            outside |= angles > limit
            columns.append(angles * per_radian)
        block = np.column_stack(columns).tolist()
        for k, row, out in zip(idx.tolist(), block, outside.tolist(), strict=True):
            yield [k + 1, *row, out]
        report(progress, min(stop, c0 + chunk) - start, total)


def combination_xml(
    plan: CombinationPlan, start: int, stop: int, first_row: int,
    progress: ProgressCallback | None = None, *, chunk: int = COMBINATION_CHUNK,
    indices: np.ndarray | None = None, styles: Sequence[int] | None = None,
) -> Iterator[str]:
    """The same rows as :func:`combination_rows`, as SpreadsheetML ``<row>`` elements.

    Sheet row ``first_row`` holds combination ``start``. Numbers are written with
    ``repr`` precision, the outside flag as a boolean. ``styles`` are the cell style
    indices (number formats) of the number columns. Yields one string per chunk.
    """
    from openpyxl.utils import get_column_letter

    width = len(plan.parameters) + 6 + (plan.study.max_angle is not None)
    letters = [get_column_letter(k) for k in range(1, width + 1)]
    number_cells = letters[:-1]
    flag = letters[-1]
    style = [f' s="{k}"' for k in styles] if styles is not None else [""] * len(number_cells)
    flag_style = style[-1] if styles is not None and len(styles) > len(number_cells) else ""
    style = style[:len(number_cells)]
    row_number = first_row
    for rows in _chunks(combination_rows(plan, start, stop, progress, chunk=chunk, indices=indices), chunk):
        parts = []
        for row in rows:
            r = str(row_number)
            cells = "".join(f'<c r="{c}{r}"{s}><v>{v!r}</v></c>'
                            for c, s, v in zip(number_cells, style, row[:-1], strict=True))
            outside = f'<c r="{flag}{r}"{flag_style} t="b"><v>{int(row[-1])}</v></c>'
            parts.append(f'<row r="{r}">{cells}{outside}</row>')
            row_number += 1
        yield "".join(parts)


def _chunks(rows: Iterator[list[int | float | bool]], size: int) -> Iterator[list[list[int | float | bool]]]:
    block: list[list[int | float | bool]] = []
    for row in rows:
        block.append(row)
        if len(block) == size:
            yield block
            block = []
    if block:
        yield block


def worst_combinations(
    plan: CombinationPlan, count: int, progress: ProgressCallback | None = None,
    *, chunk: int = COMBINATION_CHUNK,
) -> tuple[np.ndarray, int]:
    """The ``count`` combinations of ``plan`` farthest from the nominal tool point, worst first.

    Ties go by number; also returns how many of all combinations lie outside r (or beyond
    the orientation limit, when the study has one).

    Streams every combination once in chunks; memory holds about ``count + chunk`` distances.
    """
    from robotol.core.serial.check import combination_grid, combination_points
    from robotol.core.serial.kinematics import tool_position

    robot, q = plan.study.robot, plan.study.poses[plan.pose_index]
    grid = combination_grid(robot, plan.levels)
    p0 = tool_position(robot, np.asarray(q, dtype=float))
    best_idx = np.empty(0, dtype=np.int64)
    best_dist = np.empty(0)
    outside = 0
    report(progress, 0, plan.total)
    for c0 in range(0, plan.total, chunk):
        idx = np.arange(c0, min(plan.total, c0 + chunk), dtype=np.int64)
        distance = np.linalg.norm(combination_points(robot, q, idx, levels=plan.levels) - p0, axis=1)
        beyond = distance > plan.study.radius
        if plan.study.max_angle is not None:
            angles = combination_angles(robot, q, grid.deviations(idx), grid.parameters)
            beyond |= angles > plan.study.max_angle
        outside += int(np.count_nonzero(beyond))
        best_idx = np.concatenate([best_idx, idx])
        best_dist = np.concatenate([best_dist, distance])
        if best_idx.size > count:
            keep = np.lexsort((best_idx, -best_dist))[:count]
            best_idx, best_dist = best_idx[keep], best_dist[keep]
        report(progress, idx[-1] + 1, plan.total)
    order = np.lexsort((best_idx, -best_dist))
    return best_idx[order], outside


def plan_combinations(
    project: Project, checks: list[Mapping[str, Any]], combinations: bool | int,
    levels: int | None, max_rows: int | None, *, selection: str = "all", angle_unit: str = "deg",
) -> CombinationPlan | None:
    """Choose the pose (worst of the main robot's check unless given) and the row count.

    ``selection="worst"`` keeps only the ``max_rows`` (default :data:`WORST_COMBINATION_ROWS`)
    worst combinations when there are more; ``"all"`` the first ``max_rows`` (default all);
    ``"none"`` gives no plan. ``angle_unit`` is the unit of the rows' angles.
    """
    from robotol.core.serial.check import combination_grid

    if selection not in COMBINATION_SELECTIONS:
        raise ValueError(f"combinations must be one of {', '.join(COMBINATION_SELECTIONS)}, "
                         f"got {selection!r}")
    if combinations is False or selection == "none" or not project.studies:
        return None
    study = project.main
    if not study.poses:
        return None
    doc = next((d for d in checks if d.get("robot") == study.robot.name), None)
    if combinations is True:
        if doc is not None and doc["poses"]:
            pose_index = int(np.argmax([p["max_distance"] for p in doc["poses"]]))
        else:
            pose_index = 0
    else:
        pose_index = int(combinations) - 1
        if not 0 <= pose_index < len(study.poses):
            raise ValueError(f"combinations pose {combinations} does not exist: robot "
                             f"{study.robot.name!r} has {len(study.poses)} survey poses")
    if levels is None:
        levels = int(doc["levels"]) if doc is not None else project.check.levels
    grid = combination_grid(study.robot, levels)
    total = grid.count
    if selection == "worst":
        cap = WORST_COMBINATION_ROWS if max_rows is None else max(0, int(max_rows))
        rows = min(total, cap)
        return CombinationPlan(study, pose_index, levels, total, rows, grid.parameters,
                               worst_only=rows < total, angle_unit=angle_unit)
    rows = total if max_rows is None else min(total, max(0, int(max_rows)))
    return CombinationPlan(study, pose_index, levels, total, rows, grid.parameters,
                           angle_unit=angle_unit)


def write_combination_sheets(
    book: WorkbookWriter, plan: CombinationPlan, sheet_row_limit: int, progress: ProgressCallback | None
) -> list[tuple[str, str]]:
    """The Combinations sheet(s) of ``plan``; returns (sheet title, note) of each.

    Each sheet has ``sheet_row_limit`` rows at most (a note, the header, the
    rows). ``progress`` sees the rows written.
    """
    from openpyxl.utils import get_column_letter

    robot = plan.study.robot
    columns = combination_columns(robot, plan.parameters, plan.study.max_angle is not None)
    per_sheet = sheet_row_limit - 1 - COMBINATION_NOTE_ROWS  # the note's rows and the header
    sheets = max(1, math.ceil(plan.rows / per_sheet))
    limited = plan.rows < plan.total and not plan.worst_only
    indices = None
    if plan.worst_only:
        share = 0.5
        indices, outside = worst_combinations(plan, plan.rows, wrap_progress(progress, 0.0, share))
        progress = wrap_progress(progress, share, 1.0)
    contents = []
    q_text = ", ".join(number(to_shown(v, j.joint_type == "revolute", plan.angle_unit))
                       for v, j in zip(plan.study.poses[plan.pose_index], robot.joints, strict=True))
    for s in range(sheets):
        start, stop = s * per_sheet, min(plan.rows, (s + 1) * per_sheet)
        note = (f"Combinations of robot {robot.name!r} at survey pose {plan.pose_index + 1} "
                f"(q = {q_text} [{write_unit('joint', plan.angle_unit)}]), {plan.levels} levels per "
                "toleranced parameter, "
                f"r = {plan.study.radius:g} mm (serial paper Fig. 10). ")
        if plan.study.max_angle is not None:
            note += (f"Orientation limit {number(to_shown(plan.study.max_angle, True, plan.angle_unit))} "
                     f"{write_unit('angle', plan.angle_unit)}: angle is the tool frame's rotation error, "
                     "outside means beyond r or beyond the limit. ")
        if plan.worst_only:
            note += (f"The {plan.rows:,} WORST of {plan.total:,} combinations (largest distance first, "
                     f"# is the combination number); {outside:,} of all {plan.total:,} lie outside r"
                     f"{' or beyond the limit' if plan.study.max_angle is not None else ''}. "
                     "Every row: robotol export --combinations all")
        else:
            note += f"Rows {start + 1:,}-{stop:,} of {plan.total:,}"
        if sheets > 1:
            note += f"; sheet {s + 1} of {sheets} (Excel holds {EXCEL_MAX_ROWS:,} rows per sheet)"
        if limited:
            note += (f"; LIMITED to the first {plan.rows:,} of {plan.total:,} combinations "
                     "(the check itself counts all of them)")
        note += ". Outside rows are highlighted."
        name = COMBINATIONS if s == 0 else f"{COMBINATIONS} {s + 1}"
        table = Table(name, columns, [], note=note, outside_column=len(columns) - 1, styled=False,
                      angle_unit=plan.angle_unit, note_wrapped=True)
        phase = wrap_progress(progress, start / max(plan.rows, 1), stop / max(plan.rows, 1))
        title, _ = book.write_table(table, outside_rows=stop - start)

        styles = [book.number_style(title, column.number_format or "General", column.kind == "angle")
                  for column in columns[:-1]] + [book.number_style(title, BOOLEAN_FORMAT)]

        def rows(start: int = start, stop: int = stop, phase: ProgressCallback | None = phase,
                 styles: list[int] = styles) -> Iterator[str]:
            return combination_xml(plan, start, stop, COMBINATION_NOTE_ROWS + 2, phase, indices=indices,
                                   styles=styles)

        book.add_spliced_rows(title, rows, stop - start + COMBINATION_NOTE_ROWS + 1,
                              get_column_letter(len(columns)))
        contents.append((title, note))
    return contents
