"""``robotol transfer P --target T --radius R [--json] [-o OUT]``: similarity transfer.

``P``'s first study is the solved sample robot; every study of ``T`` is a
target robot with its survey poses. ``--radius`` sets the required radius of
every target (omitted: each target's own radius). ``--json`` prints, for the
first target, ``{"tolerances", "check", "working", ...}`` at the top level and
one such object per target under ``"robots"`` (with ``"name"``), plus the
family ``"summary"``. ``-o OUT`` saves a project (atomically) holding the
sample first, then the transferred targets, with ``P``'s settings.

In workspace scope (``--scope``; default when the targets carry joint ranges) the
transfer's working, r_C and the intermediate robots stay per the paper; a final
workspace auto-fix of each target (cutting planes, then the certificate) is a
separate, listed step: each robot's document gains ``"workspace_autofix"`` (its
rounds and tolerances), ``"workspace"`` (the certificate), ``"survey_tolerances"``
(the paper's transfer result) and ``"tolerances"`` becomes the final set.

With ``--yield Y`` (or the sample project's yield target) the similarity transfer runs without
its worst-case auto-fix and each target is then auto-fixed to the yield target at its survey
poses (:mod:`.transfer_yield`).
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING

from robotol.app.cli.common import (
    CommandError,
    ProgressBar,
    add_scope_arguments,
    certificate_options,
    load,
    print_json,
    save_output,
    study_scope,
)
from robotol.core.model import Project, RobotStudy, SerialRobot

if TYPE_CHECKING:
    from robotol.core.allocation.workspace_allocation import WorkspaceAllocationResult
    from robotol.core.model import Tolerance
    from robotol.core.similarity.transfer import FamilyResult, TransferResult
    from robotol.core.similarity.working import ScalingRow


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "transfer", help="transfer a solved robot's tolerances to robots of the same structure")
    parser.add_argument("project", help="project file or sample:NAME whose first robot is the sample")
    parser.add_argument("--target", required=True,
                        help="project file or sample:NAME holding the target robot(s) and their poses")
    parser.add_argument("--radius", type=float, default=None,
                        help="required radius of the target(s), mm (default: each target's own)")
    parser.add_argument("--levels", type=int, default=None,
                        help="levels of the final exact check (default: P's check setting)")
    # Defaults None (set in run from robotol.core.similarity.transfer): --help must not import scipy.
    parser.add_argument("--radius-levels", type=int, default=None,
                        help="levels of the check that finds r_C in Problem 3 (default 2: corners)")
    parser.add_argument("--step", type=float, default=None,
                        help="r_C is rounded up to a multiple of this, mm (default 0.1)")
    parser.add_argument("--no-autofix", action="store_true",
                        help="report failing poses instead of narrowing the tolerances")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.add_argument("-o", "--output", default=None,
                        help="write a project with the sample and the transferred targets")
    add_scope_arguments(parser)
    from robotol.app.cli.allocate import add_samples_argument

    add_samples_argument(parser)
    from robotol.app.cli.allocate_yield import add_arguments as add_yield_arguments

    add_yield_arguments(parser)  # --yield Y: transfer by similarity, then the yield auto-fix (issue 28)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from robotol.core.similarity.transfer import DEFAULT_RADIUS_LEVELS, DEFAULT_RADIUS_STEP, transfer_family

    if args.radius_levels is None:
        args.radius_levels = DEFAULT_RADIUS_LEVELS
    if args.step is None:
        args.step = DEFAULT_RADIUS_STEP
    project = load(args.project)
    if not project.studies:
        raise CommandError(f"{args.project}: the project has no serial robot to transfer from")
    targets_project = load(args.target)
    if not targets_project.studies:
        raise CommandError(f"{args.target}: the project has no serial target robot")
    sample = project.main
    targets = list(targets_project.studies)
    if args.radius is not None:
        if not 0 < args.radius < float("inf"):
            raise CommandError(f"--radius must be a finite number > 0 mm, got {args.radius:g}")
        targets = [replace(t, radius=args.radius) for t in targets]
    levels = args.levels if args.levels is not None else project.check.levels
    for flag, value in (("--levels", levels), ("--radius-levels", args.radius_levels)):
        if value < 2:
            raise CommandError(f"{flag} must be >= 2, got {value}")
    if not args.step > 0:
        raise CommandError(f"--step must be > 0 mm, got {args.step:g}")
    from robotol.app.cli.allocate_yield import wants_yield

    by_yield = wants_yield(args, project)
    try:
        family = transfer_family(
            sample, targets, project.allocation, levels=levels, radius_levels=args.radius_levels,
            radius_step=args.step, autofix=not args.no_autofix and not by_yield,
            max_combinations=project.check.max_combinations,
            progress=None if args.json else ProgressBar("transferring"),
        )
    except ValueError as exc:  # StructureMismatch, TooManyCombinations, an unsolved sample, ...
        raise CommandError(f"{args.project} -> {args.target}: {exc}") from None
    scope = study_scope(args, project, None) if args.scope or project.check.scope else \
        study_scope(args, targets_project, None)
    if by_yield:
        from robotol.app.cli.transfer_yield import run_yield_transfer

        return run_yield_transfer(args, project, family, scope, family_document=family_document_and_entries,
                                  format_report=format_report, output_project=output_project)
    budget, time_limit = certificate_options(args)
    final: list[WorkspaceAllocationResult] = []
    if scope == "workspace":
        from robotol.app.cli.allocate import samples_option

        samples = samples_option(args)
        final = [_workspace_autofix(r.study, project, levels, budget, time_limit, args.json, samples)
                 for r in family.results]
    if args.output:
        save_output(args.output, output_project(project, family, [f.robot for f in final]))
    passed = family.passed and all(f.passed for f in final)
    if args.json:
        doc, robots = family_document_and_entries(family)
        doc["scope"] = scope
        if final:
            for entry, result, fix in zip(robots, family.results, final, strict=True):
                entry.update(_workspace_entry(entry, result.passed, fix))
            doc.update({k: robots[0][k] for k in ("tolerances", "survey_tolerances", "workspace_autofix",
                                                   "workspace", "passed")})
            doc["passed"] = passed
        print_json(doc)
    else:
        print(format_report(family))
        for fix in final:
            print(_format_workspace_step(fix))
        if final:
            print(f"Verdict (survey poses and workspace, every target): {'PASS' if passed else 'FAIL'}")
        if args.output:
            print(f"\nSaved {args.output}")
    return 0 if passed else 1


def _workspace_autofix(study: RobotStudy, project: Project, levels: int, budget: int,
                       time_limit: float | None, quiet: bool,
                       samples: int | None) -> WorkspaceAllocationResult:
    """The separate, listed step of workspace scope: the target's auto-fix over its joint ranges."""
    from robotol.app.cli.allocate import over_workspace
    from robotol.core.allocation.first_allocation import autofix

    bar = None if quiet else ProgressBar(f"workspace {study.robot.name}")
    return over_workspace(autofix, study, project.allocation, levels, project.check.max_combinations,
                          budget, time_limit, bar, samples=samples)


