"""``robotol export P OUT.xlsx``: the project, its exact check and the Solver sheet as a workbook.

``OUT.csv`` with ``--table NAME`` writes one table instead (robot, requirement,
poses, settings, results, combinations). The exact check runs first (its results
fill the Results and Combinations sheets) unless ``--no-results``.

``--workspace [--samples N] [--map-joints X,Y] [--map-steps S]`` also searches
the main robot's joint ranges for the worst pose and maps the linear worst-case
error over joints X and Y at the worst pose found on an S × S grid
(:func:`robotol.core.workspace.search.verify_workspace`, the defaults of
:mod:`robotol.core.workspace.search`: N = 100,000 as ``robotol check --workspace``,
seed 0, joints 2,3, S = 41): the Workspace and Accuracy map sheets.

``--scope workspace`` (default when joint ranges are given) also certifies every
checked robot over its joint ranges (:func:`robotol.core.verification.verify_study`) and
prints each verdict. The exit code is 0 once the file is written (the verdicts are
printed), 3 when a robot has nothing to verify (no toleranced parameter).

``--allocate`` (serial: the first allocation of the main robot, its tolerances also
fill the Solver sheet; delta: the design of Eqs. 20-21), ``--autofix`` (the main
robot's auto-fix steps) and ``--transfer [T]`` (the main robot's tolerances moved to
the robots of T, or to the project's other robots) compute those results at the
survey poses and add their sheets (Allocation, Autofix, Transfer, Delta design).
``--table allocation|autofix|transfer|delta-design`` of a ``.csv`` runs the one it
needs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, TypedDict

from robotol.app.cli.check import EXIT_NOTHING_TO_VERIFY
from robotol.app.cli.common import (
    CommandError,
    ProgressBar,
    add_scope_arguments,
    certificate_options,
    load,
    study_scope,
)
from robotol.core.errors import RoboTolError
from robotol.core.workspace.defaults import DEFAULT_MAP_JOINTS, DEFAULT_MAP_STEPS, DEFAULT_SAMPLES

if TYPE_CHECKING:
    from robotol.core.allocation.auto_fix import AutofixResult
    from robotol.core.allocation.first_allocation import AllocationResult
    from robotol.core.delta import DeltaRobot
    from robotol.core.delta.design import DeltaDesignResult
    from robotol.core.delta.work_region import DeltaRegionDesign
    from robotol.core.model import Project
    from robotol.core.serial.check import CheckResult
    from robotol.core.similarity.transfer import FamilyResult
    from robotol.core.verification import Verification


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    from robotol.core.io.csv_export import CSV_TABLES

    parser = subparsers.add_parser(
        "export", help="write the project and its results to an Excel workbook (or one table to CSV)")
    parser.add_argument("project", help="project file or sample:NAME")
    parser.add_argument("out", help="OUT.xlsx (workbook) or OUT.csv (one table, see --table)")
    parser.add_argument("--table", choices=CSV_TABLES, default=None,
                        help="table written to OUT.csv (default: results, or robot with --no-results)")
    parser.add_argument("--levels", type=int, default=None,
                        help="levels of the exact check and the combinations table (default: the project's)")
    parser.add_argument("--no-results", action="store_true",
                        help="skip the exact check and the combinations: project sheets and the "
                             "Solver sheet only")
    parser.add_argument("--pose", type=int, default=None,
                        help="survey pose (from 1) of the combinations table (default: the worst)")
    parser.add_argument("--combinations", choices=("worst", "all", "none"), default=None,
                        help="rows of the combinations sheet: worst (default: the 1,000 combinations "
                             "farthest from the nominal point, worst first, when there are more), all "
                             "(every combination; robot A: 531,441 rows, ~49 MB) or none")
    parser.add_argument("--no-combinations", action="store_true", help="same as --combinations none")
    parser.add_argument("--max-combination-rows", type=int, default=None,
                        help="write at most this many combinations (a note says so); with "
                             "--combinations worst, the number of worst rows kept")
    parser.add_argument("--no-solver", action="store_true", help="leave out the Solver sheet")
    parser.add_argument("--workspace", action="store_true",
                        help="also search the main robot's joint ranges for the worst pose and map the "
                             "error over two joints (Workspace and Accuracy map sheets)")
    parser.add_argument("--samples", type=int, default=None, metavar="N",
                        help=f"poses screened by --workspace (default {DEFAULT_SAMPLES:,})")
    parser.add_argument("--map-joints", default=None, metavar="X,Y",
                        help="joints (from 1) on the accuracy map's x and y axes (default "
                             f"{DEFAULT_MAP_JOINTS[0]},{DEFAULT_MAP_JOINTS[1]})")
    parser.add_argument("--map-steps", type=int, default=None, metavar="S",
                        help=f"grid points per axis of the accuracy map (default {DEFAULT_MAP_STEPS})")
    parser.add_argument("--allocate", action="store_true",
                        help="also run the cost-minimal allocation at the survey poses (serial: the first "
                             "allocation of the main robot, also the Solver sheet's start; delta: the "
                             "design of Eqs. 20-21): the Allocation or Delta design sheet")
    parser.add_argument("--autofix", action="store_true",
                        help="also run the auto-fix of the main robot's tolerances: the Autofix sheet")
    parser.add_argument("--transfer", nargs="?", const="", default=None, metavar="T",
                        help="also transfer the main robot's tolerances to the robots of T (project "
                             "file, workbook or sample:NAME; without T: the project's other robots): "
                             "the Transfer sheet")
    parser.add_argument("--force", action="store_true",
                        help="over an existing OUT.xlsx: write even if cells of your own columns would be "
                             "lost, or the file is not a readable workbook (your own sheets and columns "
                             "are kept otherwise)")
    add_scope_arguments(parser)
    parser.set_defaults(run=run)


def parse_map_joints(text: str | None, dof: int) -> tuple[int, int]:
    """``"2,3"`` → (2, 3), checked against a robot of ``dof`` joints; errors name ``--map-joints``."""
    if text is None:
        joints = DEFAULT_MAP_JOINTS
        if max(joints) > dof:
            raise CommandError(f"--map-joints: the robot has {dof} joints, the default "
                               f"{joints[0]},{joints[1]} does not fit; give two joints from 1 to {dof}")
        return joints
    parts = [p.strip() for p in text.split(",")]
    try:
        if len(parts) != 2:
            raise ValueError
        x, y = int(parts[0]), int(parts[1])
    except ValueError:
        raise CommandError(f"--map-joints must be two joint numbers X,Y (e.g. 2,3), got {text!r}") from None
    for joint in (x, y):
        if not 1 <= joint <= dof:
            raise CommandError(f"--map-joints: joint {joint} does not exist; the robot has joints "
                               f"1 to {dof}, got {text!r}")
    if x == y:
        raise CommandError(f"--map-joints: the two joints must differ, got {text!r}")
    return x, y


def run(args: argparse.Namespace) -> int:
    from robotol.core.io.check_and_export import check_and_export, complete_checks
    from robotol.core.io.csv_export import export_csv
    from robotol.core.progress import wrap_progress
    from robotol.core.serial.check import TooManyCombinations
    from robotol.core.workspace.search import verify_workspace

    project = load(args.project)
    out = Path(args.out)
    suffix = out.suffix.lower()
    if suffix not in (".xlsx", ".csv"):
        raise CommandError(f"{out}: the output must end in .xlsx (workbook) or .csv (one table)")
    if args.table is not None and suffix != ".csv":
        raise CommandError("--table selects the table of a .csv output; a .xlsx holds every table")
    if not out.parent.exists():
        raise CommandError(f"{out.parent}: no such folder")
    from robotol.core.io.atomic_file import check_writable

    check_writable(out)  # a looping link or a read-only file: refused before the check runs
    levels = args.levels if args.levels is not None else project.check.levels
    if levels < 2:
        raise CommandError(f"--levels must be >= 2, got {levels}")
    given = (("--samples", args.samples), ("--map-joints", args.map_joints), ("--map-steps", args.map_steps))
    workspace_options = [flag for flag, value in given if value is not None]
    if workspace_options and not args.workspace:
        raise CommandError(f"{', '.join(workspace_options)} set the workspace search; add --workspace")
    if args.workspace:
        if suffix != ".xlsx":
            raise CommandError("--workspace writes the Workspace and Accuracy map sheets of a .xlsx workbook")
        if not project.studies:
            raise CommandError(f"{args.project}: --workspace needs a serial robot")
        samples = DEFAULT_SAMPLES if args.samples is None else args.samples
        if samples < 1:
            raise CommandError(f"--samples must be >= 1, got {samples}")
        map_steps = DEFAULT_MAP_STEPS if args.map_steps is None else args.map_steps
        if map_steps < 2:
            raise CommandError(f"--map-steps must be >= 2, got {map_steps}")
        map_joints = parse_map_joints(args.map_joints, project.main.robot.dof)
    if args.table in ("allocation", "delta-design"):
        args.allocate = True
    elif args.table == "autofix":
        args.autofix = True
    elif args.table == "transfer" and args.transfer is None:
        args.transfer = ""
    computed = compute_results(args, project, levels)
    serial: dict[str, object] = {"allocation": computed["allocation"], "autofix": computed["autofix"],
                                 "transfer": computed["transfer"]}
    if args.table in serial and serial[args.table] is None:
        raise CommandError(f"{args.project}: the {args.table} table needs a serial robot")
    if args.table == "delta-design" and computed["delta_design"] is None:
        raise CommandError(f"{args.project}: the delta-design table needs a delta robot")
    bar = ProgressBar("exporting")
    # Phases of the job: checks, then the workspace search and map, then the workbook.
    checked_until = 0.3 if not args.workspace else 0.2
    written_from = 0.3 if not args.workspace else 0.5
    workspace = amap = None
    if args.workspace:
        study = project.main
        try:
            verification = verify_workspace(study, samples=samples, levels=levels,
                                            max_combinations=project.check.max_combinations,
                                            map_joints=map_joints, map_steps=map_steps,
                                            progress=wrap_progress(bar, checked_until, written_from))
        except ValueError as exc:  # TooManyCombinations, a robot without tolerances, ...
            raise CommandError(f"robot {study.robot.name!r}: --workspace: {exc}") from None
        workspace, amap = verification.workspace, verification.accuracy_map
    combinations: bool | int = args.pose if args.pose else True
    selection = args.combinations or "worst"
    if args.no_combinations and args.combinations not in (None, "none"):
        raise CommandError(f"--no-combinations contradicts --combinations {args.combinations}")
    if args.no_combinations or args.no_results or selection == "none":
        combinations = False
    try:
        if suffix == ".csv":
            try:
                checks = complete_checks(project, levels=levels, results=not args.no_results,
                                         progress=wrap_progress(bar, 0.0, 0.3))
            except TooManyCombinations as exc:
                raise CommandError(f"{exc}; or use --no-results") from None
            table = args.table or ("results" if checks else "robot")
            rows = export_csv(project, out, table, check=checks or None, combinations=combinations,
                              combination_levels=levels, progress=wrap_progress(bar, 0.3, 1.0),
                              **computed)
            print(f"wrote {out} ({table}: {rows:,} rows)")
            return _scope_verdicts(checks or ())
        else:
            kept = _kept_content(out, args.force)
            from robotol.core.workspace.scope import workspace_verdict_line

            verifications = _verifications(args, project, levels) if not args.no_results else {}
            certificates = {name: v.certificate for name, v in verifications.items() if v.certificate}
            unit = project.display.angle_unit
            notes = [(f"workspace {name}", workspace_verdict_line(c, unit))
                     for name, c in certificates.items()]
            try:
                written = check_and_export(
                    project, out, levels=levels, results=not args.no_results, workspace=workspace,
                    held_checks={name: v.check for name, v in verifications.items()},
                    accuracy_map=amap, combinations=combinations, combination_selection=selection,
                    max_combination_rows=args.max_combination_rows, solver=not args.no_solver,
                    inputs=_inputs(args.project, out), force=args.force, readme_notes=notes, **computed,
                    progress=wrap_progress(bar, checked_until if workspace is None else written_from, 1.0))
            except TooManyCombinations as exc:
                raise CommandError(f"{exc}; or use --no-results") from None
            verdict = f"; check {written.summary()}" if written.checks else ""
            if written.checks:
                verdict += f" {_survey_words(written.checks)}"
            if workspace is not None:
                found = "no pose above r found (searched, not certified)" if workspace.passed else "FAIL"
                verdict += (f"; workspace {workspace.robot} {found} "
                            f"({workspace.max_distance:.6f} mm at the worst of {workspace.screened:,} poses)")
            print(f"wrote {out}{verdict}")
            if kept:
                print(f"kept your {kept}")
            if written.dropped:
                print(f"--force dropped {len(written.dropped)} thing(s) of yours:", file=sys.stderr)
                for item in written.dropped:
                    print(f"  dropped {item}", file=sys.stderr)
            for name, certificate in certificates.items():
                line = workspace_verdict_line(certificate, project.display.angle_unit)
                print(f"workspace {name}: {line}")
            return _scope_verdicts(written.checks)
    except (ValueError, OSError, RoboTolError) as exc:
        from robotol.core.io.excel.merge import WorkbookMergeError

        hint = " (--force writes anyway)" if isinstance(exc, WorkbookMergeError) else ""
        raise CommandError(f"{exc}{hint}") from None
    return 0


def _inputs(project: str, out: Path) -> list[str]:
    """The inputs the export must not overwrite: the project file, except the workbook being updated
    (``robotol export BOOK.xlsx BOOK.xlsx`` rewrites RoboTol's sheets and keeps the user's)."""
    if project.startswith("sample:"):
        return []
    if project.lower().endswith(".xlsx") and Path(project).resolve() == out.resolve():
        return []
    return [project]


def _kept_content(out: Path, force: bool) -> str:
    """What the export keeps of the workbook it writes over (empty if none)."""
    from robotol.core.io.excel.merge import WorkbookMergeError, read_user_content

    if not out.is_file():
        return ""
    try:
        return read_user_content(out).describe()
    except WorkbookMergeError as exc:
        if force:
            return ""
        raise CommandError(f"{exc} (use --force to replace it)") from None


class ComputedResults(TypedDict):
    """What :func:`compute_results` computed (None: not asked for), keyed as the writers take them."""

    allocation: AllocationResult | None
    autofix: AutofixResult | None
    transfer: FamilyResult | None
    delta_design: DeltaDesignResult | DeltaRegionDesign | None


def compute_results(args: argparse.Namespace, project: Project, levels: int) -> ComputedResults:
    """The allocation, auto-fix, transfer and delta design that ``--allocate``, ``--autofix`` and
    ``--transfer`` ask for (at the survey poses), keyed as ``export_workbook`` takes them.

    With ``--allocate`` the auto-fix and the transfer start from the allocated tolerances."""
    from robotol.core.allocation.auto_fix import autofix
    from robotol.core.allocation.first_allocation import allocate
    from robotol.core.similarity.transfer import transfer_family

    computed: ComputedResults = {"allocation": None, "autofix": None, "transfer": None, "delta_design": None}
    if not (args.allocate or args.autofix or args.transfer is not None):
        return computed
    budget = project.check.max_combinations
    study = project.studies[0] if project.studies else None
    if study is None and project.delta is None:
        raise CommandError(f"{args.project}: the project has no robot to allocate, fix or transfer")
    if study is None and (args.autofix or args.transfer is not None):
        flag = "--autofix" if args.autofix else "--transfer"
        raise CommandError(f"{args.project}: {flag} needs a serial robot (for a delta robot use --allocate)")
    try:
        if args.allocate and study is not None:
            allocation = allocate(study, project.allocation, levels=levels,
                                  max_combinations=budget, progress=ProgressBar("allocating"))
            computed["allocation"] = allocation
            study = study.with_robot(allocation.robot)  # fix and transfer what was allocated
        if args.allocate and project.delta is not None:
            computed["delta_design"] = _delta_design(args, project, project.delta)
        if args.autofix and study is not None:
            computed["autofix"] = autofix(study, project.allocation, levels=levels, max_combinations=budget,
                                          progress=ProgressBar("auto-fixing"))
        if args.transfer is not None and study is not None:
            targets = list(load(args.transfer).studies) if args.transfer else list(project.studies[1:])
            if not targets:
                where = args.transfer or f"{args.project} (its other robots)"
                raise CommandError(f"--transfer: {where} holds no serial target robot; "
                                   "give --transfer T with a project of target robots")
            computed["transfer"] = transfer_family(study, targets, project.allocation, levels=levels,
                                                   max_combinations=budget,
                                                   progress=ProgressBar("transferring"))
    except ValueError as exc:  # AllocationError, TooManyCombinations, StructureMismatch, ...
        raise CommandError(f"{args.project}: {exc}") from None
    return computed


def _survey_words(checks: list[CheckResult] | tuple[CheckResult, ...]) -> str:
    from robotol.core.workspace.scope import survey_phrase

    counts = sorted({len(c.poses) for c in checks})
    return survey_phrase(counts[0]) if len(counts) == 1 else "at their survey poses"


def _verifications(args: argparse.Namespace, project: Project, levels: int) -> dict[str, Verification]:
    """In workspace scope, the verification of every robot with survey poses and tolerances.

    Made before the workbook is written, so its Read me states what was certified.
    """
    if study_scope(args, project) != "workspace":
        return {}
    from robotol.core.verification import verify_study

    budget, time_limit = certificate_options(args)
    return {study.robot.name: verify_study(study, scope="workspace", levels=levels,
                                           max_combinations=project.check.max_combinations,
                                           budget=budget, time_limit=time_limit, gaps=False)
            for study in project.studies if study.poses and study.robot.tolerances()}


def _scope_verdicts(checks: list[CheckResult] | tuple[CheckResult, ...]) -> int:
    """Nothing to verify (exit 3), printed."""
    nothing = [c.robot for c in checks if c.nothing_to_verify]
    if nothing:
        print(f"nothing to verify for {', '.join(nothing)}: no parameter carries a tolerance")
    return EXIT_NOTHING_TO_VERIFY if nothing else 0


def _delta_design(args: argparse.Namespace, project: Project,
                  delta: DeltaRobot) -> DeltaDesignResult | DeltaRegionDesign:
    """The delta design of ``--allocate``: over the work region (with its certificate) in workspace
    scope, else at the survey poses."""
    from robotol.core.delta import design_tolerances
    from robotol.core.delta.work_region import design_over_region
    from robotol.core.workspace.scope import resolve_scope

    if resolve_scope(getattr(args, "scope", None) or project.check.scope, delta=project.delta) == "workspace":
        return design_over_region(delta)
    return design_tolerances(delta)
