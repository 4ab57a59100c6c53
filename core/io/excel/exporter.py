"""Write a project and its results to an ``.xlsx`` workbook (openpyxl, write-only mode).

The whole workbook is streamed (openpyxl's write-only mode), so the
combinations sheet of robot A (3^12 = 531,441 rows) is written with bounded
memory. Numbers are written with ``repr`` precision (openpyxl's own writer
keeps only 16 significant digits), angles in the project's unit
(``DisplaySettings.angle_unit``: degrees or radians), lengths in mm, and the
unit stands in every header. Text that a spreadsheet would take for a formula
(``= + - @``) is written as text with a quote prefix; the workbook holds no
formula except on the Solver sheet. The file is written to a temporary file
beside the target and moved into place, so a failure or a cancel leaves
nothing half-written.

Results (``check``, ``allocation``, ``autofix``, ``transfer``,
``delta_design``, ``workspace``, ``accuracy_map``) are read only through their
``to_dict()`` forms.

Units: mm and rad inside; the project's angle unit (° or rad) and mm in the workbook.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robotol.core.io import atomic_file
from robotol.core.io.documents import ChecksLike, ResultLike
from robotol.core.io.excel.combinations import (
    CombinationPlan,
    combination_columns,
    combination_rows,
    plan_combinations,
    write_combination_sheets,
)
from robotol.core.io.excel.delta_sheets import DESCRIPTIONS as DELTA_DESCRIPTIONS
from robotol.core.io.excel.delta_sheets import delta_design_table, delta_tables
from robotol.core.io.excel.merge import (
    UserContent,
    UserSheet,
    WorkbookMergeError,
    read_user_content,
    refuse_lost,
)
from robotol.core.io.excel.openpyxl_internals import temporary_files_beside
from robotol.core.io.excel.schema import ALLOCATION, EXCEL_MAX_ROWS, FORMULA_PREFIXES, TRANSFER
from robotol.core.io.excel.sheets import write_accuracy_map_sheet, write_readme, write_workspace_sheet
from robotol.core.io.excel.solver_sheet import write_solver_sheet
from robotol.core.io.excel.tables import (
    Table,
    autofix_table,
    check_documents,
    document_table,
    plain,
    poses_table,
    project_tables,
    requirement_table,
    result_document,
    results_table,
    robot_table,
    settings_table,
    study_of,
    tolerance_rows_table,
)
from robotol.core.io.excel.writer import WorkbookWriter
from robotol.core.io.excel.yield_sheet import yield_table
from robotol.core.model import Project
from robotol.core.progress import ProgressCallback, report, wrap_progress
from robotol.core.units import check_angle_unit

if TYPE_CHECKING:
    from robotol.core.delta import DeltaCheck

#: The writer's entry point, and the table names robotol.core.io.csv_export imports from here
#: (they live in excel_schema, excel_tables and excel_combinations).
__all__ = [
    "FORMULA_PREFIXES", "Table", "autofix_table", "check_documents", "combination_columns",
    "combination_rows", "document_table", "export_workbook", "plain", "plan_combinations",
    "poses_table", "requirement_table", "results_table", "robot_table", "settings_table",
    "tolerance_rows_table",
]


def export_workbook(
    project: Project,
    path: str | os.PathLike[str],
    *,
    check: ChecksLike | None = None,
    allocation: ResultLike | None = None,
    autofix: ResultLike | None = None,
    transfer: ResultLike | None = None,
    delta_design: ResultLike | None = None,
    workspace: ResultLike | None = None,
    accuracy_map: ResultLike | None = None,
    combinations: bool | int = True,
    combination_selection: str = "worst",
    combination_levels: int | None = None,
    max_combination_rows: int | None = None,
    sheet_row_limit: int = EXCEL_MAX_ROWS,
    solver: bool = True,
    progress: ProgressCallback | None = None,
    inputs: Sequence[str | os.PathLike[str]] = (),
    keep_user_content: bool = True,
    force: bool = False,
    readme_notes: Sequence[tuple[str, str]] = (),
    angle_unit: str | None = None,
    delta_check: DeltaCheck | None = None,
) -> tuple[str, ...]:
    """Write a project, and the results given, to an ``.xlsx`` workbook.

    Returns what of the user's the export dropped (only with ``force``; empty otherwise), in words.

    Parameters
    ----------
    project : Project
    path : path-like
        Target ``.xlsx``; replaced atomically (nothing is written on failure).
    check : CheckResult or sequence of CheckResult, optional
        The exact check(s) (``robotol.core.serial.check.check_study``): the Results sheet, and the
        pose of the Combinations sheet (the main robot's worst pose).
    allocation, autofix, transfer, delta_design : results, optional
        ``AllocationResult``, ``AutofixResult``, ``TransferResult``/``FamilyResult``,
        ``DeltaDesignResult``; read through ``to_dict()`` only.
    workspace : WorkspaceResult, optional
        The worst-pose search (``robotol.core.workspace.search.find_worst_pose``): the Workspace
        sheet (worst pose, exact distance, r, verdict, screen counts, candidates).
    accuracy_map : AccuracyMap, optional
        ``robotol.core.workspace.search.accuracy_map``: the Accuracy map sheet, the (ny, nx) grid of
        the linear worst-case error [mm] with the y joint's values down column A and
        the x joint's values along the header row, a colour scale and the cells
        above r highlighted.
    combinations : bool or int
        ``True``: the Fig. 10 table of every combination at the main robot's worst
        pose (or pose 1 without a check); an int names the pose (from 1); ``False``: none.
    combination_selection : {"worst", "all", "none"}
        ``"worst"`` (default) keeps the table small: of a table longer than
        ``WORST_COMBINATION_ROWS`` (1,000) or ``max_combination_rows`` rows only that many
        combinations farthest from the nominal point, worst first; ``"all"`` every
        combination (robot A: 531,441 rows, ~49 MB); ``"none"`` no Combinations sheet.
    combination_levels : int, optional
        Levels of that table (default: the check's, else the project's).
    max_combination_rows : int, optional
        Write at most this many combinations (a note says so); with ``"worst"`` the number of
        worst rows kept.
    sheet_row_limit : int
        Rows per sheet (Excel's 1,048,576); longer tables continue on further sheets.
    solver : bool
        Add the Solver-ready sheet of the first allocation (main robot).
    progress : callable, optional
        ``progress(done, total) -> bool`` over the whole export; False cancels
        (raises :class:`core.Cancelled`; nothing is written).
    readme_notes : sequence of (key, text), optional
        Further verdict rows for the Read me sheet (the CLI's workspace certificates).
    inputs : paths, optional
        The files the project was read from: writing over one of them is refused.
    keep_user_content : bool
        Writing over an existing workbook keeps the user's own sheets and the columns they
        added to RoboTol's table sheets (:mod:`robotol.core.io.excel.merge`); False replaces
        the file.
    force : bool
        Write even when cells of the user's would be lost (their row is gone, or they sit
        on a sheet RoboTol streams); otherwise that raises ``WorkbookMergeError`` listing
        them, and nothing is written. An existing file that is not a readable workbook is
        refused the same way.
    angle_unit : {"deg", "rad"}, optional
        Unit of every angle and angle header of the workbook; default the project's
        ``display.angle_unit``.
    delta_check : DeltaCheck, optional
        The σ check of the project's delta robot (``robotol.core.delta.check_design``): its verdict
        and f at every pose on the Delta poses sheet.

    Raises
    ------
    WorkbookMergeError
        Writing over the existing workbook would lose the user's cells (without ``force``).
    """
    target = Path(path)
    if target.suffix.lower() != ".xlsx":
        raise ValueError(f"{target}: an Excel workbook must end in .xlsx")
    if sheet_row_limit < 3 or sheet_row_limit > EXCEL_MAX_ROWS:
        raise ValueError(f"sheet_row_limit must be between 3 and {EXCEL_MAX_ROWS}, got {sheet_row_limit}")
    unit = check_angle_unit(project.display.angle_unit if angle_unit is None else angle_unit)
    checks = check_documents(check)
    plan = plan_combinations(project, checks, combinations, combination_levels, max_combination_rows,
                             selection=combination_selection, angle_unit=unit)
    workspace_doc = None if workspace is None else result_document(workspace)
    map_doc = None if accuracy_map is None else result_document(accuracy_map)
    content = UserContent()
    if keep_user_content and target.is_file():
        try:
            content = read_user_content(target)
        except WorkbookMergeError:
            if not force:
                raise
            content.lost.append(f"the whole file {target} (not a workbook RoboTol can read)")
    with atomic_file.replacing(target, inputs=inputs) as tmp, temporary_files_beside(tmp):
        book = WorkbookWriter()
        book.project_name = project.name
        book.angle_unit = unit
        book.user_columns = content.columns
        stamp_properties(book, project)
        try:
            _write_all(book, project, checks, plan, allocation, autofix, transfer, delta_design,
                       workspace_doc, map_doc, sheet_row_limit, solver, progress, content.sheets,
                       readme_notes, delta_check)
            dropped = refuse_lost(content, target, force)
            book.write_user_names(content.names)
            book.record_headers()
            book.save(tmp)
            report(progress, 1000, 1000)
        except BaseException:
            book.discard()
            raise
    return dropped


def stamp_properties(book: WorkbookWriter, project: Project, now: datetime | None = None) -> None:
    """Name RoboTol, its version and the export time (UTC) in the workbook's document properties.

    The Read me sheet repeats them (``book.written_by``, ``book.written_at``).
    """
    from robotol.core import __version__

    now = (now or datetime.now(UTC)).replace(microsecond=0)
    props = book.wb.properties
    props.creator = props.lastModifiedBy = f"RoboTol {__version__}"
    props.created = props.modified = now.replace(tzinfo=None)  # openpyxl writes naive times as UTC
    props.title = project.name
    props.subject = "robot tolerance workbook"
    props.keywords = "RoboTol"
    props.description = f"Written by RoboTol {__version__} on {now.isoformat().replace('+00:00', 'Z')}"
    book.written_by = f"RoboTol {__version__}"
    book.written_at = now.isoformat().replace("+00:00", "Z")


def _write_all(
    book: WorkbookWriter, project: Project, checks: list[Mapping[str, Any]], plan: CombinationPlan | None,
    allocation: ResultLike | None, autofix: ResultLike | None, transfer: ResultLike | None,
    delta_design: ResultLike | None,
    workspace: dict[str, Any] | None, accuracy_map: dict[str, Any] | None, sheet_row_limit: int,
    solver: bool, progress: ProgressCallback | None, user_sheets: Sequence[UserSheet] = (),
    readme_notes: Sequence[tuple[str, str]] = (), delta_check: DeltaCheck | None = None,
) -> None:
    readme = book.create("Read me")
    book.page_setup(readme, landscape=False)
    readme.column_dimensions["A"].width = 20
    readme.column_dimensions["B"].width = 56  # 76 units: a portrait page at about 95 %
    contents: list[tuple[str, str]] = []
    report(progress, 0, 1000)
    unit = book.angle_unit
    for table in project_tables(project, unit):
        title, _ = book.write_table(table)
        contents.append((title, "project data (read back by robotol import)"))
    design_doc = None if delta_design is None else result_document(delta_design)
    if project.delta is not None:
        for table in delta_tables(project.delta, design_doc, unit, delta_check):
            title, _ = book.write_table(table)
            contents.append((title, DELTA_DESCRIPTIONS[table.name]))
    main_robot = project.studies[0].robot if project.studies else None
    results = results_table(project, checks, unit)
    if results is not None:
        title, _ = book.write_table(results)
        contents.append((title, "exact check per survey pose (serial paper §VI, Table 10)"))
    if workspace is not None:
        title = write_workspace_sheet(book, project, workspace)
        contents.append((title, "worst pose found over the joint ranges, checked exactly "
                                "(robotol.core.workspace.search.find_worst_pose)"))
    if accuracy_map is not None:
        title = write_accuracy_map_sheet(book, project, accuracy_map)
        contents.append((title, "linear worst-case error over a grid of two joints "
                                "(robotol.core.workspace.search.accuracy_map)"))
    if plan is not None:
        contents += write_combination_sheets(book, plan, sheet_row_limit, wrap_progress(progress, 0.02, 0.97))
    if allocation is not None:
        doc = result_document(allocation)
        extra = {k: v for k, v in doc.items() if k not in ("tolerances", "check")}
        title, _ = book.write_table(tolerance_rows_table(
            ALLOCATION, main_robot, doc.get("tolerances", {}),
            "First allocation (serial paper Eqs. 3-4, GRG) and its settings.", extra, unit))
        contents.append((title, "first allocation"))
        statistical = yield_table(doc, unit)
        if statistical is not None:  # an allocation to a yield target (issue 28)
            title, _ = book.write_table(statistical)
            contents.append((title, "yield per pose of the allocation to a yield target"))
    if autofix is not None:
        title, _ = book.write_table(autofix_table(project, result_document(autofix), unit))
        contents.append((title, "auto-fix steps (Fig. 2, Eq. 7)"))
    if transfer is not None:
        doc = result_document(transfer)
        if "tolerances" in doc:
            target_study = study_of(project, doc.get("name"))
            extra = {k: v for k, v in doc.items() if k not in ("tolerances", "check")}
            table = tolerance_rows_table(
                TRANSFER, target_study.robot if target_study else None, doc["tolerances"],
                "Similarity transfer (serial paper Problems 1-3): tolerances and the working.", extra,
                unit)
        else:
            table = document_table(TRANSFER, doc, "Similarity transfer of a robot family.")
        title, _ = book.write_table(table)
        contents.append((title, "similarity transfer working"))
    if design_doc is not None and project.delta is None:  # a design of a robot the project lacks
        title, _ = book.write_table(delta_design_table(design_doc))
        contents.append((title, "delta robot design"))
    if solver and project.studies and project.main.poses:
        tolerances = None
        if allocation is not None:
            tolerances = result_document(allocation).get("tolerances")
        title = write_solver_sheet(book, project, tolerances)
        contents.append((title, "Solver-ready first allocation (Excel Solver, GRG Nonlinear)"))
    for title in book.write_user_sheets(user_sheets):
        contents.append((title, "your own sheet, kept from the workbook this export replaced"))
    book.write_exact()
    write_readme(book, readme, project, checks, contents, workspace, readme_notes)