def _workspace_entry(entry: Mapping[str, object], survey_passed: bool,
                     fix: WorkspaceAllocationResult) -> dict[str, object]:
    from robotol.app.cli.allocate import workspace_entries
    from robotol.core.model import tolerances_to_dict

    given = fix.rounds[0].survey_poses
    extra = workspace_entries(fix, given)
    return {
        "survey_tolerances": entry["tolerances"], "tolerances": tolerances_to_dict(fix.tolerances),
        "workspace_autofix": {"rounds": extra["rounds"], "added_poses": extra["added_poses"],
                              "search": extra["workspace_search"],
                              "check": fix.allocation.check.to_dict(), "given_poses": given},
        "workspace": extra["workspace"], "passed": bool(survey_passed and fix.passed),
    }


def _format_workspace_step(fix: WorkspaceAllocationResult) -> str:
    from robotol.app.cli.allocate import format_tolerances, format_workspace_rounds

    given = fix.rounds[0].survey_poses
    return "\n".join([f"Workspace auto-fix of {fix.robot.name} (a separate step, not the paper's):",
                      *format_tolerances(fix.robot, fix.tolerances),
                      format_workspace_rounds(fix, given)]) + "\n"


# ---- Public API


def family_document(family: FamilyResult) -> dict[str, object]:
    """The JSON document: the first target's keys at the top, every target under ``robots``."""
    return family_document_and_entries(family)[0]


def family_document_and_entries(family: FamilyResult) -> tuple[dict[str, object], list[dict[str, object]]]:
    """:func:`family_document` and its ``robots`` list (one entry per target, to add keys to)."""
    doc = family.results[0].to_dict()
    doc["sample"] = family.sample
    doc["passed"] = family.passed
    doc["summary"] = [dict(row) for row in family.summary]
    robots = [r.to_dict() for r in family.results]
    doc["robots"] = robots
    return doc, robots


