"""``robotol check P [--levels L] [--max-angle A] [--scope S] [--workspace [--samples N]] [--json]``.

The exact combination check at the survey poses. With an orientation limit (the
robot's ``max_angle`` in the project file, or ``--max-angle`` in the project's angle
unit) every combination's tool-frame rotation angle is checked too: the text shows
the largest angle and the limit, the JSON document ``"max_angle"`` and
``"angle_limit"`` (rad; null without a limit) and per pose ``"max_angle"``,
``"outside_angle"`` and ``"worst_angle"``. In workspace scope (the
project's ``check.scope``; automatic: ``workspace`` when a joint range is given)
the joint ranges are also certified (:func:`robotol.core.workspace.scope.certify_study`):
``"passed"`` then means the survey poses and the workspace both hold, and the
JSON document carries ``"workspace": {"verdict": "certified" | "fails" |
"undecided", "worst", "screened", "exceeding", "upper_bound", ...}``. Every pose
also carries ``"box_upper_bound"``, a proven bound of the distance over the
continuous tolerance box (:func:`robotol.core.workspace.box_gap.grid_gap`).

With ``--workspace`` the joint ranges are also searched for the worst pose
(:func:`robotol.core.workspace.search.find_worst_pose`); the JSON document then carries a
``"workspace"`` entry beside the survey poses' results, and the exit code is
non-zero if the workspace's worst pose fails as well as if a survey pose does.
"""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING

from robotol.app.cli.common import (
    CommandError,
    ProgressBar,
    add_max_angle_argument,
    add_scope_arguments,
    angle_text,
    certificate_options,
    load,
    print_json,
    select_study,
    study_scope,
    with_max_angle,
)
from robotol.core import units
from robotol.core.model import SerialRobot, is_angular
from robotol.core.workspace.defaults import DEFAULT_SAMPLES
from robotol.core.workspace.scope import workspace_verdict_line

