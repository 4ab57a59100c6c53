"""``robotol export P OUT.xlsx``: the project, its exact check and the Solver sheet as a workbook.

``OUT.csv`` with ``--table NAME`` writes one table instead (robot, requirement,
poses, settings, results, combinations). The exact check runs first (its results
fill the Results and Combinations sheets) unless ``--no-results``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from app.cli.common import CommandError, ProgressBar, load
from core.check import TooManyCombinations, check_study
from core.progress import wrap_progress


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    from core.io.csv_export import CSV_TABLES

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
    parser.add_argument("--no-combinations", action="store_true", help="leave out the combinations table")
    parser.add_argument("--max-combination-rows", type=int, default=None,
                        help="write at most this many combinations (a note says so)")
    parser.add_argument("--no-solver", action="store_true", help="leave out the Solver sheet")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from core.io.csv_export import export_csv
    from core.io.excel import export_workbook

    project = load(args.project)
    out = Path(args.out)
    suffix = out.suffix.lower()
    if suffix not in (".xlsx", ".csv"):
        raise CommandError(f"{out}: the output must end in .xlsx (workbook) or .csv (one table)")
    if args.table is not None and suffix != ".csv":
        raise CommandError("--table selects the table of a .csv output; a .xlsx holds every table")
    if not out.parent.exists():
        raise CommandError(f"{out.parent}: no such folder")
    levels = args.levels if args.levels is not None else project.check.levels
    if levels < 2:
        raise CommandError(f"--levels must be >= 2, got {levels}")
    bar = ProgressBar("exporting")
    checks = []
    if not args.no_results:
        studies = [s for s in project.studies if s.poses]
        for k, study in enumerate(studies):
            try:
                checks.append(check_study(study, levels=levels,
                                          max_combinations=project.check.max_combinations,
                                          progress=wrap_progress(bar, 0.3 * k / len(studies),
                                                                 0.3 * (k + 1) / len(studies))))
            except TooManyCombinations as exc:
                raise CommandError(f"robot {study.robot.name!r}: {exc}; or use --no-results") from None
    combinations: bool | int = args.pose if args.pose else True
    if args.no_combinations or args.no_results:
        combinations = False
    try:
        if suffix == ".csv":
            table = args.table or ("results" if checks else "robot")
            rows = export_csv(project, out, table, check=checks or None, combinations=combinations,
                              combination_levels=levels, progress=wrap_progress(bar, 0.3, 1.0))
            print(f"wrote {out} ({table}: {rows:,} rows)")
        else:
            export_workbook(project, out, check=checks or None, combinations=combinations,
                            combination_levels=levels, max_combination_rows=args.max_combination_rows,
                            solver=not args.no_solver, progress=wrap_progress(bar, 0.3, 1.0))
            verdict = ""
            if checks:
                verdict = "; check " + ", ".join(
                    f"{c.robot} {'PASS' if c.passed else 'FAIL'} ({c.max_distance:.6f} mm)" for c in checks)
            print(f"wrote {out}{verdict}")
    except (ValueError, OSError) as exc:
        raise CommandError(str(exc)) from None
    return 0