def output_project(project: Project, family: FamilyResult,
                   final: Sequence[SerialRobot] = ()) -> Project:
    """The sample study first, then each transferred target (renamed if it clashes); ``final``
    replaces the targets' robots (the workspace auto-fix's result)."""
    studies: list[RobotStudy] = [project.main]
    taken = {project.main.robot.name}
    for k, result in enumerate(family.results):
        study = result.study if k >= len(final) else result.study.with_robot(final[k])
        name = study.robot.name
        if name in taken:
            name = f"{name} (r={study.radius:g})"
            suffix = 2
            while name in taken:
                name = f"{study.robot.name} (r={study.radius:g}, {suffix})"
                suffix += 1
            study = study.with_robot(replace(study.robot, name=name))
        taken.add(name)
        studies.append(study)
    return Project(
        name=f"{project.name} — family transfer", studies=tuple(studies), check=project.check,
        allocation=project.allocation,
        notes=f"Tolerances of {family.sample} transferred by robotol transfer (serial paper §IV-§V).",
    )


def format_report(family: FamilyResult) -> str:
    """The working and the summary table as text."""
    lines: list[str] = []
    for result in family.results:
        lines += _format_one(result) + [""]
    lines.append(f"{'robot':<20} {'r [mm]':>7} {'problem':>7} {'max dist [mm]':>13} "
                 f"{'cost':>12}  verdict")
    for row in family.summary:
        lines.append(f"{row['robot']:<20} {row['radius']:>7g} {row['problem']:>7} "
                     f"{row['max_distance']:>13.6f} {row['cost']:>12.6g}  {row['verdict']}")
    return "\n".join(lines)


# ---- Private API


def _format_one(result: TransferResult) -> list[str]:
    w = result.working
    lines = [
        f"Transfer {w.sample} (r = {w.sample_radius:g} mm) -> {result.name} "
        f"(r = {result.study.radius:g} mm): Problem {result.problem}",
        f"  k = {w.k:.6g} (Eq. 8), k_r = {w.kr:.6g} (Eq. 9)"
        + ("" if w.similar else "; not similar: " + w.differences[0]),
    ]
    inter = w.intermediate
    if inter is not None:
        lines.append(f"  intermediate robot {inter.name}: r = {inter.radius:g} mm")
        lines += _format_rows(inter.rows, "    ")
        search = inter.radius_search
        if search is not None:
            lines.append(f"    exact check at {search.levels} levels: max distance "
                         f"{search.found:.6f} mm -> r_C = {search.chosen:g} mm "
                         f"(step {search.step:g})")
        lines.append(f"  m = {w.m:g} mm, i1 = {w.i1}, i2 = {w.i2}, i2/i1 = {w.factor:.6g}; "
                     f"joint tolerances {w.joint_rule}")
    lines += _format_rows(w.rows, "  ")
    first = w.first_approximation.check
    lines.append(f"  exact check ({first.levels} levels): max distance "
                 f"{first.max_distance:.6f} mm, "
                 + ("pass" if first.passed else f"fails at poses {first.failing_poses()}"))
    fix = w.autofix
    if fix.applied:
        changed = ", ".join(f"{c.parameter} {_pair(c.before)} -> {_pair(c.after)}"
                            for c in fix.changed) or "nothing"
        lines.append(f"  auto-fix ({fix.steps} steps) changed: {changed}")
    elif fix.message:
        lines.append(f"  auto-fix: {fix.message}")
    lines.append(f"  verdict: {result.verdict} (max distance {result.check.max_distance:.6f} mm"
                 + (f", failing poses {list(w.failing_poses)}" if w.failing_poses else "") + ")")
    return lines


def _format_rows(rows: Sequence[ScalingRow], indent: str) -> list[str]:
    lines = [f"{indent}{'param':<7} {'from':>22} {'factor':>9} {'to':>22}  rule"]
    for row in rows:
        lines.append(f"{indent}{row.parameter:<7} {_pair(row.before):>22} {row.factor:>9.6g} "
                     f"{_pair(row.after):>22}  {row.rule}")
    return lines


def _pair(tolerance: Tolerance | None) -> str:
    if tolerance is None:
        return "-"
    lower, upper = tolerance.lower, tolerance.upper
    if lower == -upper:
        return f"±{upper:.6g}"
    return f"{lower:+.6g}/{upper:+.6g}"
