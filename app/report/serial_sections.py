"""The sections of a serial robot: the robot, the requirement, allocation and auto-fix, tolerances, check.

:func:`serial_section` runs the numerics a serial section states — the first
allocation and the auto-fix (:mod:`robotol.core.allocation.first_allocation`, serial paper §III.II
and Eq. 7) when asked for, then the exact combination check
(:func:`robotol.core.serial.check.check_study`, Eqs. 5–6) — and turns them into blocks.
The other functions are the building blocks it (and the transfer section) share.
Units: mm and rad inside; tables show lengths in mm, angles in the project's angle unit.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, TypeVar

from robotol.app.report.blocks import Block, Heading, PageBreak, Paragraph, Table
from robotol.app.report.cells import fmt, fmt_cost, fmt_shown_dev, tolerance_meaning
from robotol.app.report.chain_robot import chain_robot_blocks
from robotol.app.report.charts import serial_plots
from robotol.app.report.drawing import drawing_blocks
from robotol.app.report.options import ReportOptions
from robotol.app.report.scope import report_scope_phrase, scope_phrase
from robotol.core import units
from robotol.core.allocation.cost import cost_of, tolerance_cost
from robotol.core.allocation.first_allocation import AllocationResult, AutofixResult, allocate, autofix
from robotol.core.model import (
    Project,
    RobotStudy,
    SerialRobot,
    Tolerance,
    is_angular,
    parse_parameter_id,
    tolerances_to_dict,
)
from robotol.core.progress import ProgressCallback, report, wrap_progress
from robotol.core.serial.chain import ChainRobot
from robotol.core.serial.check import CheckResult
from robotol.core.verification import Verification, verify_study
from robotol.core.workspace.scope import DEFAULT_BUDGET, resolve_scope, workspace_verdict_line

if TYPE_CHECKING:
    from robotol.core.workspace.certificate import WorkspaceCertificate

#: What the allocation or the auto-fix ``_solve`` runs returns.
_Result = TypeVar("_Result")

__all__ = [
    "allocation_blocks", "autofix_blocks", "requirement_blocks", "robot_blocks", "serial_record",
    "serial_section", "tolerance_blocks", "verification_blocks",
]


def serial_section(project: Project, study: RobotStudy, options: ReportOptions, levels: int,
                   progress: ProgressCallback | None
                   ) -> tuple[list[Block], dict[str, object], SerialRobot]:
    """The section of one serial robot, its summary record and its final robot (allocated / fixed)."""
    robot = study.robot
    blocks: list[Block] = [PageBreak(), Heading(f"Serial robot {robot.name}")]
    blocks += robot_blocks(robot, project.display.angle_unit)
    blocks += requirement_blocks(study, levels, project.display.angle_unit)
    before = robot.tolerances()
    final = robot
    span = 0.0
    scope = resolve_scope(options.scope or project.check.scope, studies=(study,))
    if options.allocate:
        result, rounds = _solve(allocate, study, project, levels, scope, wrap_progress(progress, 0.0, 0.3))
        final = result.robot
        blocks += allocation_blocks(result, study, project) + rounds
        span = 0.3
    if options.autofix:
        fix, rounds = _solve(autofix, study.with_robot(final), project, levels, scope,
                             wrap_progress(progress, span, 0.6))
        final = fix.robot
        blocks += autofix_blocks(fix) + rounds
        span = 0.6
    final_study = study.with_robot(final)
    verification = verify_study(final_study, scope=scope, levels=levels,
                                max_combinations=project.check.max_combinations,
                                budget=options.budget or DEFAULT_BUDGET, time_limit=options.time_limit,
                                gaps=True, progress=wrap_progress(progress, span, 0.95))
    check, certificate = verification.check, verification.certificate
    prior = before if final is not robot else None
    blocks += tolerance_blocks(final, project, prior)
    blocks += verification_blocks(check, project.display.angle_unit, final)
    if certificate is not None:
        blocks += workspace_blocks(certificate, project.display.angle_unit)
    if not check.nothing_to_verify:
        blocks += drawing_blocks(final_study, project, levels, scope=scope, budget=options.budget,
                                 time_limit=options.time_limit, verified=verification)
        if options.plots:
            blocks += serial_plots(final_study, check, levels, options.scatter_points, prior,
                                   project.display.angle_unit)
    report(progress, 1, 1)
    record = serial_record(final, project, check, "serial", scope=scope, certificate=certificate,
                           orientation_limit=study.max_angle, verification=verification)
    if verification.gaps:  # the grid-to-box gap bounded at every survey pose (assumption 2 quotes it)
        worst = max(verification.gaps, key=lambda g: g.box_upper_bound)
        record["grid_gap"] = {"box_upper_bound": worst.box_upper_bound, "grid_max": worst.grid_max,
                              "gap": max(g.gap for g in verification.gaps)}
    return blocks, record, final


def _solve(job: Callable[..., _Result], study: RobotStudy, project: Project, levels: int, scope: str,
           progress: ProgressCallback | None) -> tuple[_Result, list[Block]]:
    """``job`` (allocate / autofix) on the survey poses, or in workspace scope inside the
    cutting-plane loop (:func:`robotol.core.allocation.workspace_allocation.allocate_over_workspace`)."""
    if scope != "workspace":
        return job(study, project.allocation, levels=levels, progress=progress), []
    from robotol.core.allocation.workspace_allocation import allocate_over_workspace

    loop = allocate_over_workspace(study, project.allocation, allocator=job, levels=levels,
                                   progress=progress, max_combinations=project.check.max_combinations)
    added = len(loop.study.poses) - len(study.poses)
    rows = tuple((str(r.round), str(r.survey_poses), f"{r.worst_distance:.6f}",
                  "pass" if r.passed else "FAIL") for r in loop.rounds)
    text = (f"Workspace scope: the step ran with the worst poses of the joint ranges added as survey "
            f"poses until the search ({loop.workspace.screened:,} poses per round) found none outside "
            f"r: {added} pose(s) added in {len(loop.rounds)} round(s); the search is a lower bound, "
            "the certificate below decides.")
    return loop.allocation, [Paragraph(text, "note"),
                             Table(("round", "survey poses", "worst found [mm]", "search"), rows,
                                   caption="Cutting-plane rounds over the workspace.", align="rrrl")]


def workspace_blocks(certificate: WorkspaceCertificate, angle_unit: str = "deg") -> list[Block]:
    """The workspace certificate's verdict: CERTIFIED, FAILS at a pose, or NOT PROVEN with its gap
    (a note, never styled as a failure), and the orientation's (angles in ``angle_unit``)."""
    c = certificate
    text = (workspace_verdict_line(c, angle_unit) + ". "
            + ("The bound holds for every pose in the joint ranges and every deviation in the "
               "continuous tolerance box (branch and bound over boxes of poses with a rigorous bound "
               "on each)." if c.verdict == "certified" else
               "The pose is real: its exact check exceeds r." if c.verdict == "fails" else
               "Neither proven nor refuted within the budget; the bound and the worst pose found "
               "bracket the true worst case."))
    return [Heading("Verification over the workspace (joint ranges)", 2),
            Paragraph(text, "pass" if c.passed else "fail" if c.verdict == "fails" else "note")]


