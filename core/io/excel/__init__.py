"""The Excel workbook: schema shared by the writer and the reader, and the public entry points.

A RoboTol workbook mirrors a designer's spreadsheet (see ``docs/excel.md``).
The sheets that :func:`read_workbook` reads back into a project are

========== ===============================================================
Settings   ``setting | value | unit`` rows: project name, notes, check and
           allocation settings
Robot      the D-H table of every robot, one row per joint, with a
           ``robot`` column; nominal values, joint range and a lower/upper
           deviation column for every parameter
Requirement one row per robot: convention, radius r, tool point
Frames     optional base/flange transforms (16 entries each)
Poses      survey poses, one row per pose, ``q1 … qn``
Parameters optional per-parameter allocation weights and bounds
Delta      optional delta robot, its ``to_dict()`` flattened to key paths
Solver     the Solver-ready first allocation (read only with ``solver=True``)
========== ===============================================================

Every other sheet (results, workspace, accuracy map, combinations,
allocation, auto-fix, transfer, delta design) is written for the designer and
ignored on import.

Units are in the headers: ``theta [deg]``, ``d [mm]``, ``qmin [deg|mm]``
(degrees for a revolute joint, millimetres for a prismatic one). The writer
uses degrees and millimetres; the reader also accepts ``[rad]`` and ``[m]``
and converts to RoboTol's mm and rad. Because ``degrees()`` loses the last
bits of a radian value, the writer keeps the exact radians of every converted
cell in the hidden sheet ``_exact`` (sheet, cell, shown value, exact value);
the reader uses the exact value only while the cell still shows the value
that was written, so an edited cell is converted from what it shows.

This module is the public entry point; the schema is :mod:`robotol.core.io.excel.schema`,
the writer :mod:`robotol.core.io.excel.exporter`, the reader
:mod:`robotol.core.io.excel.importer`. None of them imports openpyxl at import time.
"""

from robotol.core.io.excel.exporter import export_workbook
from robotol.core.io.excel.importer import SolverImport, read_solver_workbook, read_workbook
from robotol.core.io.excel.schema import DEFAULT_MAX_BYTES, EXCEL_MAX_ROWS, WORKBOOK_VERSION, WorkbookError

__all__ = ["DEFAULT_MAX_BYTES", "EXCEL_MAX_ROWS", "WORKBOOK_VERSION", "SolverImport", "WorkbookError",
           "export_workbook", "read_solver_workbook", "read_workbook"]
