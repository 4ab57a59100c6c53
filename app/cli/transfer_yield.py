"""``robotol transfer P --target T --radius R --yield Y [--distribution ...] [--sigmas K]``.

The sample's tolerances are transferred by similarity (serial paper §IV–§V,
:mod:`robotol.core.similarity.transfer`, without its worst-case auto-fix) and each target is
then auto-fixed to the yield target at its survey poses
(:func:`robotol.core.allocation.yield_autofix.autofix_for_yield`). JSON: the transfer document
of :func:`robotol.app.cli.transfer.family_document`, with per robot ``"transfer_tolerances"``
(the similarity result), ``"tolerances"`` (the final set), ``"yield"`` (the contract's object)
and ``"passed"`` (the yield target reached); the first robot's keys are copied to the top.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from robotol.app.cli.allocate_yield import statistics_of
from robotol.app.cli.autofix_yield import format_yield_fix, survey_only
from robotol.app.cli.common import CommandError, ProgressBar, print_json, save_output
from robotol.core.allocation.yield_text import ASSUMPTIONS
from robotol.core.model import Project, SerialRobot, tolerances_to_dict

if TYPE_CHECKING:
    from robotol.core.similarity.transfer import FamilyResult


def run_yield_transfer(
    args: argparse.Namespace, project: Project, family: FamilyResult, scope: str, *,
    family_document: Callable[[FamilyResult], tuple[dict[str, object], list[dict[str, object]]]],
    format_report: Callable[[FamilyResult], str],
    output_project: Callable[[Project, FamilyResult, Sequence[SerialRobot]], Project],
) -> int:
    """The yield auto-fix of every transferred target; exit 0 when each reaches the target.

    ``family_document`` (the document and its ``robots`` entries), ``format_report`` and
    ``output_project`` are :mod:`.transfer`'s (passed in: the sibling modules import in one
    direction only).
    """
    from robotol.core.allocation.yield_autofix import autofix_for_yield

    stats, target = statistics_of(args, project)
    notes = survey_only(args, scope)
    fixes = []
    for result in family.results:
        try:
            fix = autofix_for_yield(result.study, project.allocation, stats, target,
                                    samples=args.yield_samples,
                                    progress=None if args.json else ProgressBar(f"yield {result.name}"))
        except ValueError as exc:
            raise CommandError(f"{args.target}: {result.name}: {exc}") from None
        fixes.append(dataclasses.replace(fix, notes=(*notes, *fix.notes)))
    passed = all(f.passed for f in fixes)
    if args.output:
        saved = output_project(project, family, [f.study.robot for f in fixes])
        save_output(args.output, dataclasses.replace(saved, statistics=stats))
    if args.json:
        doc, robots = family_document(family)
        for entry, fix in zip(robots, fixes, strict=True):
            entry["transfer_tolerances"] = entry["tolerances"]
            entry["tolerances"] = tolerances_to_dict(fix.tolerances)
            entry["cost"] = fix.cost_after
            entry["yield"] = {**fix.yield_dict(), "assumptions": ASSUMPTIONS}
            entry["passed"] = fix.passed
        doc.update({k: robots[0][k] for k in ("transfer_tolerances", "tolerances", "cost", "yield")})
        doc["passed"] = passed
        doc["scope"] = "survey"
        print_json(doc)
    else:
        print(format_report(family))
        for fix in fixes:
            print(format_yield_fix(fix, project.display.angle_unit) + "\n")
        print(f"Verdict (yield {target:g} at the survey poses, every target): "
              f"{'target reached' if passed else 'target NOT reached'}")
        if args.output:
            print(f"\nSaved {args.output}")
    return 0 if passed else 1
