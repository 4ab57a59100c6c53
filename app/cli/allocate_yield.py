"""``robotol allocate P --yield Y [--distribution normal|uniform|triangular] [--sigmas K]``.

Allocation to a yield target (:mod:`robotol.core.allocation.yield_allocation`): the cheapest
tolerances of which a predicted fraction Y of robots has the tool point inside r at every pose
of the scope, verified by an independent Monte Carlo through exact kinematics; beside it the
worst-case allocation's cost, the saving and the statistical set's exact worst case. JSON adds
``"yield": {"target", "distribution", "sigmas", "poses": [{"predicted", "interval",
"samples"}, ...], ...}``.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Callable

from robotol.app.cli.common import CommandError, ProgressBar, print_json, save_output, study_scope
from robotol.core.allocation.yield_text import ASSUMPTIONS, format_workspace_yield, format_yield_report
from robotol.core.distributions import DEFAULT_SIGMAS, SHAPES, StatisticalSettings, ToleranceDistribution
from robotol.core.model import AllocationSettings, Project, RobotStudy


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``--yield``, ``--distribution``, ``--sigmas`` and ``--yield-samples`` of ``allocate``."""
    parser.add_argument("--yield", dest="yield_target", type=float, default=None, metavar="Y",
                        help="allocate for a predicted fraction Y of robots inside r at every pose "
                             "(e.g. 0.9973) instead of the worst case (default: the project's target)")
    parser.add_argument("--distribution", choices=SHAPES, default=None,
                        help="law of every toleranced parameter (default: the project's, normal)")
    parser.add_argument("--sigmas", type=float, default=None, metavar="K",
                        help="normal law: the tolerance band is ±K σ (default 3, i.e. Cp = 1)")
    parser.add_argument("--worst-case", action="store_true",
                        help="allocate for the worst case even when the project sets a yield target")
    parser.add_argument("--yield-samples", type=int, default=200_000, metavar="N",
                        help="robots per pose of the yield's verification Monte Carlo (default 200,000)")


def wants_yield(args: argparse.Namespace, project: Project) -> bool:
    """True when ``allocate`` should allocate for a yield (``--yield`` or the project's target)."""
    if getattr(args, "worst_case", False):
        if getattr(args, "yield_target", None) is not None:
            raise CommandError("--worst-case and --yield exclude each other")
        return False
    return getattr(args, "yield_target", None) is not None or project.statistics.target is not None


def statistics_of(args: argparse.Namespace, project: Project) -> tuple[StatisticalSettings, float]:
    """The project's statistical settings with the command-line overrides, and the target."""
    stats = project.statistics
    target = args.yield_target if args.yield_target is not None else stats.target
    if target is None or not 0.5 <= target < 1.0:
        raise CommandError(f"--yield must be at least 0.5 and below 1 (e.g. 0.9973), got {target}")
    if args.sigmas is not None and args.distribution not in (None, "normal"):
        raise CommandError("--sigmas applies to the normal distribution only")
    try:
        if args.distribution is not None or args.sigmas is not None:
            shape = args.distribution or "normal"
            sigmas = args.sigmas if args.sigmas is not None else DEFAULT_SIGMAS
            stats = stats.with_everywhere(ToleranceDistribution(shape, sigmas if shape == "normal" else
                                                                DEFAULT_SIGMAS))
    except ValueError as exc:
        raise CommandError(f"--distribution/--sigmas: {exc}") from None
    if args.yield_samples < 1000:
        raise CommandError(f"--yield-samples must be at least 1000 robots per pose, got {args.yield_samples}")
    return dataclasses.replace(stats, target=float(target)), float(target)


#: ``allocate``'s reading of its arguments: the project, the study's index, the study, the settings
#: with the command line's overrides, the levels.
StudyAndSettings = Callable[[argparse.Namespace], tuple[Project, int, RobotStudy, AllocationSettings, int]]


def run_yield(args: argparse.Namespace, study_and_settings: StudyAndSettings) -> int:
    """``allocate --yield``: exit 0 when verified or consistent with the target, 1 when below.

    ``study_and_settings(args)`` is ``allocate``'s reading of the project and its overrides.
    """
    from robotol.core.allocation.yield_allocation import allocate_for_yield, allocate_for_yield_over_workspace

    project, index, study, settings, levels = study_and_settings(args)
    stats, target = statistics_of(args, project)
    scope = study_scope(args, project, study)
    progress = None if args.json else ProgressBar("allocating for a yield")
    workspace = None
    try:
        if scope == "workspace":
            workspace = allocate_for_yield_over_workspace(
                study, settings, stats, target, levels=levels,
                max_combinations=project.check.max_combinations,
                samples=args.yield_samples, progress=progress)
            result = workspace.allocation
        else:
            result = allocate_for_yield(study, settings, stats, target, levels=levels,
                                        max_combinations=project.check.max_combinations,
                                        samples=args.yield_samples,
                                        progress=progress)
    except ValueError as exc:
        raise CommandError(f"{args.project}: {exc}") from None
    passed = result.passed if workspace is None else workspace.passed
    if args.output:
        saved = dataclasses.replace(project.replace_study(index, study.with_robot(result.study.robot)),
                                    statistics=stats)
        save_output(args.output, saved)
    if args.json:
        doc: dict[str, object] = {**result.to_dict(), "robot": study.robot.name, "radius": study.radius,
                                  "scope": scope, "passed": passed}
        yield_doc = doc["yield"]
        if isinstance(yield_doc, dict):  # YieldAllocationResult.yield_dict(): always a dict
            if workspace is not None:
                yield_doc["workspace"] = workspace.to_dict()
            yield_doc["assumptions"] = ASSUMPTIONS
        print_json(doc)
    else:
        print(format_yield_report(result, project.display.angle_unit))
        if workspace is not None:
            print(format_workspace_yield(workspace))
        if args.output:
            print(f"Wrote {args.output}")
    return 0 if passed else 1
