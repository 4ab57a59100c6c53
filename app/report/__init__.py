"""The design report: one self-contained document a designer hands to manufacturing.

:func:`build_report` turns a project into a :class:`Report` — a flat list of
blocks (headings, paragraphs, tables, plots) — after running the numerics the
report states: the exact combination check of each serial robot
(:func:`robotol.core.serial.check.check_study`, serial paper Eqs. 5–6), optionally the first
allocation and the auto-fix (:mod:`robotol.core.allocation.first_allocation`, §III.II and Eq. 7), the
similarity transfer to the other robots of the project (:mod:`robotol.core.similarity.transfer`,
Problems 1–3), and for a delta robot the σ check and the cost-minimal design
(:mod:`robotol.core.delta`, parallel-link paper Eqs. 19–21). Nothing in a report is
typed in: every number comes from those functions.

Two renderers share the blocks:

* :func:`render_html` — one HTML file with inline CSS and the plots embedded as
  base64 PNG (no external file, no script);
* :func:`render_pdf` — an A4 PDF laid out on matplotlib figures
  (``PdfPages``; vector text and plots, no extra dependency), tables split
  across pages with their header repeated.

:func:`write_report` picks the renderer from the suffix and writes atomically
(a temporary file in the target folder, then ``os.replace``): an error leaves
no half-written report and an earlier file at that path untouched.

The plots are the GUI's Qt-free builders (:mod:`robotol.app.figures.draw`) on
matplotlib's object API (``Figure``, Agg): no pyplot, no Qt, so the CLI, the
tests and the GUI's worker thread all build the same report.
Units: mm and rad inside; tables show lengths in mm and angles in the project's angle
unit (``Project.display.angle_unit``, formatted by :mod:`robotol.core.units`).

Modules: :mod:`.blocks` (the document model), :mod:`.options`, :mod:`.build`
(the whole report), :mod:`.serial_sections`, :mod:`.transfer_section`,
:mod:`.delta_section`, :mod:`.charts`, :mod:`.cells` (cell formatting),
:mod:`.html_document`, :mod:`.pdf_document`, :mod:`.output` and :mod:`.atomic`.
"""

from __future__ import annotations

from robotol.app.report.blocks import (
    Block,
    Heading,
    PageBreak,
    Paragraph,
    Plot,
    Report,
    ReportError,
    Table,
)
from robotol.app.report.build import build_report
from robotol.app.report.html_document import render_html
from robotol.app.report.options import SCATTER_POINTS, ReportOptions
from robotol.app.report.output import FORMATS, write_report
from robotol.app.report.pdf_document import render_pdf

__all__ = [
    "FORMATS", "SCATTER_POINTS", "Block", "Heading", "PageBreak", "Paragraph", "Plot", "Report",
    "ReportError", "ReportOptions", "Table", "build_report", "render_html", "render_pdf",
    "write_report",
]