def serial_record(robot: SerialRobot, project: Project, check: CheckResult, kind: str, *,
                  scope: str = "survey", certificate: WorkspaceCertificate | None = None,
                  orientation_limit: float | None = None,
                  verification: Verification | None = None) -> dict[str, object]:
    """The summary row of a serial robot (JSON-ready): verdict, requirement, cost, tolerances, check;
    in workspace scope ``passed`` needs the certificate too and ``"workspace"`` holds it;
    ``"orientation_limit"`` is the requirement's orientation limit (rad), if it sets one."""
    passed = check.passed and (certificate is None or certificate.passed)
    angle_unit = project.display.angle_unit
    if check.nothing_to_verify:
        achieved = "nothing to verify"
    elif certificate is not None and certificate.upper_bound is not None:
        achieved = f"max {check.max_distance:.4f} mm; workspace ≤ {certificate.upper_bound:.4f} mm"
    elif certificate is not None:
        achieved = f"max {check.max_distance:.4f} mm; workspace {certificate.worst.max_distance:.4f} mm"
    else:
        achieved = f"max {check.max_distance:.4f} mm"
    requirement = f"r = {check.radius:g} mm"
    if orientation_limit is not None:
        requirement += f"; angle ≤ {angle_text(orientation_limit, angle_unit)}"
    if check.max_angle is not None and not check.nothing_to_verify:
        achieved = achieved.replace(" mm", f" mm, {angle_text(check.max_angle, angle_unit)}", 1)
    record = {
        "name": robot.name, "kind": kind, "passed": passed,
        "verdict": check.verdict if check.nothing_to_verify else
        "not proven" if verification is not None and verification.verdict == "not_proven" else
        ("pass" if passed else "fail"),
        "requirement": requirement,
        "achieved": achieved,
        "radius": check.radius, "max_distance": check.max_distance,
        "cost": tolerance_cost(robot, project.allocation),
        "tolerances": tolerances_to_dict(robot.tolerances()),
        "check": check.to_dict(),
        "scope": scope,
        "covers": report_scope_phrase(scope, len(check.poses)),
    }
    if certificate is not None:
        record["workspace"] = certificate.to_dict()
    if orientation_limit is not None:
        record["orientation_limit"] = orientation_limit
        record["max_angle"] = check.max_angle
    return record


