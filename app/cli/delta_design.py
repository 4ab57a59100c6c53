"""``robotol delta-design P [--json] [-o OUT]``: cost-minimal delta-robot tolerances.

Runs :func:`robotol.core.delta.design_tolerances` (Eqs. 20–21 of the delta paper) on the
project's delta robot, then :func:`robotol.core.delta.check_design` on the result, and
prints the seven tolerances, the per-pose σ and ``f`` of both σ models, the
cost, the binding constraint and each tolerance's share of ``f²``.

In workspace scope (``--scope workspace``; default when the delta robot has a
``work_region``) the design is repeated with the worst poses of the work region
added as survey poses (:func:`robotol.core.delta.work_region.design_over_region`)
and ends with the work region's certificate
(:func:`robotol.core.delta.region_certificate.certify_region`); the JSON adds ``"scope"``,
``"workspace"`` (``"verdict": "certified" | "fails" | "undecided"``, ``"upper_bound"``,
``"gap"``, ``"worst"``, ``"cells"``, ``"budget"``, ``"screened"``, ``"exceeding"``,
``"headline"``), ``"rounds"``, ``"added_poses"``, ``"margin"`` and ``"reason"``. Exit codes
(DESIGN.md): 0 certified, 1 fails, 4 not proven.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from typing import TYPE_CHECKING, Any

from robotol.app.cli.common import (
    CommandError,
    add_scope_arguments,
    load,
    print_json,
    save_output,
    study_scope,
)

if TYPE_CHECKING:
    from robotol.core.delta import DeltaRobot


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``delta-design`` sub-command."""
    parser = subparsers.add_parser(
        "delta-design", help="cost-minimal tolerances of a delta robot (f <= f_max)",
        description="Design the seven tolerances of a delta robot (delta paper, Eqs. 20-21) "
                    "and check f = |sigma| at every survey pose.")
    parser.add_argument("project", help="project file (*.robotol.json) or sample:NAME")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.add_argument("-o", "--output", dest="output", default=None, metavar="OUT",
                        help="write the project with the designed tolerances to OUT")
    add_scope_arguments(parser, certificate=False)
    parser.add_argument("--samples", type=int, default=None, metavar="N",
                        help="poses of the work region searched in workspace scope (default 2,000)")
    parser.add_argument("--budget", type=int, default=None, metavar="CELLS",
                        help="cells the work-region certificate may examine (default 4,000)")
    parser.set_defaults(run=run)


def build_report(robot: DeltaRobot, scope: str = "survey", samples: int | None = None,
                 budget: int | None = None) -> tuple[dict[str, Any], DeltaRobot]:
    """Design and check; returns the JSON document and the robot with the new tolerances."""
    from robotol.core.delta import design_tolerances
    from robotol.core.delta.region_certificate import DEFAULT_REGION_BUDGET
    from robotol.core.delta.work_region import DEFAULT_REGION_SAMPLES, design_over_region

    if scope != "workspace":
        result = design_tolerances(robot)
        doc = result.to_dict()
        doc["scope"] = scope
        return doc, result.robot
    region = design_over_region(robot, samples=DEFAULT_REGION_SAMPLES if samples is None else samples,
                                budget=DEFAULT_REGION_BUDGET if budget is None else budget)
    return region.to_dict(), region.robot


def _print_table(doc: dict[str, Any]) -> None:
    from robotol.core.delta import ITEMS

    out = sys.stdout
    out.write(f"delta-design: {doc['robot']}  (model {doc['model']}, solver "
              f"{doc['solver']['name']})\n\n")
    out.write(f"{'item':<16}{'t [mm]':>10}{'lower [mm]':>12}{'upper [mm]':>12}"
              f"{'C_Pd':>8}{'share f^2':>11}\n")
    for item in ITEMS:
        lo, hi = doc["tolerances"][item]
        out.write(f"{item:<16}{hi - lo:>10.5f}{lo:>12.5f}{hi:>12.5f}{doc['c_pd'][item]:>8.3f}"
                  f"{100 * doc['shares'][item]:>10.1f}%\n")
    poses = len(doc["check"]["poses"])
    out.write(f"\ncost g = {doc['cost']:.3f}   f_max = {doc['check']['f_max']} mm   "
              f"passed: {doc['check']['passed']} "
              f"({'at the survey pose' if poses == 1 else f'at the {poses} survey poses'})\n\n")
    out.write(f"{'pose':>4}  {'x':>8} {'y':>8} {'z':>8}  {'f centroid':>11} "
              f"{'f closed':>9}\n")
    active = {a["index"] for a in doc["active"]["poses"]}
    for k, p in enumerate(doc["check"]["poses"]):
        x, y, z = p["xyz"]
        mark = "  <- active" if k in active else ""
        out.write(f"{k + 1:>4}  {x:>8.1f} {y:>8.1f} {z:>8.1f}  {p['f']['centroid']:>11.5f} "
                  f"{p['f']['closed_loop']:>9.5f}{mark}\n")
    if doc["active"]["bounds"]:
        out.write(f"\nwidths at a bound: {doc['active']['bounds']}\n")
    ws = doc.get("workspace")
    if ws is not None:
        out.write(f"\nWork region ({doc['survey_poses']} survey poses given, {len(doc['added_poses'])} added "
                  f"in {len(doc['rounds'])} rounds; designed to f_max (1 - {doc['margin']:g})): "
                  f"{doc['reason']}\n")
        out.write(f"Work-region verdict: {ws['headline']}\n")
        word = {"pass": "PASS (CERTIFIED)", "fail": "FAIL", "not_proven": "NOT PROVEN"}[doc["verdict"]]
        out.write(f"Verdict (survey poses and work region): {word}\n")


def run(args: argparse.Namespace) -> int:
    """Run the command; 0 pass or certified, 1 fails, 2 bad input, 4 the work region not proven."""
    project = load(args.project)
    if project.delta is None:
        raise CommandError(f"{args.project}: the project holds no delta robot (key 'delta')")
    scope = study_scope(args, project)
    if args.samples is not None and args.samples < 1:
        raise CommandError(f"--samples must be >= 1, got {args.samples}")
    if args.budget is not None and args.budget < 1:
        raise CommandError(f"--budget must be >= 1, got {args.budget}")
    try:
        doc, designed = build_report(project.delta, scope, args.samples, args.budget)
    except ValueError as exc:
        raise CommandError(f"{args.project}: {exc}") from exc
    if not all(math.isfinite(v) for v in doc["widths"].values()):
        sys.stderr.write("robotol delta-design: the solver returned non-finite tolerances\n")
        return 1
    if args.output:
        save_output(args.output, dataclasses.replace(project, delta=designed))
    if args.json:
        print_json(doc)
    else:
        _print_table(doc)
    if doc.get("verdict") == "not_proven":
        return 4
    return 0 if doc.get("passed", doc["check"]["passed"]) else 1
