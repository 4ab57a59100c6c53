"""RoboTol's numerical core, and its scripting API.

Nothing here imports Qt. Units are millimetres and radians throughout.

``import robotol.core`` is cheap: the names below are loaded on first use (PEP 562), so a
script pays only for what it touches::

    import robotol.core as rt

    project = rt.load_sample("robot-a")
    result = rt.check_study(project.main)   # the exact check at the survey poses

See ``docs/api.md`` for a worked script.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

#: Public name -> the module (below ``robotol.core``) that defines it.
_EXPORTS: dict[str, str] = {
    # errors and the progress contract
    "RoboTolError": "errors",
    "Cancelled": "progress",
    "ProgressCallback": "progress",
    "report": "progress",
    "wrap_progress": "progress",
    # the domain model
    "Tolerance": "model",
    "DHJoint": "model",
    "SerialRobot": "model",
    "RobotStudy": "model",
    "CheckSettings": "model",
    "AllocationSettings": "model",
    "Project": "model",
    # projects on disk
    "load_project": "io.project",
    "save_project": "io.project",
    "load_sample": "io.project",
    "sample_names": "io.project",
    # checks
    "check_study": "serial.check",
    "scan_pose": "serial.check",
    "monte_carlo": "serial.monte_carlo",
    "linear_bounds": "serial.linear_bounds",
    "TooManyCombinations": "serial.check",
    # allocation, auto-fix, transfer, workspace
    "allocate": "allocation.first_allocation",
    "autofix": "allocation.auto_fix",
    "transfer": "similarity.transfer",
    "transfer_family": "similarity.transfer",
    "find_worst_pose": "workspace.search",
    "accuracy_map": "workspace.search",
    "verify_workspace": "workspace.search",
    # delta robots
    "DeltaRobot": "delta",
    "design_tolerances": "delta",
    "check_design": "delta",
    # Excel
    "export_workbook": "io.excel",
    "read_workbook": "io.excel",
}

__all__ = sorted([*_EXPORTS, "__version__"])


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("robotol")
    except PackageNotFoundError:  # running from a checkout that was never installed
        return "0+unknown"


def __getattr__(name: str) -> object:
    if name == "__version__":
        value: object = _version()
    elif name in _EXPORTS:
        value = getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__() -> list[str]:
    return __all__


if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from robotol.core.allocation.auto_fix import autofix
    from robotol.core.allocation.first_allocation import allocate
    from robotol.core.delta import DeltaRobot, check_design, design_tolerances
    from robotol.core.errors import RoboTolError
    from robotol.core.io.excel import export_workbook, read_workbook
    from robotol.core.io.project import load_project, load_sample, sample_names, save_project
    from robotol.core.model import (
        AllocationSettings,
        CheckSettings,
        DHJoint,
        Project,
        RobotStudy,
        SerialRobot,
        Tolerance,
    )
    from robotol.core.progress import Cancelled, ProgressCallback, report, wrap_progress
    from robotol.core.serial.check import TooManyCombinations, check_study, scan_pose
    from robotol.core.serial.linear_bounds import linear_bounds
    from robotol.core.serial.monte_carlo import monte_carlo
    from robotol.core.similarity.transfer import transfer, transfer_family
    from robotol.core.workspace.search import accuracy_map, find_worst_pose, verify_workspace

    __version__: str