def angle_text(value: float, angle_unit: str) -> str:
    """An orientation figure (rad) in the angle unit to 4 significant digits: ``"0.08598°"``."""
    return units.value_text(value, True, angle_unit, 4)


def robot_blocks(robot: SerialRobot, angle_unit: str = "deg") -> list[Block]:
    """The nominal D-H table (angles in ``angle_unit``), the convention and tool point, and any
    parallel-axis warning; for a robot in chain (URDF) form its chain table instead."""
    if isinstance(robot, ChainRobot):
        return chain_robot_blocks(robot, angle_unit) + transform_blocks(robot)
    has_beta = any(j.beta for j in robot.joints)
    columns = ["joint", "type", units.header("θ", True, angle_unit), "d [mm]", "a [mm]",
               units.header("α", True, angle_unit)]
    if has_beta:
        columns.append(units.header("β", True, angle_unit))
    columns.append("joint range")

    def angle(value: float) -> str:
        return fmt(units.to_shown(value, True, angle_unit), 4)

    rows = []
    for n, joint in enumerate(robot.joints, start=1):
        row = [str(n), joint.joint_type, angle(joint.theta), fmt(joint.d, 4), fmt(joint.a, 4),
               angle(joint.alpha)]
        if has_beta:
            row.append(angle(joint.beta))
        if joint.qlim is None:
            row.append("—")
        elif joint.joint_type == "revolute":
            lo, hi = (units.value_text(v, True, angle_unit, 4) for v in joint.qlim)
            row.append(f"{lo} … {hi}")
        else:
            row.append(f"{joint.qlim[0]:g} … {joint.qlim[1]:g} mm")
        rows.append(tuple(row))
    convention = ("standard Denavit–Hartenberg" if robot.convention == "standard"
                  else "modified (Craig) D-H")
    text = (f"{robot.dof} joints, {convention} convention; tool point at "
            f"({', '.join(fmt(v, 4) for v in robot.tool)}) mm in the last frame"
            + ("; with a base transform" if robot.base is not None else "")
            + ("; with a flange transform" if robot.flange is not None else "") + ".")
    blocks: list[Block] = [Heading("The robot", 2), Paragraph(text),
                           Table(tuple(columns), tuple(rows), caption="Nominal D-H table.")]
    blocks += transform_blocks(robot)
    warnings = robot.parallel_axis_warnings()
    if warnings:
        blocks.append(Paragraph("Note: " + " ".join(warnings), "note"))
    return blocks


