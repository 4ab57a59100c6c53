"""``robotol autofix P --yield Y [--distribution ...] [--sigmas K] [--yield-samples N]``.

The auto-fix to a yield target (:mod:`robotol.core.allocation.yield_autofix`): the project's set
is narrowed (largest variance contributors first) until an independent Monte Carlo through exact
kinematics finds a yield ≥ Y at every survey pose; a set that already meets Y is kept. JSON adds
``"yield": {"target", "distribution", "sigmas", "poses": [{"predicted", "interval", "samples"},
...], "steps", ...}`` (the contract of ``allocate --yield``). ``transfer --yield`` applies the same
fix to each transferred target (:func:`format_yield_fix` is shared).
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import TYPE_CHECKING

from robotol.app.cli.allocate import format_tolerances, study_and_settings
from robotol.app.cli.allocate_yield import statistics_of
from robotol.app.cli.common import CommandError, ProgressBar, print_json, save_output, study_scope
from robotol.core.allocation.yield_text import ASSUMPTIONS

if TYPE_CHECKING:
    from robotol.core.allocation.yield_autofix import YieldAutofixResult


def survey_only(args: argparse.Namespace, scope: str) -> list[str]:
    """The yield fix works on the survey poses: refuse an explicit ``--scope workspace``."""
    if scope != "workspace":
        return []
    if getattr(args, "scope", None) == "workspace":
        raise CommandError("--yield works on the survey poses: use --scope survey (the workspace's "
                           "worst poses are for allocate --yield)")
    return ["the yield is fixed at the survey poses (not at the workspace's worst poses)"]


def run_yield_autofix(args: argparse.Namespace) -> int:
    """``autofix --yield``: exit 0 when every pose's verified yield reaches the target, else 1."""
    from robotol.core.allocation.yield_autofix import autofix_for_yield

    project, index, study, settings, _levels = study_and_settings(args)
    stats, target = statistics_of(args, project)
    notes = survey_only(args, study_scope(args, project, study))
    try:
        result = autofix_for_yield(study, settings, stats, target, samples=args.yield_samples,
                                   progress=None if args.json else ProgressBar("auto-fix to a yield"))
    except ValueError as exc:
        raise CommandError(f"{args.project}: {exc}") from None
    result = dataclasses.replace(result, notes=(*notes, *result.notes))
    if args.output:
        saved = dataclasses.replace(project.replace_study(index, study.with_robot(result.study.robot)),
                                    statistics=stats)
        save_output(args.output, saved)
    if args.json:
        doc: dict[str, object] = {**result.to_dict(), "robot": study.robot.name, "radius": study.radius,
                                  "scope": "survey"}
        yield_doc = doc["yield"]
        if isinstance(yield_doc, dict):  # YieldAutofixResult.yield_dict(): always a dict
            yield_doc["assumptions"] = ASSUMPTIONS
        print_json(doc)
    else:
        print(format_yield_fix(result, project.display.angle_unit))
        if args.output:
            print(f"Wrote {args.output}")
    return 0 if result.passed else 1


def format_yield_fix(result: YieldAutofixResult, angle_unit: str = "deg") -> str:
    """The yield auto-fix as text: the steps, the final set and each pose's verified yield."""
    study = result.study
    lines = [f"Robot {study.robot.name}: auto-fix to a yield of {result.target:.6g} at every survey pose, "
             f"r = {study.radius:g} mm", f"Distributions: {result.statistics.label()}",
             f"Assumptions: {ASSUMPTIONS}", "",
             f"{'step':>4} {'lowest yield':>12} {'pose':>5} {'cost':>10}  narrowed"]
    for step in result.steps:
        changed = ", ".join(step.changed) if step.changed else "-"
        lines.append(f"{step.index:>4} {step.min_yield:>12.6f} {step.worst_pose + 1:>5} {step.cost:>10.5g}  "
                     f"{changed}" + ("  (verification)" if step.verified else ""))
    lines += ["", "Final tolerances:", *format_tolerances(study.robot, result.tolerances, angle_unit), "",
              f"{'pose':>4} {'yield':>10} {'95 % interval':>25} {'samples':>9} {'method':>19}"]
    for k, p in enumerate(result.verification.poses, start=1):
        low, high = p.interval
        lines.append(f"{k:>4} {p.yield_:>10.6f} {f'[{low:.6f}, {high:.6f}]':>25} {p.samples:>9,} "
                     f"{p.method:>19}")
    ver = result.verification
    lines += [
        "",
        f"Verification: independent Monte Carlo, {ver.samples:,} robots in all; lowest yield "
        f"{ver.min_yield:.6f} at pose {ver.worst_pose + 1}: "
        + {"verified": "the target is met (whole interval above it)",
           "consistent": "consistent with the target (the interval reaches it)",
           "below": "BELOW the target"}[result.verdict],
        f"Cost {result.cost_before:.6g} -> {result.cost_after:.6g}",
        *(f"Note: {n}" for n in result.notes),
        f"Verdict: {'target reached' if result.passed else 'target NOT reached'}",
    ]
    return "\n".join(lines)
