"""``robotol import ROBOT.urdf -o OUT.robotol.json``: a chain-robot project from a URDF file.

``robotol import`` dispatches here on the ``.urdf`` suffix (:mod:`.import_workbook`
reads workbooks). The chain runs from ``--base`` to ``--tip`` (default: the root link
and the only leaf); every non-zero origin number and every joint gets the default
tolerance of its kind; the survey poses are the middle of the joint ranges and
``--poses - 1`` seeded random poses within them. ``--dh [standard|modified]`` writes
the robot as a D-H table instead (:func:`robotol.core.serial.chain_to_dh.convert_chain_to_dh`:
same tool frame at every pose, Hayati's beta where consecutive axes are parallel, the
same default tolerances by kind on the D-H numbers).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from robotol.app.cli.common import CommandError, print_json

if TYPE_CHECKING:
    from robotol.core.model import SerialRobot


def is_urdf(path: str) -> bool:
    """True for a ``*.urdf`` path (any case)."""
    return Path(path).suffix.lower() == ".urdf"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options only a URDF import reads."""
    group = parser.add_argument_group("URDF import (ROBOT.urdf)")
    group.add_argument("--base", default=None, help="link the chain starts at (default: the root)")
    group.add_argument("--tip", default=None, help="link the chain ends at (default: the only leaf)")
    group.add_argument("--radius", type=float, default=1.0,
                       help="permitted error sphere radius r, mm (default 1)")
    group.add_argument("--poses", type=int, default=5,
                       help="survey poses: the mid-range pose and N-1 random ones (default 5)")
    group.add_argument("--length-tol", type=float, default=0.05,
                       help="± default on non-zero origin tx/ty/tz and prismatic joints, mm (default 0.05)")
    group.add_argument("--angle-tol", type=float, default=math.degrees(1e-4),
                       help="± default on non-zero origin roll/pitch/yaw, degrees (default 0.0057)")
    group.add_argument("--joint-tol", type=float, default=math.degrees(1e-4),
                       help="± default on every revolute joint, degrees (default 0.0057)")
    group.add_argument("--dh", nargs="?", const="standard", default=None, choices=("standard", "modified"),
                       help="write the robot as a D-H table (standard, the default, or modified) with "
                            "Hayati's beta where consecutive axes are parallel, instead of the chain form")


def run(args: argparse.Namespace) -> int:
    """Import ``args.workbook`` (a URDF path) and write or print the project."""
    from robotol.core.errors import RoboTolError
    from robotol.core.io.project import project_to_dict, save_project
    from robotol.core.io.urdf import URDFError, import_urdf, urdf_project
    from robotol.core.serial.chain_to_dh import ChainToDHError, convert_chain_to_dh

    if args.output is None and not args.json:
        raise CommandError("give -o OUT.robotol.json (or --json to print the project)")
    if args.output is not None and not Path(args.output).parent.exists():
        raise CommandError(f"{Path(args.output).parent}: no such folder")
    if args.solver or args.round:
        raise CommandError("--solver and --round read workbooks, not URDF files")
    for option in ("length_tol", "angle_tol", "joint_tol"):
        value = getattr(args, option)
        if not (math.isfinite(value) and value >= 0):
            raise CommandError(f"--{option.replace('_', '-')} must be a number >= 0, got {value}")
    if not 1 <= args.poses <= 1000:
        raise CommandError(f"--poses must be from 1 to 1,000, got {args.poses}")
    defaults = {"length": args.length_tol, "angle": math.radians(args.angle_tol),
                "joint": math.radians(args.joint_tol)}
    try:
        imported = import_urdf(args.workbook, args.base, args.tip, defaults)
        robot: SerialRobot = imported.robot
        conversion = None
        if getattr(args, "dh", None) is not None:
            conversion = convert_chain_to_dh(robot, args.dh, **defaults)
            robot = conversion.robot
        joints = ", ".join(f"{k} {n}" for k, n in enumerate(imported.joint_names, start=1))
        project = urdf_project(imported, Path(args.workbook).name, radius=args.radius, poses=args.poses)
        if conversion is not None:
            project = replace(
                project,
                studies=tuple(study.with_robot(robot) for study in project.studies),
                notes=f"{project.notes} Converted to a {args.dh} D-H table; {conversion.hayati_text()}.",
            )
    except (URDFError, ChainToDHError) as exc:
        raise CommandError(str(exc)) from None
    except ValueError as exc:
        raise CommandError(f"{args.workbook}: {exc}") from None
    if args.output is not None:
        try:
            save_project(project, args.output, inputs=[args.workbook])
        except OSError as exc:
            raise CommandError(f"{args.output}: cannot write: {exc}") from None
        except RoboTolError as exc:
            raise CommandError(str(exc)) from None
    if args.json:
        print_json(project_to_dict(project))
    else:
        print(f"wrote {args.output}: robot {robot.name!r} ({robot.dof} joints from {imported.base} "
              f"to {imported.tip}, {len(robot.tolerances())} toleranced numbers, "
              f"{len(project.main.poses)} poses)")
        print(f"  joints: {joints}")
        if conversion is not None:
            print(f"  written as a {args.dh} D-H table; {conversion.hayati_text()}")
        if imported.folded:
            print(f"  fixed joints folded: {', '.join(imported.folded)}")
    return 0
