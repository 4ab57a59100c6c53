"""The report's title block and its "Assumptions and limits" section.

What a reviewer needs before signing: who issued which revision when, with
which RoboTol, and what the verdicts do and do not cover — the rigid-link model,
what the serial figures are in ISO 9283's terms (:mod:`robotol.app.report.iso9283`),
the exact check's grid and its gap to the continuous tolerance box, the scope
(survey poses, not the workspace; checked, not searched or certified), and the
effects no verdict here includes. Text only; the numbers it quotes come from
the sections' records.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Sequence
from typing import Any

from robotol.app.report.blocks import Block, Heading, Paragraph, Table
from robotol.app.report.iso9283 import iso9283_text
from robotol.app.report.options import ReportOptions
from robotol.app.report.scope import scope_phrase
from robotol.core.model import Project

__all__ = ["approval_block", "assumptions_blocks", "title_block"]

#: A blank to sign or date on.
BLANK = "_" * 22


def _gap_sentence(serial: Sequence[dict[str, Any]]) -> str:
    """What the report computed of the grid-to-box gap (the records' ``grid_gap``), in words."""
    bounded = [r for r in serial if r.get("grid_gap")]
    if not bounded:
        return "It is not bounded in this report."
    parts = [f"{r['name']}: the distance over the continuous box is at most "
             f"{r['grid_gap']['box_upper_bound']:.6f} mm at the survey poses (grid maximum "
             f"{r['grid_gap']['grid_max']:.6f} mm, gap ≤ {r['grid_gap']['gap']:.6f} mm)" for r in bounded]
    return "This report bounds it (first-order corner bound plus the second-order remainder): " \
        + "; ".join(parts) + "."


def title_block(project: Project, options: ReportOptions, created: _dt.datetime,
                version: str) -> Table:
    """Project, author, revision, date, RoboTol version and source, as a two-column table."""
    rows = [("project", project.name), ("author", options.author or "—"),
            ("revision", options.revision or "—"), ("date", f"{created:%Y-%m-%d %H:%M %Z}".strip()),
            ("RoboTol version", version)]
    if options.source:
        rows.append(("source", options.source))
    return Table(("field", "entry"), tuple(rows), caption="Title block.", align="ll")


def approval_block(options: ReportOptions) -> Table:
    """The approval block a reviewer signs: prepared, checked and approved, each with name,
    signature and date (the author's name filled in as preparer when given)."""
    rows = (("prepared", options.author or BLANK, BLANK, BLANK),
            ("checked", BLANK, BLANK, BLANK),
            ("approved", BLANK, BLANK, BLANK))
    return Table(("role", "name", "signature", "date"), rows,
                 caption="Approval: the report is released when checked and approved are signed and dated.",
                 align="llll")


def assumptions_blocks(records: Sequence[dict[str, Any]], levels: int) -> list[Block]:
    """The "Assumptions and limits" section for the robots of a report (their summary records)."""
    serial = [r for r in records if r["kind"] != "delta"]
    delta = [r for r in records if r["kind"] == "delta"]
    items: list[str] = [
        "Rigid links and joints: every verdict uses the nominal geometry plus the tolerance "
        "deviations, with no deflection under load or gravity.",
    ]
    if serial:
        survey = [r for r in serial if r.get("scope", "survey") != "workspace"]
        workspace = [r for r in serial if r.get("scope") == "workspace"]
        scopes = "; ".join(f"the verdict of {r['name']} holds {scope_phrase(len(r['check']['poses']))}"
                           for r in survey)
        items += [
            f"Exact check: each toleranced parameter takes {levels} levels spread evenly over its "
            f"interval, and every combination of them is evaluated without linearisation "
            f"({levels}^n points for n parameters). The verdict is exact at these grid points. "
            "Between them, inside the continuous tolerance box, the distance can be larger: to "
            "first order the distance is convex in the deviations, so its maximum over the box "
            "lies at a corner, and every corner is a grid point; the gap between the grid's "
            "maximum and the box's maximum is therefore of second order in the tolerances. "
            + _gap_sentence(serial),
        ]
        if survey:
            items.append(
                f"Scope: {scopes} only. Poses between them and the rest of "
                "the joint ranges are neither searched nor certified here; a search over the "
                "workspace would give real worst poses (a lower bound of the worst case), not a proof "
                "that none is worse.")
        if workspace:
            items.append(
                "Scope: the verdicts of " + ", ".join(r["name"] for r in workspace) + " hold at their "
                "survey poses and over the workspace (joint ranges) as their certificate states: "
                "CERTIFIED is a proven upper bound over every pose of the joint ranges and every "
                "deviation of the continuous tolerance box; FAILS names a real pose above r; "
                "UNDECIDED states the proven bound and its gap to the worst pose found.")
        items.append(iso9283_text(any(r.get("orientation_limit") for r in serial)))
    if delta:
        scopes = "; ".join(f"{r['name']} {r['scope']}" for r in delta)
        items.append(
            f"Delta robot ({scopes}): f = |σ| is a first-order (linearised) standard deviation "
            "per survey pose with σ = δmax / C_Pd per feature (parallel paper Eqs. 1–8, 19, 21), "
            "a statistical measure, not a worst case. The closed-loop σ decides the verdict; the "
            "paper's Eq. 19 estimate is shown for comparison only. Poses between the survey poses "
            "are neither searched nor certified.")
    items.append(
        "Not covered: thermal drift, link and joint compliance, backlash, repeatability, wear, "
        "calibration and measurement uncertainty.")
    return [Heading("Assumptions and limits"),
            *(Paragraph(f"{n}. {text}") for n, text in enumerate(items, start=1))]