def transform_blocks(robot: SerialRobot) -> list[Block]:
    """The base and flange (tool-mount) transforms' values, 4×4 (mm for the translation column),
    when the robot has them: what the drawing of the mounting must match."""
    out: list[Block] = []
    for name, matrix in (("base", robot.base), ("flange", robot.flange)):
        if matrix is None:
            continue
        rows = tuple((f"row {k + 1}", *(fmt(float(v), 6) for v in row)) for k, row in enumerate(matrix))
        out.append(Table(("", "x", "y", "z", "translation [mm]"), rows,
                         caption=f"The {name} transform (homogeneous, 4×4; rotation columns and the "
                                 "translation in mm).", align="lrrrr"))
    return out


def requirement_blocks(study: RobotStudy, levels: int, angle_unit: str = "deg") -> list[Block]:
    """The sphere requirement (and the orientation limit) in words and the survey poses (angles in
    ``angle_unit``, lengths in mm)."""
    robot = study.robot
    revolute = [j.joint_type == "revolute" for j in robot.joints]
    columns = ["pose"] + [units.header(f"q{n}", angular, angle_unit)
                          for n, angular in enumerate(revolute, start=1)]
    digits = {"deg": 2, "rad": 4}[angle_unit]
    rows = []
    for k, q in enumerate(study.poses, start=1):
        rows.append((str(k),) + tuple(
            fmt(units.to_shown(v, angular, angle_unit), digits if angular else 2, fixed=True)
            for v, angular in zip(q, revolute, strict=True)))
    spread = {2: "lower / upper", 3: "lower / nominal / upper"}.get(levels, "evenly spread")
    text = (f"The tool point must stay within a sphere of radius r = {study.radius:g} mm around its "
            f"nominal position at each of the {len(study.poses)} survey poses, for every combination "
            f"of the toleranced parameters at {levels} levels each "
            f"({spread} deviations; the exact check of the serial paper, Eqs. 5–6).")
    if study.max_angle is not None:
        text += (f" The tool frame must also keep its nominal orientation within "
                 f"{angle_text(study.max_angle, angle_unit)}: the angle of the rotation error "
                 "R_nomᵀ·R of every combination (the orientation part of ISO 9283 pose accuracy), "
                 "evaluated for the same combinations.")
    return [Heading("The requirement", 2), Paragraph(text),
            Table(tuple(columns), tuple(rows), caption="Survey poses.")]


def tolerance_blocks(robot: SerialRobot, project: Project,
                     before: Mapping[str, Tolerance] | None) -> list[Block]:
    """The final tolerances with their manufacturing meaning and cost (and the ones before, if given)."""
    tolerances = robot.tolerances()
    columns = ["parameter", "nominal", "lower", "upper", "width", "unit", "grade / meaning", "cost"]
    if before is not None:
        columns.insert(2, "before")
    rows = []
    angle_unit = project.display.angle_unit
    for pid, tol in tolerances.items():
        angular = is_angular(robot, pid)
        unit = units.unit_symbol(angular, angle_unit)
        name, _ = parse_parameter_id(pid)
        nominal = "joint" if name == "q" else units.value_text(robot.nominal(pid), angular, angle_unit)
        row = [pid, nominal, fmt_shown_dev(tol.lower, angular, angle_unit),
               fmt_shown_dev(tol.upper, angular, angle_unit),
               fmt(units.to_shown(tol.width, angular, angle_unit), 4), unit,
               tolerance_meaning(robot, pid, tol), fmt(cost_of(robot, {pid: tol}, project.allocation), 4)]
        if before is not None:
            row.insert(2, str(before[pid]) if pid in before else "—")
        rows.append(tuple(row))
    total = tolerance_cost(robot, project.allocation)
    text = (f"{len(tolerances)} toleranced parameters. Cost Σ c·size^k / t = {total:.4g} "
            f"(reciprocal-power model, k = {project.allocation.cost_exponent:g}; angles costed as the "
            "arc they sweep at the robot's reference length). The ISO 286 column gives the loosest "
            "IT grade that keeps a length inside its tolerance; joint tolerances are read as "
            "encoder resolutions 2π/N.")
    align = "llrrrrlr" if before is None else "llrrrrrlr"
    return [Heading("Final tolerances", 2), Paragraph(text),
            Table(tuple(columns), tuple(rows), caption="Tolerances to manufacture to (deviations "
                  "from nominal).", align=align)]


