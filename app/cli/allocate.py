"""``robotol allocate P [--scope survey|workspace] [--json] [-o OUT]``: the first allocation.

In survey scope the allocation holds at the survey poses (serial paper §III.II).
In workspace scope (default when joint ranges are given) it is repeated with the
worst poses of the joint ranges added as survey poses (cutting planes,
:func:`robotol.core.allocation.workspace_allocation.allocate_over_workspace`) until the
search finds none failing, then certified (:func:`robotol.core.workspace.certificate.certify_workspace`);
the JSON adds ``"scope"``, ``"workspace"`` (the certificate), ``"workspace_search"``,
``"rounds"``, ``"added_poses"``, ``"verdict"`` (``"pass"``, ``"fail"`` or ``"not_proven"``)
and ``"reason"`` (why the loop stopped), ``"message"`` says the same as the verdict, and
``"passed"`` means the survey poses and the workspace hold. The loop cuts (adds the failing
or worst pose as a survey pose) until CERTIFIED or a stated reason; the added poses are saved
with ``-o``. Exit codes (DESIGN.md): 0 pass or certified, 1 fails, 4 not proven.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

from robotol.app.cli.common import (
    CommandError,
    ProgressBar,
    add_max_angle_argument,
    add_scope_arguments,
    angle_text,
    certificate_options,
    load,
    print_json,
    save_output,
    select_study,
    study_scope,
    with_max_angle,
)
from robotol.core import units
from robotol.core.model import AllocationSettings, Project, RobotStudy, SerialRobot, Tolerance, is_angular
from robotol.core.workspace.scope import survey_phrase

if TYPE_CHECKING:
    from robotol.core.allocation.first_allocation import AllocationResult
    from robotol.core.allocation.workspace_allocation import WorkspaceAllocationResult
    from robotol.core.progress import ProgressCallback


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "allocate", help="first allocation of link and joint tolerances (GRG), then the exact check")
    add_common_arguments(parser)
    from robotol.app.cli.allocate_yield import add_arguments as add_yield_arguments

    add_yield_arguments(parser)
    parser.set_defaults(run=run)


def add_common_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments ``allocate`` and ``autofix`` share (they override the project's settings)."""
    parser.add_argument("project", help="project file or sample:NAME")
    parser.add_argument("--robot", default=None, help="robot of the project (default: first)")
    parser.add_argument("--levels", type=int, default=None,
                        help="levels per parameter of the exact checks (default: the project's)")
    parser.add_argument("--link-share", type=float, default=None,
                        help="fraction of r given to the link group (default: the project's, 0.5)")
    parser.add_argument("--encoders", default=None, metavar="N[,N...]",
                        help="joint tolerances on encoder resolutions 2pi/N, e.g. 16000,20000,131072")
    parser.add_argument("--iso-grades", action="store_true",
                        help="round link tolerances down to ISO 286 IT grades")
    parser.add_argument("--link-grid", type=float, default=None, metavar="MM",
                        help="round link half-widths down to this grid (mm)")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.add_argument("-o", "--output", default=None, metavar="OUT",
                        help="write the project with the resulting tolerances to OUT")
    add_max_angle_argument(parser)
    add_scope_arguments(parser)
    add_samples_argument(parser)


def add_samples_argument(parser: argparse.ArgumentParser) -> None:
    """``--samples N``: the random poses each round of the workspace loop searches."""
    parser.add_argument("--samples", type=int, default=None, metavar="N",
                        help="random poses of the joint ranges each workspace round searches "
                             "(default 100,000)")


def samples_option(args: argparse.Namespace) -> int | None:
    """``--samples``, checked (``None``: the search's default)."""
    if args.samples is not None and args.samples < 1:
        raise CommandError(f"--samples must be >= 1, got {args.samples}")
    return args.samples


