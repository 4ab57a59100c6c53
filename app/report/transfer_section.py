"""The section of a similarity transfer from the sample robot to a target (serial paper Problems 1–3).

:func:`transfer_section` runs :func:`robotol.core.similarity.transfer.transfer` and shows
its working (size ratio k, accuracy ratio k_r, the intermediate robot of
Problem 3, the per-parameter scaling), then the target's tolerances and exact
check like a serial robot's section. Units: mm and rad.
"""

from __future__ import annotations

from collections.abc import Sequence

from robotol.app.report.blocks import Block, Heading, PageBreak, Paragraph, ReportError, Table
from robotol.app.report.cells import fmt, fmt_pair
from robotol.app.report.charts import serial_plots
from robotol.app.report.drawing import drawing_blocks
from robotol.app.report.options import ReportOptions
from robotol.app.report.serial_sections import (
    requirement_blocks,
    robot_blocks,
    serial_record,
    tolerance_blocks,
    verification_blocks,
)
from robotol.core.model import Project, RobotStudy
from robotol.core.progress import ProgressCallback, report, wrap_progress
from robotol.core.serial.chain import ChainRobot
from robotol.core.similarity.transfer import StructureMismatch, TransferResult, transfer
from robotol.core.similarity.working import ScalingRow

__all__ = ["transfer_section"]


def transfer_section(project: Project, sample: RobotStudy, target: RobotStudy,
                     options: ReportOptions, levels: int, progress: ProgressCallback | None
                     ) -> tuple[list[Block], dict[str, object]]:
    """The section of the transfer ``sample`` → ``target`` and its summary record.

    Raises
    ------
    ReportError
        The two robots differ in structure, or the transfer cannot be made.
    """
    chains = [s.robot.name for s in (sample, target) if isinstance(s.robot, ChainRobot)]
    if chains:
        raise ReportError(f"transfer {sample.robot.name} → {target.robot.name}: the family transfer "
                          f"compares D-H link lengths (Eq. 8); {', '.join(chains)} in chain (URDF) "
                          "form have none")
    try:
        result = transfer(sample, target, project.allocation, levels=levels,
                          max_combinations=project.check.max_combinations,
                          progress=wrap_progress(progress, 0.0, 0.8))
    except StructureMismatch as exc:
        raise ReportError(str(exc)) from None
    except ValueError as exc:
        raise ReportError(f"transfer {sample.robot.name} → {target.robot.name}: {exc}") from None
    blocks: list[Block] = [PageBreak(), Heading(f"Transfer to {result.robot.name}")]
    blocks += robot_blocks(target.robot, project.display.angle_unit)
    blocks += requirement_blocks(result.study, levels, project.display.angle_unit)
    blocks += _working_blocks(sample, result)
    before = target.robot.tolerances() or None
    blocks += tolerance_blocks(result.robot, project, before)
    blocks += verification_blocks(result.check, project.display.angle_unit, result.robot)
    blocks += drawing_blocks(result.study, project, levels, scope="survey")  # the transfer's check
    if options.plots:
        blocks += serial_plots(result.study, result.check, levels, options.scatter_points, before,
                               project.display.angle_unit)
    report(progress, 1, 1)
    return blocks, serial_record(result.robot, project, result.check,
                                 f"serial (transfer, P{result.problem})",
                                 orientation_limit=getattr(target, "max_angle", None))


def _working_blocks(sample: RobotStudy, result: TransferResult) -> list[Block]:
    """Which problem, the ratios, the intermediate robot and the scaling tables, and the first verdict."""
    working = result.working
    text = (f"Sample {sample.robot.name} (r = {sample.radius:g} mm) → target {result.robot.name} "
            f"(r = {result.study.radius:g} mm): Problem {result.problem} of the serial paper; "
            f"size ratio k = {fmt(working.k, 6)}, accuracy ratio k_r = {fmt(working.kr, 6)}"
            + (f", common divisor m = {fmt(working.m, 6)}, i1 = {working.i1}, "
               f"i2 = {working.i2}" if working.m is not None else "")
            + f"; joint tolerances {working.joint_rule}.")
    blocks: list[Block] = [Heading("Transfer working", 2), Paragraph(text)]
    intermediate = working.intermediate
    if intermediate is not None:
        extra = ""
        if intermediate.radius_search is not None:
            extra = (f"; the corners reach {intermediate.radius_search.found:.6f} mm, rounded up to "
                     f"r_C = {intermediate.radius_search.chosen:g} mm")
        blocks.append(Paragraph(f"Intermediate robot {intermediate.name} "
                                f"(r = {intermediate.radius:g} mm){extra}."))
        blocks.append(_scaling_table(intermediate.rows, f"Sample → intermediate {intermediate.name}."))
    blocks.append(_scaling_table(working.rows, "Scaling to the target's requirement."))
    first = working.first_approximation.check
    fix = working.autofix
    blocks.append(Paragraph(
        f"First approximation: {'pass' if first.passed else 'FAIL'} "
        f"(max {first.max_distance:.6f} mm)"
        + (f"; auto-fix applied ({fix.steps} steps)" if fix.applied else
           f"; {fix.message}" if fix.message else "")
        + f". Verdict: {result.verdict}.", "pass" if result.passed else "fail"))
    return blocks


def _scaling_table(rows: Sequence[ScalingRow], caption: str) -> Table:
    body = [(row.parameter, fmt_pair((row.before.lower, row.before.upper)), fmt(row.factor, 6),
             fmt_pair((row.after.lower, row.after.upper)), str(row.rule)) for row in rows]
    return Table(("parameter", "from", "factor", "to", "rule"), tuple(body), caption=caption,
                 align="lrrrl")
