"""CSV export of any table of the workbook (one table per file).

The tables are the workbook's sheets (:mod:`robotol.core.io.excel.exporter`), with the
same headers and units: angles in the project's unit (``display.angle_unit``, ° or
rad), lengths in mm, the unit in each header (``"theta [°]"``, ``"qmin [rad|mm]"``).
Chain (URDF) robots have their own table (``chain-robot``, the workbook's Chain robot
sheet); ``robot`` is the D-H table, or the chain table of a project with no D-H robot.
Numbers are written with ``repr`` precision, booleans as ``TRUE``/``FALSE``. Text
that a spreadsheet would run as a formula (starting with ``= + - @``, tab or CR) gets
a leading apostrophe. Files are UTF-8 with a byte-order mark (``utf-8-sig``), so
Excel reads "°" right. The combinations table is streamed, with no row limit. The
file is replaced atomically.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Iterable, Sequence
from typing import TypedDict, Unpack

from robotol.core.io import atomic_file
from robotol.core.io.documents import ChecksLike, ResultLike
from robotol.core.io.excel.exporter import (
    FORMULA_PREFIXES,
    Table,
    autofix_table,
    check_documents,
    combination_columns,
    combination_rows,
    document_table,
    plain,
    plan_combinations,
    poses_table,
    requirement_table,
    results_table,
    robot_table,
    settings_table,
    tolerance_rows_table,
)
from robotol.core.io.excel.tables import chain_robot_table, result_document
from robotol.core.model import Project
from robotol.core.progress import ProgressCallback, report
from robotol.core.serial.chain import ChainRobot
from robotol.core.units import check_angle_unit

#: Table names ``robotol export P OUT.csv --table NAME`` accepts.
CSV_TABLES = ("robot", "requirement", "poses", "settings", "results", "combinations", "allocation",
              "autofix", "transfer", "delta-design", "chain-robot")
#: Encoding of every CSV file written: UTF-8 with a byte-order mark, which Excel needs for "°".
CSV_ENCODING = "utf-8-sig"


def csv_text(value: object) -> str:
    """One CSV field: full-precision numbers, TRUE/FALSE, formula-like text made inert."""
    value = plain(value)
    if value is None:
        return ""
    if isinstance(value, bool):
        return "TRUE" if value else "FALSE"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    text = str(value)
    return "'" + text if text.startswith(FORMULA_PREFIXES) else text


def write_csv(columns: Sequence[str], rows: Iterable[Sequence[object]], path: str | os.PathLike[str]) -> int:
    """Write a header and rows to ``path`` atomically (:data:`CSV_ENCODING`); returns the number of rows."""
    count = 0
    with atomic_file.replacing(path) as tmp, open(tmp, "w", encoding=CSV_ENCODING, newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow([csv_text(c) for c in columns])
        for row in rows:
            writer.writerow([csv_text(v) for v in row])
            count += 1
    return count


def csv_table(
    project: Project, table: str, *, check: ChecksLike | None = None,
    allocation: ResultLike | None = None, autofix: ResultLike | None = None,
    transfer: ResultLike | None = None, delta_design: ResultLike | None = None,
    combinations: bool | int = True,
    combination_levels: int | None = None, progress: ProgressCallback | None = None,
    angle_unit: str | None = None,
) -> Table:
    """The table named ``table`` (one of :data:`CSV_TABLES`) for ``project`` and its results.

    Angles in ``angle_unit`` (``"deg"`` or ``"rad"``; default the project's
    ``display.angle_unit``), lengths in mm; the table's :attr:`Table.headers` name them.
    """
    if table not in CSV_TABLES:
        raise ValueError(f"unknown table {table!r}; tables are: {', '.join(CSV_TABLES)}")
    unit = check_angle_unit(project.display.angle_unit if angle_unit is None else angle_unit)
    checks = check_documents(check)
    only_chains = bool(project.studies) and all(isinstance(s.robot, ChainRobot) for s in project.studies)
    if table == "chain-robot" or (table == "robot" and only_chains):
        result = chain_robot_table(project, unit)
        if result is None:
            raise ValueError("the chain-robot table needs a chain (URDF) robot; "
                             "D-H robots are in the robot table")
        return result
    if table == "robot":
        return robot_table(project, unit)
    if table == "requirement":
        return requirement_table(project, unit)
    if table == "poses":
        return poses_table(project, unit)
    if table == "settings":
        return settings_table(project, unit)
    if table == "results":
        result = results_table(project, checks, unit)
        if result is None:
            raise ValueError("the results table needs the exact check (run it, or drop --no-results)")
        return result
    if table == "combinations":
        plan = plan_combinations(project, checks, combinations or True, combination_levels, None,
                                 angle_unit=unit)
        if plan is None:
            raise ValueError("the combinations table needs a serial robot with survey poses")
        return Table("Combinations", combination_columns(plan.study.robot, plan.parameters,
                                                         plan.study.max_angle is not None),
                     combination_rows(plan, 0, plan.rows, progress), angle_unit=unit)
    sources = {"allocation": allocation, "autofix": autofix, "transfer": transfer,
               "delta-design": delta_design}
    source = sources[table]
    if source is None:
        article = "an" if table[0] in "aeiou" else "a"
        raise ValueError(f"the {table} table needs {article} {table} result")
    doc = result_document(source)
    if table == "autofix":
        return autofix_table(project, doc, unit)
    if table in ("allocation", "transfer") and "tolerances" in doc:
        robot = project.studies[0].robot if project.studies else None
        if table == "transfer":
            robot = next((s.robot for s in project.studies if s.robot.name == doc.get("name")), None)
        extra = {k: v for k, v in doc.items() if k not in ("tolerances", "check")}
        return tolerance_rows_table(table, robot, doc["tolerances"], "", extra, unit)
    return document_table(table, doc, "")


class TableOptions(TypedDict, total=False):
    """The results and options of :func:`csv_table` that :func:`export_csv` passes on as given."""

    check: ChecksLike | None
    allocation: ResultLike | None
    autofix: ResultLike | None
    transfer: ResultLike | None
    delta_design: ResultLike | None
    combinations: bool | int
    combination_levels: int | None
    angle_unit: str | None


def export_csv(
    project: Project, path: str | os.PathLike[str], table: str, *,
    progress: ProgressCallback | None = None, **results: Unpack[TableOptions],
) -> int:
    """Write one table (see :func:`csv_table`) to a CSV file; returns the rows written."""
    selected = csv_table(project, table, progress=progress, **results)
    count = write_csv(selected.headers, selected.rows, path)
    report(progress, 1, 1)
    return count