def study_and_settings(args: argparse.Namespace) -> tuple[Project, int, RobotStudy, AllocationSettings, int]:
    """The project, the index and study to work on, the settings with overrides, the levels."""
    project = load(args.project)
    index, study = select_study(project, args.project, args.robot)
    study = with_max_angle(args, project, study)
    levels = args.levels if args.levels is not None else project.check.levels
    if levels < 2:
        raise CommandError(f"--levels must be >= 2, got {levels}")
    changes: dict[str, Any] = {}  # AllocationSettings fields, checked by its __post_init__
    if args.link_share is not None:
        changes["link_share"] = args.link_share
    if args.encoders:
        try:
            changes["encoder_counts"] = tuple(int(v) for v in args.encoders.split(","))
        except ValueError:
            raise CommandError(
                f"--encoders: expected counts like 16000,20000, got {args.encoders!r}") from None
    if args.iso_grades:
        changes["iso_grades"] = True
    if args.link_grid is not None:
        changes["link_grid"] = args.link_grid
    try:
        settings = dataclasses.replace(project.allocation, **changes)
    except ValueError as exc:
        raise CommandError(f"{args.project}: settings with the command-line overrides: {exc}") from None
    return project, index, study, settings, levels


def run_and_report(args: argparse.Namespace, job: Callable[..., object], label: str,
                   text: Callable[[RobotStudy, AllocationSettings, Any, str], str]) -> int:
    """What ``allocate`` and ``autofix`` share: run ``job(study, settings, levels=, max_combinations=,
    progress=)`` (in workspace scope inside the cutting-plane loop), write ``-o``, print the JSON
    document or ``text(study, settings, result, angle_unit)`` (the project's unit); exit 0 on a
    pass."""
    project, index, study, settings, levels = study_and_settings(args)
    scope = study_scope(args, project, study)
    budget, time_limit = certificate_options(args)
    loop = None
    try:
        if scope == "workspace":
            loop = over_workspace(job, study, settings, levels, project.check.max_combinations,
                                   budget, time_limit, None if args.json else ProgressBar(label),
                                   samples=samples_option(args))
            result = loop.allocation
        else:
            result = job(study, settings, levels=levels, max_combinations=project.check.max_combinations,
                         progress=None if args.json else ProgressBar(label))
    except ValueError as exc:  # AllocationError, TooManyCombinations, NothingToVerify, ...
        raise CommandError(f"{args.project}: {exc}") from None
    passed = result.passed if loop is None else loop.passed
    if args.output:  # in workspace scope with the poses the loop added (its cuts)
        saved = study.with_robot(result.robot) if loop is None else loop.study
        save_output(args.output, project.replace_study(index, saved))
    if args.json:
        doc = {**result.to_dict(), "robot": study.robot.name, "radius": study.radius, "scope": scope}
        if loop is not None:
            doc.update(workspace_entries(loop, len(study.poses)))
            doc["passed"] = passed
            doc["verdict"] = _JSON_VERDICT[loop.verdict]
            doc["reason"] = loop.reason
            if "message" in doc:  # the survey step's words, under the loop's verdict
                doc["survey_message"] = doc["message"]
                word = _VERDICT_WORD[loop.verdict]
                doc["message"] = loop.reason if loop.reason.startswith(word) else f"{word}: {loop.reason}"
        print_json(doc)
    else:
        body = text(study, settings, result, project.display.angle_unit)
        if loop is not None:  # the survey step's verdict is not the command's
            body = "\n".join("Survey-pose verdict: " + line[len("Verdict: "):] if line.startswith("Verdict: ")
                              else line for line in body.split("\n"))
        print(body)
        if loop is not None:
            print(format_workspace_rounds(loop, len(study.poses), project.display.angle_unit))
        if args.output:
            print(f"Wrote {args.output}")
    if loop is not None:
        return loop.exit_code
    return 0 if passed else 1


#: The loop's verdict in the JSON ``"verdict"`` key (as ``check``'s) and in words.
_JSON_VERDICT = {"certified": "pass", "pass": "pass", "fails": "fail", "not_proven": "not_proven"}
_VERDICT_WORD = {"certified": "CERTIFIED", "pass": "PASS (searched)", "fails": "FAILS",
                 "not_proven": "NOT PROVEN"}