if TYPE_CHECKING:
    from robotol.core.model import RobotStudy
    from robotol.core.serial.check import CheckResult
    from robotol.core.workspace.box_gap import GridGap
    from robotol.core.workspace.search import WorkspaceResult


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "check", help="exact check of every tolerance combination at the survey poses")
    parser.add_argument("project", help="project file or sample:NAME")
    parser.add_argument("--levels", type=int, default=None,
                        help="levels per toleranced parameter (2 = corners, 3 = the paper's)")
    parser.add_argument("--robot", default=None, help="robot of the project to check (default: first)")
    add_max_angle_argument(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.add_argument("--workspace", action="store_true",
                        help="also search the joint ranges for the worst pose (screen, exact check, refine)")
    parser.add_argument("--samples", type=int, default=None, metavar="N",
                        help=f"poses screened by --workspace (default {DEFAULT_SAMPLES:,})")
    add_scope_arguments(parser, certificate=True)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from robotol.core.verification import verify_study

    project = load(args.project)
    _, study = select_study(project, args.project, args.robot)
    study = with_max_angle(args, project, study)
    scope = study_scope(args, project, study)
    budget, time_limit = certificate_options(args)
    levels = args.levels if args.levels is not None else project.check.levels
    if levels < 2:
        raise CommandError(f"--levels must be >= 2, got {levels}")
    if args.samples is not None and not args.workspace:
        raise CommandError("--samples sets the poses screened by --workspace; add --workspace")
    samples = DEFAULT_SAMPLES if args.samples is None else args.samples
    if samples < 1:
        raise CommandError(f"--samples must be >= 1, got {samples}")
    try:
        verification = verify_study(
            study, scope=scope, levels=levels, max_combinations=project.check.max_combinations,
            budget=budget, time_limit=time_limit, search_samples=samples if args.workspace else None,
            progress=None if args.json else ProgressBar("checking"))
    except ValueError as exc:  # TooManyCombinations, no survey poses, ...
        raise CommandError(f"{args.project}: {exc}") from None
    result, gaps = verification.check, list(verification.gaps)
    workspace, certificate = verification.search, verification.certificate
    warnings = study.robot.parallel_axis_warnings()
    if args.json:
        doc = result.to_dict()
        doc["warnings"] = warnings
        doc["scope"] = scope
        entries = [pose.to_dict() for pose in result.poses]  # what ``doc["poses"]`` holds
        for entry, gap in zip(entries, gaps, strict=False):
            entry["box_upper_bound"] = gap.box_upper_bound
        doc["poses"] = entries
        if gaps:
            doc["box_gap"] = max(gaps, key=lambda g: g.box_upper_bound).to_dict()
        if workspace is not None:
            doc["workspace_search" if certificate is not None else "workspace"] = workspace.to_dict()
        if certificate is not None:
            doc["workspace"] = certificate.to_dict()
        if certificate is not None:  # in survey scope "passed" stays the survey poses' (contract)
            doc["passed"] = verification.passed
        if certificate is not None or workspace is not None:
            doc["verdict"] = {"fails": "fail", "not_proven": "not_proven"}.get(verification.verdict, "pass")
        doc["combined_verdict"] = verification.verdict
        doc["headline"] = verification.headline()
        print_json(doc)
    else:
        for warning in warnings:
            print(f"Warning: {warning}")
        print(format_report(result, project.display.angle_unit, study.robot))
        if gaps:
            print(format_box_gap(gaps))
        if workspace is not None:
            print()
            print(format_workspace(workspace, project.display.angle_unit))
        if certificate is not None:
            print("Workspace verdict: " + workspace_verdict_line(certificate, project.display.angle_unit))
        if certificate is not None or workspace is not None:
            print(f"Verdict: {verification.headline()}")
        if result.angle_limit is not None and gaps:
            print("(The orientation limit is checked at the grid's combinations at the survey poses"
                  + ("" if workspace is None and certificate is None else
                     " and by the workspace lines, which say how far they prove it")
                  + "; the box line covers the position only.)")
    return verification.exit_code


def box_gaps(study: RobotStudy, result: CheckResult) -> list[GridGap]:
    """The grid-to-box gap at every survey pose (empty with nothing to verify)."""
    from robotol.core.workspace.box_gap import grid_gap

    if result.nothing_to_verify:
        return []
    return [grid_gap(study.robot, pose.q, study.radius, levels=result.levels) for pose in result.poses]


#: Exit code of a check with no toleranced parameter: not a PASS, not a FAIL.
EXIT_NOTHING_TO_VERIFY = 3


def format_report(result: CheckResult, angle_unit: str = "deg", robot: SerialRobot | None = None) -> str:
    """The check as a readable table (joint values in ``angle_unit``, lengths in mm).

    With ``robot`` the worst combination's angular deviations are shown in ``angle_unit`` too
    (without it, in mm and rad as stored).
    """
    if result.nothing_to_verify:
        return (f"Robot {result.robot}: nothing to verify — no parameter carries a tolerance, so no "
                f"combination deviates from the nominal tool point.\n"
                "Verdict: NOTHING TO VERIFY (give the robot's tolerances first)")
    limited = result.angle_limit is not None
    symbol = units.angle_symbol(angle_unit)
    limit = f", orientation limit {_angle(result.angle_limit, angle_unit)}" if limited else ""
    lines = [
        f"Robot {result.robot}: exact check, r = {result.radius:g} mm{limit}, {result.levels} levels "
        f"per parameter ({len(result.parameters)} toleranced: {', '.join(result.parameters)})",
        "",
        f"{'pose':>4}  {'q [' + symbol + ']':<44} {'combinations':>12} "
        f"{'max dist [mm]':>13} " + (f"{'max angle [' + symbol + ']':>16} " if limited else "")
        + f"{'outside':>8} {'%':>7}  verdict",
    ]
    for k, pose in enumerate(result.poses, start=1):
        q = " ".join(f"{units.to_shown(v, True, angle_unit):7.{2 if angle_unit == 'deg' else 4}f}"
                     for v in pose.q)
        # Fixed decimals keep the column aligned: 1e-6° or 1e-8 rad (about 0.02 µm at 1 m).
        decimals = 6 if angle_unit == "deg" else 8
        angle = f"{units.to_shown(pose.max_angle, True, angle_unit):>16.{decimals}f} " \
            if pose.max_angle is not None else ""
        lines.append(
            f"{k:>4}  {q:<44} {pose.combinations:>12,} {pose.max_distance:>13.6f} {angle}"
            f"{pose.outside:>8,} {pose.outside_percent:>7.3f}  {'pass' if pose.passed else 'FAIL'}"
        )
    worst = result.poses[result.worst_pose]
    lines += [
        "",
        f"Largest distance {result.max_distance:.6f} mm at pose {result.worst_pose + 1}; worst "
        f"combination #{worst.worst_index + 1}: "
        + ", ".join(_worst_deviation(p, v, angle_unit, robot) for p, v in worst.worst.items()),
    ]
    if result.max_angle is not None and result.worst_angle_pose is not None:
        turned = result.poses[result.worst_angle_pose]
        lines.append(
            f"Largest angle {_angle(result.max_angle, angle_unit)} (limit "
            f"{_angle(result.angle_limit, angle_unit)}) at pose {result.worst_angle_pose + 1}; worst "
            f"combination #{(turned.worst_angle_index or 0) + 1}: "
            + ", ".join(_worst_deviation(p, v, angle_unit, robot)
                        for p, v in (turned.worst_angle or {}).items()))
    inside = "inside the sphere and within the angle limit" if limited else "inside the sphere"
    outside = "lie outside r or beyond the angle limit" if limited else "lie outside r"
    lines.append(
        f"Verdict: {'PASS' if result.passed else 'FAIL'} at the {len(result.poses)} survey poses — "
        + (f"every combination lies {inside}" if result.passed else
           f"{result.outside:,} combinations {outside}"
           + (f" ({result.outside_angle:,} beyond the angle limit)" if limited else "")))
    return "\n".join(lines)


def _angle(value: float | None, angle_unit: str) -> str:
    """An angle (rad) in the project's unit with its symbol, to 6 significant digits."""
    return units.value_text(float(value or 0.0), True, angle_unit)


def _worst_deviation(pid: str, value: float, angle_unit: str, robot: SerialRobot | None) -> str:
    if robot is None:
        return f"{pid} {value:+.6g}"
    angular = is_angular(robot, pid)
    symbol = units.unit_symbol(angular, angle_unit)
    shown = units.deviation_text(value, angular, angle_unit)
    return f"{pid} {shown}{symbol}" if symbol == "°" else f"{pid} {shown} {symbol}"


def format_workspace(workspace: WorkspaceResult, angle_unit: str = "deg") -> str:
    """The workspace search as readable lines (with an orientation limit: the worst angle too)."""
    worst = workspace.worst
    q = " ".join(f"{math.degrees(v):7.2f}" for v in worst.q)
    bound = "corner" if workspace.bound == "corner_max" else "triangle"
    if workspace.angle_limit is not None and workspace.worst_angle is not None:
        turned = workspace.worst_angle
        q_angle = " ".join(f"{math.degrees(v):7.2f}" for v in turned.q)
        limit = angle_text(workspace.angle_limit, angle_unit)
        return "\n".join([
            f"Workspace: {workspace.screened:,} random poses over the joint ranges screened by the linear "
            f"{bound} bounds of the distance and the rotation angle, score max(distance/r, "
            f"angle/limit) (seed {workspace.seed}); {workspace.exceeding:,} exceed a limit by them",
            f"Largest distance found {workspace.max_distance:.6f} mm (r = {workspace.radius:g} mm) at "
            f"q [deg] {' '.join(f'{math.degrees(v):7.2f}' for v in workspace.worst_distance.q)}"
            if workspace.worst_distance is not None else "",
            f"Largest angle found {angle_text(workspace.max_angle, angle_unit)} (limit {limit}) at "
            f"q [deg] {q_angle} ({turned.outside_angle or 0:,} of {turned.combinations:,} "
            f"combinations beyond the limit, {workspace.levels} levels)",
            f"Worst pose by the score [deg] {q}",
            "Workspace search: " + ("no pose beyond r or the orientation limit found (searched, not "
                                    "certified; --scope workspace certifies)" if workspace.passed else
                                    "FAIL — a pose beyond r or the orientation limit"),
        ])
    return "\n".join([
        f"Workspace: {workspace.screened:,} random poses over the joint ranges screened by the linear "
        f"{bound} bound (seed {workspace.seed}); {workspace.exceeding:,} exceed r by it "
        f"(largest bound {workspace.max_bound:.6f} mm)",
        f"Worst pose found [deg] {q}: largest distance {worst.max_distance:.6f} mm "
        f"({worst.outside:,} of {worst.combinations:,} combinations outside, {workspace.levels} levels)",
        "Workspace search: " + ("no pose above r found (searched, not certified; --scope workspace "
                                "certifies)" if workspace.passed else "FAIL — a pose above r"),
    ])


def format_box_gap(gaps: list[GridGap]) -> str:
    """The grid's maximum against the continuous tolerance box (issue 16 item 3)."""
    worst = max(range(len(gaps)), key=lambda k: gaps[k].box_upper_bound)
    g = gaps[worst]
    held = all(x.box_passed for x in gaps)
    return (f"Between the grid points: over the continuous tolerance box the distance is at most "
            f"{g.box_upper_bound:.6f} mm (pose {worst + 1}; grid max {g.grid_max:.6f} mm, gap "
            f"{g.gap:.6f} mm, second-order remainder {g.remainder:.3g} mm) — "
            + ("the whole box is inside r at every survey pose" if held else
               "the box is not proven inside r at every survey pose"))


