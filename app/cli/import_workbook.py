"""``robotol import IN.xlsx -o OUT.robotol.json``: a project from a workbook (by header name).

``--solver`` also reads the Solver sheet's variable cells (the half-widths Excel
Solver found) into the robot's tolerances (an asymmetric tolerance keeps its shape)
and prints what changed; ``--round`` first rounds those that differ from the project's
toward tighter onto the project's encoder counts, ISO grades or link grid, naming each.
A tolerance sheet edited since export that disagrees with the Solver sheet is a conflict:
the import names each (both cells) and refuses unless ``--prefer solver|sheet`` says which
wins. Nothing is written if the workbook has an error; the message names the sheet and cell.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from robotol.app.cli import import_urdf
from robotol.app.cli.common import CommandError, print_json


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("import", help="read a project from an Excel workbook or a URDF file")
    parser.add_argument("workbook", help="IN.xlsx (written by robotol export or by hand) or ROBOT.urdf")
    parser.add_argument("-o", "--output", default=None, help="OUT.robotol.json to write")
    parser.add_argument("--solver", action="store_true",
                        help="take the tolerances from the Solver sheet's variable cells")
    parser.add_argument("--round", action="store_true",
                        help="with --solver: round Solver's half-widths toward tighter onto the project's "
                             "encoder counts (joints), ISO grades or link grid (lengths)")
    parser.add_argument("--prefer", choices=("solver", "sheet"), default=None,
                        help="with --solver: which side wins where the tolerance sheet was edited since "
                             "export and disagrees with the Solver sheet (without it such a conflict "
                             "refuses the import)")
    parser.add_argument("--json", action="store_true", help="print the project as one JSON document")
    import_urdf.add_arguments(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from robotol.core.errors import RoboTolError
    from robotol.core.io.excel import WorkbookError, read_solver_workbook, read_workbook
    from robotol.core.io.project import project_to_dict, save_project

    if import_urdf.is_urdf(args.workbook):
        return import_urdf.run(args)
    if args.output is None and not args.json:
        raise CommandError("give -o OUT.robotol.json (or --json to print the project)")
    if args.output is not None and not Path(args.output).parent.exists():
        raise CommandError(f"{Path(args.output).parent}: no such folder")
    if args.round and not args.solver:
        raise CommandError("--round rounds the Solver sheet's values; add --solver")
    if args.prefer and not args.solver:
        raise CommandError("--prefer settles conflicts with the Solver sheet; add --solver")
    changes: tuple[str, ...] = ()
    try:
        if args.solver:
            solved = read_solver_workbook(args.workbook, round_values=args.round, prefer=args.prefer)
            project, changes = solved.project, solved.changes
        else:
            project = read_workbook(args.workbook)
    except WorkbookError as exc:
        raise CommandError(str(exc)) from None
    if args.output is not None:
        try:
            save_project(project, args.output, inputs=[args.workbook])
        except OSError as exc:
            raise CommandError(f"{args.output}: cannot write: {exc}") from None
        except RoboTolError as exc:  # names the output (read-only, the input itself, ...)
            raise CommandError(str(exc)) from None
    if args.json:
        if args.solver:
            print("".join(f"{c}\n" for c in changes), end="", file=sys.stderr)
        print_json(project_to_dict(project))
    else:
        robots = ", ".join(f"{s.robot.name} ({s.robot.dof} joints, {len(s.poses)} poses)"
                           for s in project.studies)
        print(f"wrote {args.output}: project {project.name!r}, robots {robots or 'none'}")
        if args.solver:
            print(f"Solver sheet: {len(changes)} tolerance(s) changed" + "".join(f"\n  {c}" for c in changes))
    return 0