def over_workspace(job: Callable[..., object], study: RobotStudy, settings: AllocationSettings, levels: int,
                    max_combinations: int, budget: int, time_limit: float | None,
                    progress: ProgressBar | None, samples: int | None = None) -> WorkspaceAllocationResult:
    """``job`` in the cutting-plane loop over the joint ranges, then the certificate."""
    from robotol.core.allocation.workspace_allocation import allocate_over_workspace
    from robotol.core.workspace.search import DEFAULT_SAMPLES

    def solve(current: RobotStudy, settings: AllocationSettings, *, levels: int,
              progress: ProgressCallback | None) -> object:
        return job(current, settings, levels=levels, max_combinations=max_combinations, progress=progress)

    return allocate_over_workspace(study, settings, allocator=solve, levels=levels, progress=progress,
                                   max_combinations=max_combinations, certify=True, budget=budget,
                                   time_limit=time_limit,
                                   samples=DEFAULT_SAMPLES if samples is None else samples)


def workspace_entries(loop: WorkspaceAllocationResult, given: int) -> dict[str, object]:
    """The JSON keys of a workspace-scope run: the certificate, the last search, the rounds."""
    added = [list(q) for q in loop.study.poses[given:]]
    doc: dict[str, object] = {"workspace_search": loop.workspace.to_dict(),
                           "rounds": [r.to_dict() for r in loop.rounds], "added_poses": added}
    if loop.certificate is not None:
        doc["workspace"] = _finite(loop.certificate.to_dict())
    else:  # the search still found a failing pose after the last round
        worst = loop.workspace.worst
        doc["workspace"] = {
            "verdict": "fails", "upper_bound": None, "screened": loop.workspace.screened,
            "exceeding": loop.workspace.exceeding, "radius": loop.study.radius,
            "worst": {"q": list(worst.q), "distance": worst.max_distance, "deviation": dict(worst.worst),
                      "outside": worst.outside, "combinations": worst.combinations,
                      "angle": worst.max_angle},
            "angle_limit": loop.workspace.angle_limit,
            "reason": f"the workspace search still finds a failing pose after {len(loop.rounds)} rounds",
        }
    return doc