def verification_blocks(check: CheckResult, angle_unit: str = "deg",
                        robot: SerialRobot | None = None) -> list[Block]:
    """The exact check's verdict, one row per survey pose, and the worst combination; with an
    orientation limit the largest angle and the count beyond the limit too (in ``angle_unit``)."""
    oriented = check.angle_limit is not None
    rows = []
    for k, pose in enumerate(check.poses, start=1):
        row = [str(k), f"{pose.combinations:,}", f"{pose.max_distance:.6f}"]
        if oriented:
            row += [units.number(units.to_shown(pose.max_angle or 0.0, True, angle_unit), 4),
                    f"{pose.outside_angle or 0:,}"]
        row += [f"{pose.outside:,}", f"{pose.outside_percent:.3f}", "pass" if pose.passed else "FAIL"]
        rows.append(tuple(row))
    scope = scope_phrase(len(check.poses))
    if check.nothing_to_verify:
        return [Heading(f"Verification {scope}", 2),
                Paragraph(f"NOTHING TO VERIFY — no parameter of robot {check.robot} carries a "
                          "tolerance, so no combination deviates from the nominal tool point and "
                          "there is no verdict. Give the robot's tolerances first.", "fail")]
    worst = check.poses[check.worst_pose]
    grid = f"{check.levels}-level grid"
    verdict = (f"PASS {scope} — all {check.combinations:,} combinations ({grid}) lie "
               f"inside r = {check.radius:g} mm{' and within the orientation limit' * oriented}; "
               f"the largest distance is {check.max_distance:.6f} mm "
               f"({100 * check.max_distance / check.radius:.1f} % of r) at pose {check.worst_pose + 1}."
               if check.passed else
               f"FAIL {scope} — {check.outside:,} of {check.combinations:,} combinations ({grid}) "
               f"lie outside r = {check.radius:g} mm{' or beyond the orientation limit' * oriented}; "
               "the largest distance is "
               f"{check.max_distance:.6f} mm at pose {check.worst_pose + 1}.")
    worst_text = ("Worst combination (deviations): "
                  + ", ".join(_worst_deviation(robot, pid, v, angle_unit) for pid, v in worst.worst.items())
                  + ".")
    columns = ["pose", "combinations", "max distance [mm]", "outside", "outside [%]", "verdict"]
    caption = f"Exact check, {check.levels} levels per parameter."
    if oriented:
        verdict += " " + _orientation_sentence(check, angle_unit)
        columns[3:3] = [units.header("max angle", True, angle_unit), "beyond angle limit"]
        caption += (f" Outside counts a combination beyond r or beyond the orientation limit "
                    f"{angle_text(check.angle_limit or 0.0, angle_unit)} once.")
    return [Heading(f"Verification {scope}", 2),
            Paragraph(verdict, "pass" if check.passed else "fail"),
            Table(tuple(columns), tuple(rows), caption=caption, align="lrr" + "r" * (len(columns) - 4) + "l"),
            Paragraph(worst_text, "note")]


def _worst_deviation(robot: SerialRobot | None, pid: str, value: float, angle_unit: str) -> str:
    """``q1 -0.0225172°`` or ``d1 +0.15 mm``: a deviation in the project's unit, with the unit."""
    if robot is None:
        name = parse_parameter_id(pid)[0]
        angular = name in ("theta", "alpha", "beta", "q")
    else:
        angular = is_angular(robot, pid)
    text = units.deviation_text(value, angular, angle_unit)
    symbol = units.unit_symbol(angular, angle_unit)
    return f"{pid} {text}{symbol}" if symbol == units.DEGREE else f"{pid} {text} {symbol}"


