"""What every CLI command shares: loading ``P``/``T``, printing JSON, errors."""

from __future__ import annotations

import argparse
import json
import sys

from robotol.core.errors import RoboTolError
from robotol.core.io.project import ProjectFileError, load_project, save_project
from robotol.core.model import Project, RobotStudy


class CommandError(Exception):
    """A user error: printed to stderr, exit code 2."""


def load(spec: str) -> Project:
    """A project file path, a workbook ``BOOK.xlsx`` (read as ``robotol import`` does) or ``sample:NAME``."""
    if spec.lower().endswith(".xlsx") and not spec.startswith("sample:"):
        from robotol.core.io.excel import WorkbookError, read_workbook

        try:
            return read_workbook(spec)
        except WorkbookError as exc:
            raise CommandError(str(exc)) from None
    try:
        return load_project(spec)
    except ProjectFileError as exc:
        raise CommandError(str(exc)) from None


def select_study(project: Project, spec: str, robot: str | None) -> tuple[int, RobotStudy]:
    """The index and study named by ``--robot`` (default: the first), or a CommandError naming ``spec``."""
    if not project.studies:
        raise CommandError(f"{spec}: the project has no serial robot (for a delta robot use delta-design)")
    names = [s.robot.name for s in project.studies]
    if robot is None:
        return 0, project.studies[0]
    if robot not in names:
        raise CommandError(f"{spec}: no robot named {robot!r} (robots: {', '.join(names)})")
    index = names.index(robot)
    return index, project.studies[index]


def save_output(path: str, project: Project) -> None:
    """Save ``project`` to ``path`` (atomic), or a CommandError naming the path."""
    try:
        save_project(project, path)
    except OSError as exc:
        raise CommandError(f"cannot write {path}: {exc.strerror or exc}") from None
    except RoboTolError as exc:  # the atomic writer's messages already name the path
        raise CommandError(str(exc)) from None


def print_json(doc: object) -> None:
    """Print one JSON document on stdout (and nothing else there)."""
    json.dump(doc, sys.stdout, indent=1, allow_nan=False)
    sys.stdout.write("\n")


def add_scope_arguments(parser: argparse.ArgumentParser, *, certificate: bool = True) -> None:
    """``--scope survey|workspace`` and, with ``certificate``, ``--budget`` and ``--time-limit``."""
    from robotol.core.model import SCOPES

    parser.add_argument("--scope", choices=SCOPES, default=None,
                        help="what the verdict covers: the survey poses, or the workspace (joint "
                             "ranges / the delta's work region); default: the project's scope "
                             "setting, workspace when joint ranges or a work region are given")
    if certificate:
        parser.add_argument("--budget", type=int, default=None, metavar="BOXES",
                            help="boxes the workspace certificate may examine (default 200,000)")
        parser.add_argument("--time-limit", type=float, default=None, metavar="S",
                            help="stop the workspace certificate after S seconds (it then says "
                                 "\"stopped after S s: NOT PROVEN ...\"); default: no time limit, "
                                 "the verdict depends on the inputs and --budget only")


def study_scope(args: argparse.Namespace, project: Project, study: RobotStudy | None = None) -> str:
    """The scope of a command: ``--scope``, else the project's setting, else automatic."""
    from robotol.core.workspace.scope import resolve_scope

    setting = getattr(args, "scope", None) or project.check.scope
    studies = (study,) if study is not None else project.studies
    return resolve_scope(setting, studies=studies, delta=project.delta if study is None else None)


def certificate_options(args: argparse.Namespace) -> tuple[int, float | None]:
    """``(budget, time limit)`` of the workspace certificate from ``--budget``/``--time-limit``."""
    from robotol.core.workspace.scope import DEFAULT_BUDGET

    budget = DEFAULT_BUDGET if getattr(args, "budget", None) is None else args.budget
    limit = getattr(args, "time_limit", None)
    if budget < 1:
        raise CommandError(f"--budget must be >= 1 box, got {budget}")
    if limit is not None and not limit > 0:
        raise CommandError(f"--time-limit must be > 0 s, got {limit:g}")
    return budget, limit


class ProgressBar:
    """A ``progress(done, total)`` callback drawing a bar on stderr when it is a terminal."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.enabled = sys.stderr.isatty()
        self._last = -1

    def __call__(self, done: int, total: int) -> bool:
        if not self.enabled or not total:
            return True
        percent = int(100 * done / total)
        if percent != self._last:
            self._last = percent
            bar = "#" * (percent // 4)
            sys.stderr.write(f"\r{self.label} [{bar:<25}] {percent:3d}%")
            if done >= total:
                sys.stderr.write("\n")
            sys.stderr.flush()
        return True


def add_max_angle_argument(parser: argparse.ArgumentParser) -> None:
    """``--max-angle A``: the orientation limit in the project's angle unit (overrides the robot's)."""
    parser.add_argument("--max-angle", type=float, default=None, metavar="A",
                        help="orientation limit: the largest permitted rotation of the tool frame, in "
                             "the project's angle unit (overrides the robot's limit)")


def with_max_angle(args: argparse.Namespace, project: Project, study: RobotStudy) -> RobotStudy:
    """``study`` with ``--max-angle`` (read in the project's angle unit) if given, else as it is."""
    import math
    from dataclasses import replace

    from robotol.core import units

    value = getattr(args, "max_angle", None)
    if value is None:
        return study
    unit = project.display.angle_unit
    if not 0 < units.from_shown(value, True, unit) <= math.pi:
        raise CommandError(f"--max-angle must be > 0 and at most {units.value_text(math.pi, True, unit)} "
                           f"(in the project's angle unit, {units.angle_symbol(unit)}), got {value:g}")
    try:
        return replace(study, max_angle=units.from_shown(value, True, unit))
    except ValueError as exc:
        raise CommandError(f"--max-angle {value:g} {units.angle_symbol(unit)}: {exc}") from None


def angle_text(value: float | None, angle_unit: str) -> str:
    """An angle (rad) in the project's unit with its symbol: ``"0.0859437°"``, ``"0.0015 rad"``."""
    from robotol.core import units

    return units.value_text(float(value or 0.0), True, angle_unit)
