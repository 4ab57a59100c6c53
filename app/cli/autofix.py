"""``robotol autofix P [--scope survey|workspace] [--json] [-o OUT]``: narrow until every
combination is inside r, then loosen; in workspace scope inside the cutting-plane loop
(see :mod:`robotol.app.cli.allocate`). With ``--yield Y`` (or the project's yield target) the
criterion is the verified yield at every survey pose instead (:mod:`.autofix_yield`)."""

from __future__ import annotations

import argparse
import functools
from typing import TYPE_CHECKING

from robotol.app.cli.allocate import add_common_arguments, format_tolerances, run_and_report
from robotol.app.cli.common import angle_text
from robotol.core import units
from robotol.core.model import AllocationSettings, RobotStudy
from robotol.core.workspace.scope import survey_phrase

if TYPE_CHECKING:
    from robotol.core.allocation.first_allocation import AutofixResult


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "autofix", help="narrow failing tolerances (Eq. 7) until the exact check passes, then loosen")
    add_common_arguments(parser)
    parser.add_argument("--no-loosen", action="store_true",
                        help="stop once the set passes (no economical loosening)")
    parser.add_argument("--relative", action="store_true",
                        help="the loosest tolerance is the largest relative to its size (default: absolute)")
    from robotol.app.cli.allocate_yield import add_arguments as add_yield_arguments

    add_yield_arguments(parser)  # --yield Y: narrow until each pose's verified yield >= Y (issue 28)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from robotol.app.cli.allocate_yield import wants_yield
    from robotol.app.cli.common import load
    from robotol.core.allocation.first_allocation import autofix

    if wants_yield(args, load(args.project)):
        from robotol.app.cli.autofix_yield import run_yield_autofix

        return run_yield_autofix(args)
    job = functools.partial(autofix, loosen=not args.no_loosen,
                            narrow_by="relative" if args.relative else "absolute")
    return run_and_report(args, job, "auto-fix", format_report)


def format_report(study: RobotStudy, settings: AllocationSettings, result: AutofixResult,
                  angle_unit: str = "deg") -> str:
    """The auto-fix steps and the final set as a readable table (angles in ``angle_unit``)."""
    limited = study.max_angle is not None
    symbol = units.angle_symbol(angle_unit)
    lines = [
        f"Robot {study.robot.name}: auto-fix, r = {study.radius:g} mm"
        + (f", orientation limit {angle_text(study.max_angle, angle_unit)}" if limited else ""),
        "",
        f"{'step':>4}  {'action':<7} {'max dist [mm]':>13} "
        + (f"{'max angle [' + symbol + ']':>16} " if limited else "")
        + f"{'outside':>9} {'verdict':<7}  {'cost':>9}  changed",
    ]
    for step in result.steps:
        changed = ", ".join(step.changed) if len(step.changed) <= 6 else f"{len(step.changed)} parameters"
        angle = f"{units.number(units.to_shown(step.max_angle or 0.0, True, angle_unit)):>16} " \
            if limited else ""
        lines.append(
            f"{step.index:>4}  {step.action:<7} {step.max_distance:>13.6f} {angle}{step.outside:>9,} "
            f"{'pass' if step.passed else 'FAIL':<7}  {step.cost:>9.5g}  {changed}"
            + (f"  ({step.note})" if step.note else ""))
    lines += ["", "Final tolerances:", *format_tolerances(study.robot, result.tolerances, angle_unit), ""]
    check = result.check
    lines += [
        f"Largest distance {result.check.max_distance:.6f} mm at pose {result.check.worst_pose + 1}",
        *([] if check.angle_limit is None or check.worst_angle_pose is None else [
            f"Largest angle {angle_text(check.max_angle, angle_unit)} (limit "
            f"{angle_text(check.angle_limit, angle_unit)}) at pose {check.worst_angle_pose + 1}"]),
        f"Cost {result.cost_before:.6g} -> {result.cost_after:.6g}",
        f"Verdict: {'PASS' if result.passed else 'FAIL'} {survey_phrase(len(result.check.poses))} — "
        f"{result.message}",
    ]
    return "\n".join(lines)
