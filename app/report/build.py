"""Build a design report from a project: the front matter, the summary, then one section per robot.

:func:`build_report` runs every section's numerics (serial check, allocation,
auto-fix, transfer, delta design and σ check) under one progress callback and
puts the summary of their verdicts on the first page. Nothing in a report is
typed in: every number comes from core.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Sequence
from typing import Any

from robotol.app.report.assumptions import approval_block, assumptions_blocks, title_block
from robotol.app.report.blocks import Block, Heading, PageBreak, Paragraph, Report, ReportError, Table
from robotol.app.report.cells import fmt_cost
from robotol.app.report.delta_section import delta_section
from robotol.app.report.options import ReportOptions
from robotol.app.report.scope import report_scope_phrase
from robotol.app.report.serial_sections import serial_section
from robotol.app.report.transfer_section import transfer_section
from robotol.app.report.yield_section import yield_section
from robotol.core import __version__
from robotol.core.model import Project, RobotStudy, SerialRobot
from robotol.core.progress import ProgressCallback, report, wrap_progress

__all__ = ["build_report"]


def build_report(project: Project, options: ReportOptions | None = None, *,
                 progress: ProgressCallback | None = None,
                 created: _dt.datetime | None = None) -> Report:
    """Run the project's checks (and the asked-for allocation, auto-fix, transfer, design) into a report.

    Parameters
    ----------
    project : Project
    options : ReportOptions, optional
    progress : callable, optional
        ``progress(done, total) -> bool`` over the whole build; False cancels
        (:class:`core.Cancelled`).
    created : datetime, optional
        Time stamp printed in the report (default: now, local time).

    Returns
    -------
    Report

    Raises
    ------
    ReportError
        Unknown robot names, a levels value below 2, or a transfer without a
        sample robot and a target.
    """
    options = options or ReportOptions()
    created = created or _dt.datetime.now().astimezone()
    levels = options.levels if options.levels is not None else project.check.levels
    if levels < 2:
        raise ReportError(f"levels must be >= 2, got {levels}")
    studies, targets = _studies_and_targets(project, options)
    jobs = len(studies) + len(targets) + (1 if project.delta is not None else 0)
    blocks: list[Block] = []
    robots: list[dict[str, Any]] = []
    blocks += _front_matter(project, options, levels, created)
    done = 0
    report(progress, 0, 1000)

    def phase() -> ProgressCallback | None:
        return wrap_progress(progress, done / jobs, (done + 1) / jobs)

    sample_robot: SerialRobot | None = None
    for study in studies:
        section, record, sample_robot = serial_section(project, study, options, levels, phase())
        blocks += section
        statistical, yield_record = yield_section(project, study.with_robot(sample_robot or study.robot))
        if yield_record is not None:  # the project sets a yield target (issue 28)
            blocks += statistical
            record["yield"] = yield_record
        robots.append(record)
        done += 1
    for target in targets:
        assert sample_robot is not None
        sample = studies[0].with_robot(sample_robot)
        section, record = transfer_section(project, sample, target, options, levels, phase())
        blocks += section
        robots.append(record)
        done += 1
    if project.delta is not None:
        section, record = delta_section(project.delta, options, phase(), scope=project.check.scope)
        blocks += section
        robots.append(record)
        done += 1
    report(progress, 1000, 1000)
    if robots:
        blocks += [PageBreak(), *assumptions_blocks(robots, levels)]
    summary = {
        "project": project.name,
        "source": options.source,
        "created": created.isoformat(timespec="seconds"),
        "version": __version__,
        "author": options.author,
        "revision": options.revision,
        "robots": robots,
        "passed": all(r["passed"] for r in robots) if robots else None,
    }
    blocks[1] = _contents(blocks[1], robots)
    blocks[2:2] = _summary_blocks(robots)  # after the title block and the contents note
    first_break = next((n for n, b in enumerate(blocks) if isinstance(b, PageBreak)), None)
    if first_break is not None:  # the first section follows the summary on page 1
        del blocks[first_break]
    subtitle = (f"RoboTol {__version__} design report · {created:%Y-%m-%d %H:%M}"
                + (f" · revision {options.revision}" if options.revision else "")
                + (f" · {options.source}" if options.source else ""))
    return Report(title=project.name, subtitle=subtitle, blocks=tuple(blocks), summary=summary)


def _studies_and_targets(project: Project, options: ReportOptions
                         ) -> tuple[list[RobotStudy], list[RobotStudy]]:
    """The serial robots to report and the targets of a transfer (then only the sample is reported)."""
    studies = _selected_studies(project, options.robots)
    targets = list(options.targets)
    if options.transfer and not targets:
        if len(project.studies) < 2:
            raise ReportError(f"project {project.name!r} has {len(project.studies)} serial "
                              "robot(s); a transfer needs the sample robot and at least one target "
                              "(in the project or given as targets)")
        targets = list(project.studies[1:])
    if targets:
        if not studies:
            raise ReportError(f"project {project.name!r} has no serial sample robot to transfer from")
        studies = studies[:1]
    return studies, targets


def _selected_studies(project: Project, names: Sequence[str]) -> list[RobotStudy]:
    if not names:
        return list(project.studies)
    known = [s.robot.name for s in project.studies]
    missing = [n for n in names if n not in known]
    if missing:
        raise ReportError(f"project {project.name!r} has no robot named {', '.join(missing)}; "
                          f"robots are: {', '.join(known) or 'none'}")
    return [project.study(n) for n in names]


def _front_matter(project: Project, options: ReportOptions, levels: int,
                  created: _dt.datetime) -> list[Block]:
    lines = []
    asked = [name for name, on in (("allocation", options.allocate), ("auto-fix", options.autofix),
                                   ("transfer", options.transfer or bool(options.targets))) if on]
    checks = []
    if project.studies:
        checks.append(f"exact combination check with {levels} levels per toleranced parameter")
    if project.delta is not None:
        checks.append("σ check of the delta robot at its survey poses")
    lines.append("Contents: " + " and ".join(checks)
                 + (f"; asked for: {', '.join(asked)}" if asked else "")
                 + "; the assumptions and limits of every verdict are listed at the end")
    blocks: list[Block] = [title_block(project, options, created, __version__),
                           Paragraph(". ".join(lines) + ".", "note"), approval_block(options)]
    if project.notes:
        blocks.append(Paragraph(project.notes))
    return blocks


def _contents(contents: Block, robots: list[dict[str, Any]]) -> Block:
    """The Contents note with each workspace certificate's verdict, once the sections have run."""
    verdicts = [f"{r['name']} {str(r['workspace'].get('verdict', '')).upper()}" for r in robots
                if isinstance(r.get("workspace"), dict)]
    if not verdicts or not isinstance(contents, Paragraph):
        return contents
    return Paragraph(contents.text.rstrip(".") + "; workspace certificate over the joint ranges: "
                     + ", ".join(verdicts) + ".", contents.kind)


