"""``robotol report P -o OUT.html|OUT.pdf [--levels L] [--allocate] [--autofix] [--target T]
[--author NAME] [--revision REV] [--scope survey|workspace]``.

The design report (:mod:`robotol.app.report`): the robot, the requirement, the final
tolerances with grades and costs, the per-pose verification, the plots and the
working, as one self-contained HTML file or an A4 PDF. The file is written
atomically; the exit code is 0 once it is written (the verdict is in the report,
on stderr, and with ``--json`` on stdout), 3 when a robot has nothing to verify
(no toleranced parameter: not a PASS). In workspace scope (``--scope``; default
when joint ranges are given) every serial verdict also needs the workspace
certificate (:func:`robotol.core.workspace.scope.certify_study`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from robotol.app.cli.check import EXIT_NOTHING_TO_VERIFY
from robotol.app.cli.common import (
    CommandError,
    ProgressBar,
    add_scope_arguments,
    certificate_options,
    load,
    print_json,
    study_scope,
)

if TYPE_CHECKING:
    from robotol.core.model import RobotStudy


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "report", help="write the design report (HTML or PDF) a designer hands to manufacturing")
    parser.add_argument("project", help="project file or sample:NAME")
    parser.add_argument("-o", "--output", required=True, metavar="OUT",
                        help="report file: OUT.html (one self-contained file) or OUT.pdf (A4)")
    parser.add_argument("--levels", type=int, default=None,
                        help="levels per toleranced parameter of the exact check (default: the project's)")
    parser.add_argument("--robot", action="append", default=None, metavar="NAME",
                        help="serial robot to report (repeatable; default: all)")
    parser.add_argument("--allocate", action="store_true",
                        help="replace the tolerances by a cost-minimal allocation first (serial: GRG "
                             "allocation; delta: the design of Eqs. 20-21) and show the working")
    parser.add_argument("--autofix", action="store_true",
                        help="run the auto-fix narrowing on the serial robot's tolerances and show the steps")
    parser.add_argument("--transfer", action="store_true",
                        help="transfer the first robot's tolerances to the project's other robots "
                             "and show the working")
    parser.add_argument("--target", default=None, metavar="T",
                        help="transfer the first robot's tolerances to the robots of T (project file "
                             "or sample:NAME) and show the working")
    parser.add_argument("--author", default="", metavar="NAME",
                        help="who prepared the report, printed in its title block")
    parser.add_argument("--revision", default="", metavar="REV",
                        help="the report's revision, printed in its title block (e.g. A, 2)")
    parser.add_argument("--no-plots", action="store_true",
                        help="tables and text only (faster)")
    parser.add_argument("--json", action="store_true",
                        help="print {output, format, pages, passed, robots} on stdout")
    add_scope_arguments(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from robotol.app.report import FORMATS, ReportError, ReportOptions, build_report, write_report
    from robotol.core.progress import Cancelled
    from robotol.core.serial.check import TooManyCombinations

    output = Path(args.output)
    fmt = FORMATS.get(output.suffix.lower())
    if fmt is None:
        raise CommandError(f"{output}: the report must end in .html or .pdf")
    if not output.parent.exists():
        raise CommandError(f"{output}: folder {output.parent} does not exist")
    if args.levels is not None and args.levels < 2:
        raise CommandError(f"--levels must be >= 2, got {args.levels}")
    project = load(args.project)
    budget, time_limit = certificate_options(args)
    targets: tuple[RobotStudy, ...] = ()
    if args.target is not None:
        targets = load(args.target).studies
        if not targets:
            raise CommandError(f"--target {args.target}: holds no serial robot to transfer to")
    options = ReportOptions(levels=args.levels, allocate=args.allocate, autofix=args.autofix,
                            transfer=args.transfer, targets=tuple(targets),
                            robots=tuple(args.robot or ()), source=args.project,
                            plots=not args.no_plots, author=args.author, revision=args.revision,
                            scope=args.scope, budget=budget, time_limit=time_limit)
    try:
        report = build_report(project, options,
                              progress=None if args.json else ProgressBar("building report"))
        pages = write_report(report, output)
    except (ReportError, TooManyCombinations) as exc:
        raise CommandError(str(exc)) from None
    except Cancelled:  # pragma: no cover - the CLI's progress bar never cancels
        raise CommandError("cancelled") from None
    robots = report.summary["robots"]
    verdicts = ", ".join(f"{r['name']} {_verdict(r)}" for r in robots)
    sys.stderr.write(f"wrote {output} ({fmt.upper()}, {pages} page{'s' if pages != 1 else ''}): "
                     f"{verdicts}\n")
    nothing = [r["name"] for r in robots if r.get("verdict") == "nothing to verify"]
    if nothing:
        sys.stderr.write(f"robotol report: nothing to verify for {', '.join(nothing)} (no parameter "
                         "carries a tolerance)\n")
    if args.json:
        print_json({"output": str(output), "format": fmt, "pages": pages,
                    "passed": report.passed, "scope": study_scope(args, project),
                    "robots": [{"name": r["name"], "kind": r["kind"], "passed": r["passed"],
                                "verdict": r.get("verdict", "pass" if r["passed"] else "fail"),
                                **({"scope": r["scope"]} if "scope" in r else {}),
                                **({"workspace": r["workspace"]} if "workspace" in r else {})}
                               for r in robots]})
    return EXIT_NOTHING_TO_VERIFY if nothing else 0


def _verdict(record: dict[str, object]) -> str:
    verdict = str(record.get("verdict") or ("pass" if record["passed"] else "fail")).upper()
    if record.get("scope") == "workspace" and isinstance(record.get("workspace"), dict):
        verdict += f" (workspace {str(record['workspace']['verdict']).upper()})"  # type: ignore[index]
    return verdict