def _finite(value: object) -> object:
    """The document with every non-finite number (a bound that never closed) as null: JSON has no ∞."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    return value


def format_workspace_rounds(loop: WorkspaceAllocationResult, given: int, angle_unit: str = "rad") -> str:
    """The cutting-plane rounds and the workspace verdict as text (angles in ``angle_unit``)."""
    from robotol.core.workspace.scope import workspace_verdict_line

    limited = loop.workspace.angle_limit is not None
    symbol = units.angle_symbol(angle_unit)
    angle_head = f" {'worst angle [' + symbol + ']':>16}" if limited else ""
    lines = ["", f"Workspace rounds (cutting planes; {given} survey poses given):",
             f"{'round':>5} {'poses':>5} {'worst found [mm]':>16}{angle_head} {'search':>6} "
             f"{'certificate':>11}"]
    for r in loop.rounds:
        angle = f" {units.number(units.to_shown(r.worst_angle or 0.0, True, angle_unit)):>16}" \
            if limited else ""
        lines.append(f"{r.round:>5} {r.survey_poses:>5} {r.worst_distance:>16.6f}{angle} "
                     f"{'pass' if r.passed else 'FAIL':>6} {r.certificate or '-':>11}")
    if loop.certificate is not None:
        lines.append("Workspace verdict: " + workspace_verdict_line(loop.certificate, angle_unit))
    else:
        angle = "" if not limited else \
            f" and {angle_text(loop.workspace.max_angle, angle_unit)} (limit " \
            f"{angle_text(loop.workspace.angle_limit, angle_unit)})"
        lines.append(f"Workspace verdict: FAILS over the workspace (joint ranges): the search still finds "
                     f"{loop.workspace.max_distance:.6f} mm{angle} after {len(loop.rounds)} rounds")
    lines.append(f"Stopped: {loop.reason}")
    lines.append(f"Verdict (survey poses and workspace): {_VERDICT_WORD[loop.verdict]}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from robotol.app.cli.allocate_yield import run_yield, wants_yield
    from robotol.core.allocation.first_allocation import allocate

    if wants_yield(args, load(args.project)):  # --yield Y or the project's target: issue 28
        return run_yield(args, study_and_settings)
    return run_and_report(args, allocate, "allocating", format_report)


def format_tolerance(robot: SerialRobot, pid: str, tol: Tolerance, angle_unit: str = "deg") -> str:
    """``"±0.15 mm"``, ``"±0.0225172°"``: the tolerance in mm or ``angle_unit``."""
    return units.tolerance_text(tol.lower, tol.upper, is_angular(robot, pid), angle_unit, with_unit=True)


def format_tolerances(robot: SerialRobot, tolerances: Mapping[str, Tolerance],
                      angle_unit: str = "deg") -> list[str]:
    return [f"  {pid:<7} {format_tolerance(robot, pid, tol, angle_unit)}" for pid, tol in tolerances.items()]


def format_report(study: RobotStudy, settings: AllocationSettings, result: AllocationResult,
                  angle_unit: str = "deg") -> str:
    """The allocation as a readable table (angles in ``angle_unit``)."""
    robot = study.robot
    lines = [
        f"Robot {robot.name}: first allocation, r = {study.radius:g} mm"
        + ("" if study.max_angle is None else
           f", orientation limit {angle_text(study.max_angle, angle_unit)}")
        + f", links {settings.link_share:g}·r, "
        f"joints {1 - settings.link_share:g}·r; cost Σ c·size^{settings.cost_exponent:g}/width",
        "",
        f"{'param':<7} {'nominal':>10} {'GRG optimum':>14} {'allocated':>18} {'rounding':>10}",
    ]
    for group in (result.link_group, result.joint_group):
        if group is None:
            continue
        for pid, h_opt in zip(group.parameters, group.optimum.half_widths, strict=True):
            angular = is_angular(robot, pid)
            nominal = "" if pid.startswith("q") else units.value_text(robot.nominal(pid), angular, angle_unit)
            half = group.half_widths[pid]
            allocated = units.tolerance_text(-half, half, angular, angle_unit, with_unit=True)
            rounding = group.rounding.get(pid, "")
            if units.encoder_counts(rounding) is not None:
                rounding = f"2π/{units.encoder_counts(rounding)}"
            optimum = units.tolerance_text(-h_opt, h_opt, angular, angle_unit)
            lines.append(f"{pid:<7} {nominal:>10} {optimum:>14} {allocated:>18} {rounding:>10}")
    lines.append("")
    for group in (result.link_group, result.joint_group):
        if group is None:
            continue
        solver = group.optimum.result
        turned = "" if group.angle_share is None else \
            f", rotation {angle_text(group.max_angle, angle_unit)} of " \
            f"{angle_text(group.angle_share, angle_unit)}"
        lines.append(
            f"{group.name.capitalize()} group: GRG {'converged' if solver.success else 'did not converge'} "
            f"in {solver.nit} iterations; exact worst case alone {group.max_distance:.6f} mm of "
            f"{group.share:g} mm{turned}" + (f" (scaled by {group.factor:.4g})" if group.factor < 1 else ""))
        lines += [f"  note: {n}" for n in group.notes]
    check = result.check
    outside = check.outside
    lines += [
        f"Combined exact check: {check.combinations:,} combinations at {len(check.poses)} poses, "
        f"largest distance {check.max_distance:.6f} mm at pose {check.worst_pose + 1}, "
        f"{outside:,} outside r" + ("" if check.angle_limit is None else " or beyond the orientation limit"),
        *([] if check.angle_limit is None or check.worst_angle_pose is None else [
            f"Largest angle {angle_text(check.max_angle, angle_unit)} (limit "
            f"{angle_text(check.angle_limit, angle_unit)}) at pose {check.worst_angle_pose + 1}, "
            f"{check.outside_angle or 0:,} combinations beyond it"]),
        f"Cost: {result.cost:.6g}",
        f"Verdict: {'PASS' if result.passed else 'FAIL'} {survey_phrase(len(check.poses))}"
        + ("" if result.passed else " (run autofix)"),
    ]
    return "\n".join(lines)