def _scope_words(record: dict[str, Any]) -> str:
    """``robot-a at the 10 survey poses`` (and ``over the workspace …``): what a row's verdict covers."""
    scope = record.get("scope", "survey")
    if record.get("kind") == "delta":
        return f"{record['name']} {scope}"
    poses = len(record.get("check", {}).get("poses", ()))
    return f"{record['name']} {report_scope_phrase(scope, poses)}"


def _summary_blocks(robots: list[dict[str, Any]]) -> list[Block]:
    if not robots:
        return []
    rows = []
    for r in robots:
        rows.append((r["name"], r["kind"], r["requirement"], r["achieved"],
                     fmt_cost(r.get("cost")), str(r.get("verdict") or ("pass" if r["passed"] else
                                                                        "fail")).upper()))
    passed = all(r["passed"] for r in robots)
    nothing = [r["name"] for r in robots if r.get("verdict") == "nothing to verify"]
    unproven = [r["name"] for r in robots if r.get("verdict") == "not proven"]
    failing = [r["name"] for r in robots if not r["passed"] and r["name"] not in unproven + nothing]
    covered = "; ".join(_scope_words(r) for r in robots)
    verdict = ("Verdict: every robot in this report meets its requirement with the tolerances listed "
               f"({covered})." if passed else
               f"Verdict: nothing to verify for {', '.join(nothing)} — no parameter carries a tolerance."
               if nothing and len(nothing) == len(robots) else
               f"Verdict: NOT PROVEN over the workspace for {', '.join(unproven)} — no pose above r was "
               "found, but the certificate's bound stayed above r (see its section)."
               if unproven and not failing else
               f"Verdict: NOT every robot meets its requirement ({covered}) — see the failing rows below.")
    style = "pass" if passed else "note" if unproven and not failing else "fail"
    return [
        Heading("Summary"),
        Paragraph(verdict, style),
        Table(("robot", "kind", "requirement", "achieved", "cost", "verdict"), tuple(rows),
              caption="One row per robot; the sections below give the working.", align="llrrrl"),
    ]
