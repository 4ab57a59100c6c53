"""The "check what is missing, then export" pipeline the window and ``robotol export`` share.

A workbook's Results and Combinations sheets need an exact check of every robot with survey
poses. The window may already hold some (run on the robot as it now stands); the CLI holds
none. :func:`check_and_export` runs the checks that are missing, at the project's levels and
budget, then writes the workbook, all under one progress bar.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypedDict, Unpack

from robotol.core.io.documents import ResultLike
from robotol.core.io.excel import export_workbook
from robotol.core.model import Project
from robotol.core.progress import ProgressCallback, wrap_progress
from robotol.core.serial import check as exact_check
from robotol.core.serial.check import CheckResult

if TYPE_CHECKING:
    from robotol.core.delta import DeltaCheck

#: Share of the job's progress bar the missing checks take.
CHECK_PROGRESS_SHARE = 0.3


class ExportOptions(TypedDict, total=False):
    """The options of :func:`robotol.core.io.excel.export_workbook` that :func:`check_and_export` passes on.

    They go on as given; ``check``, ``combination_levels`` and ``progress`` it sets itself.
    """

    allocation: ResultLike | None
    autofix: ResultLike | None
    transfer: ResultLike | None
    delta_design: ResultLike | None
    workspace: ResultLike | None
    accuracy_map: ResultLike | None
    combinations: bool | int
    combination_selection: str
    max_combination_rows: int | None
    sheet_row_limit: int
    solver: bool
    inputs: Sequence[str | os.PathLike[str]]
    keep_user_content: bool
    force: bool
    readme_notes: Sequence[tuple[str, str]]
    angle_unit: str | None
    delta_check: DeltaCheck | None


@dataclass(frozen=True)
class ExportedWorkbook:
    """What :func:`check_and_export` wrote.

    Attributes
    ----------
    path : str
    checks : tuple of CheckResult
        The check of every robot with survey poses, in project order (empty without results).
    checked_here : int
        How many of them this call ran (the others were given).
    dropped : tuple of str
        What of the user's the export dropped (``force=True`` only), in words.
    """

    path: str
    checks: tuple[CheckResult, ...]
    checked_here: int
    dropped: tuple[str, ...] = ()

    def summary(self) -> str:
        """``robot-a PASS (0.869220 mm), …`` for a status line."""
        return ", ".join(f"{c.robot} {c.verdict.upper()} ({c.max_distance:.6f} mm)" for c in self.checks)


def check_and_export(
    project: Project,
    path: str | os.PathLike[str],
    *,
    levels: int | None = None,
    held_checks: Mapping[str, CheckResult] | None = None,
    results: bool = True,
    progress: ProgressCallback | None = None,
    **export_options: Unpack[ExportOptions],
) -> ExportedWorkbook:
    """Check every robot with survey poses that ``held_checks`` lacks, then export the workbook.

    Parameters
    ----------
    project : Project
    path : path-like
        The ``.xlsx`` to write (atomically).
    levels : int, optional
        Levels of the checks and of the combinations table (default: the project's).
    held_checks : mapping of robot name to CheckResult, optional
        Checks already made of robots as they now stand, at ``levels``; the others are run.
    results : bool
        False writes the project only (no checks, no Results or Combinations sheets).
    progress : callable, optional
        ``progress(done, total) -> bool`` over the whole job; False cancels.
    **export_options
        Passed on to :func:`robotol.core.io.excel.export_workbook` (allocation, autofix,
        transfer, delta_design, workspace, accuracy_map, combinations, solver, inputs …).
    """
    levels = project.check.levels if levels is None else levels
    held = held_checks or {}
    studies = [s for s in project.studies if s.poses] if results else []
    missing = sum(s.robot.name not in held for s in studies)
    share = CHECK_PROGRESS_SHARE if missing else 0.0
    checks = complete_checks(project, levels=levels, held_checks=held, results=results,
                             progress=wrap_progress(progress, 0.0, share))
    if not results:
        export_options["combinations"] = False
    elif project.delta is not None and "delta_check" not in export_options \
            and export_options.get("delta_design") is None:
        from robotol.core.delta import check_design

        export_options["delta_check"] = check_design(project.delta)  # verdict and f per pose
    dropped = export_workbook(project, path, check=list(checks) or None, combination_levels=levels,
                              progress=wrap_progress(progress, share, 1.0), **export_options)
    return ExportedWorkbook(os.fspath(path), checks, missing, tuple(dropped or ()))


def complete_checks(
    project: Project,
    *,
    levels: int | None = None,
    held_checks: Mapping[str, CheckResult] | None = None,
    results: bool = True,
    progress: ProgressCallback | None = None,
) -> tuple[CheckResult, ...]:
    """The exact check of every robot with survey poses, running those ``held_checks`` lacks.

    ``progress`` sees only the checks that run; ``results=False`` gives ``()``.
    """
    levels = project.check.levels if levels is None else levels
    held = dict(held_checks or {})
    studies = [s for s in project.studies if s.poses] if results else []
    missing = [s for s in studies if s.robot.name not in held]
    for k, study in enumerate(missing):
        held[study.robot.name] = exact_check.check_study(
            study, levels=levels, max_combinations=project.check.max_combinations,
            progress=wrap_progress(progress, k / len(missing), (k + 1) / len(missing)))
    return tuple(held[s.robot.name] for s in studies)


__all__ = ["CHECK_PROGRESS_SHARE", "ExportedWorkbook", "check_and_export", "complete_checks"]