def _orientation_sentence(check: CheckResult, angle_unit: str) -> str:
    """The verdict's orientation part: the largest angle against the limit, and where."""
    limit, largest = check.angle_limit or 0.0, check.max_angle or 0.0
    pose = (check.worst_angle_pose or 0) + 1
    beyond = check.outside_angle or 0
    if beyond:
        return (f"The tool frame turns by up to {angle_text(largest, angle_unit)} > the orientation "
                f"limit {angle_text(limit, angle_unit)} at pose {pose}: {beyond:,} combination(s) "
                "beyond it.")
    return (f"The tool frame turns by at most {angle_text(largest, angle_unit)} "
            f"({100 * largest / limit:.1f} % of the orientation limit {angle_text(limit, angle_unit)}) "
            f"at pose {pose}.")


def allocation_blocks(result: AllocationResult, study: RobotStudy, project: Project) -> list[Block]:
    """The first allocation's working (serial paper §III.II, Eqs. 3–4): one row per parameter group."""
    rows = []
    for label, group, solver in (("link", result.link_group, result.link),
                                 ("joint", result.joint_group, result.joint)):
        if solver is None:
            continue
        share = f"{group.share:.4g}" if group is not None else "—"
        factor = f"{group.factor:.4g}" if group is not None else "—"
        alone = f"{group.max_distance:.6f}" if group is not None else "—"
        rounding = (", ".join(sorted(set(group.rounding.values()))) or "none") if group is not None else "—"
        rows.append((label, share, "yes" if solver.success else "no", str(solver.nit), factor, alone,
                     rounding))
    settings = project.allocation
    text = (f"First allocation (serial paper §III.II): the link group gets {settings.link_share:g} of r "
            f"and the joint group the rest (Eqs. 3–4); each group's cost-minimal tolerances come from "
            f"the generalized reduced gradient method, are scaled down until the group alone passes "
            f"its share exactly, rounded, and the two together are checked exactly. Cost before "
            f"{tolerance_cost(study.robot, settings):.4g}, after {float(result.cost):.4g}; combined "
            f"check {'PASS' if result.check.passed else 'FAIL'} "
            f"(max {result.check.max_distance:.6f} mm).")
    blocks: list[Block] = [Heading("Design working: first allocation", 2),
                           Paragraph(text, "pass" if result.check.passed else "fail")]
    if rows:
        blocks.append(Table(("group", "share of r [mm]", "GRG converged", "iterations",
                             "scale factor", "group alone [mm]", "rounding"), tuple(rows),
                            caption="One row per parameter group.", align="lrlrrrl"))
    return blocks


def autofix_blocks(fix: AutofixResult) -> list[Block]:
    """The auto-fix's working (serial paper Eq. 7, Fig. 2): one row per exact re-check."""
    rows = []
    for step in fix.steps:
        rows.append((str(step.index), step.action, ", ".join(step.changed) or "—",
                     f"{step.max_distance:.6f}", f"{step.outside:,}",
                     fmt_cost(step.cost), "pass" if step.passed else "FAIL"))
    message = fix.message
    text = (f"Auto-fix (serial paper Eq. 7, Fig. 2): {len(fix.steps)} exact re-checks; cost "
            f"{float(fix.cost_before):.4g} → {float(fix.cost_after):.4g}; final verdict "
            f"{'PASS' if fix.check.passed else 'FAIL'}" + (f" ({message})" if message else "") + ".")
    return [Heading("Design working: auto-fix", 2),
            Paragraph(text, "pass" if fix.check.passed else "fail"),
            Table(("step", "action", "changed", "max distance [mm]", "outside", "cost", "verdict"),
                  tuple(rows), caption="Narrowing / loosening steps, each checked exactly.",
                  align="rllrrrl")]
