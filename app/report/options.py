"""What :func:`robotol.app.report.build_report` runs besides the exact check."""

from __future__ import annotations

from dataclasses import dataclass

from robotol.core.model import RobotStudy

__all__ = ["SCATTER_POINTS", "ReportOptions"]

#: Most perturbed tool points the sphere scatter shows.
SCATTER_POINTS = 4000


@dataclass(frozen=True)
class ReportOptions:
    """What :func:`robotol.app.report.build_report` runs besides the exact check.

    Parameters
    ----------
    levels : int, optional
        Levels per toleranced parameter of the exact check (default: the project's).
    allocate : bool
        Serial: replace the tolerances by :func:`robotol.core.allocation.first_allocation.allocate` (GRG first
        allocation, checked). Delta: replace them by the cost-minimal design of
        Eqs. 20–21 (:func:`robotol.core.delta.design_tolerances`).
    autofix : bool
        Serial: run :func:`robotol.core.allocation.first_allocation.autofix` on the (allocated) tolerances.
    transfer : bool
        Transfer the first robot's tolerances to every other robot of the project
        (:func:`robotol.core.similarity.transfer.transfer`) and report the working.
    targets : tuple of RobotStudy
        Target robots (with their radii and survey poses) of a transfer from the
        project's first robot, e.g. the robots of another project (``--target T``);
        implies ``transfer``.
    robots : tuple of str
        Serial robots to report (default: all of the project).
    source : str
        Where the project came from (a path or ``sample:NAME``), printed in the header.
    scatter_points : int
        Most points of the sphere scatter.
    plots : bool
        Include the plots (False: tables and text only, much faster to render).
    author : str
        Who prepared the report, for the title block (empty: left blank to fill in).
    revision : str
        The document's revision, for the title block (empty: left blank).
    scope : {"survey", "workspace"}, optional
        What the verdicts cover (default: the project's ``check.scope``, automatic:
        workspace when joint ranges or a delta work region are given).
    budget, time_limit : int, float, optional
        Boxes and seconds of each workspace certificate (default: :mod:`robotol.core.workspace.scope`'s).
    """

    levels: int | None = None
    allocate: bool = False
    autofix: bool = False
    transfer: bool = False
    targets: tuple[RobotStudy, ...] = ()
    robots: tuple[str, ...] = ()
    source: str = ""
    scatter_points: int = SCATTER_POINTS
    plots: bool = True
    author: str = ""
    revision: str = ""
    scope: str | None = None
    budget: int | None = None
    time_limit: float | None = None
