"""The robot of a report in chain (URDF) form: its chain table in place of the D-H table.

One row per joint: its name (a "name" column only when a joint has one, e.g. a URDF
joint's), the type and axis, the fixed origin (``tx``, ``ty``, ``tz`` in mm;
``roll``, ``pitch``, ``yaw`` in the project's angle unit, URDF's
``Tx·Ty·Tz·Rz(yaw)·Ry(pitch)·Rx(roll)``) and the joint range; a "factors" column
only when a joint multiplies its factors in another order (one converted from D-H).
The tolerances follow in the section's "Final tolerances" table, as for a D-H robot.
"""

from __future__ import annotations

from robotol.app.report.blocks import Block, Heading, Paragraph, Table
from robotol.app.report.cells import fmt
from robotol.core import units
from robotol.core.serial.chain import URDF_ORDER, ChainRobot

__all__ = ["DIGITS", "chain_robot_blocks"]

#: Significant digits of the chain table's numbers: a URDF's 0.13585 m shows as 135.85 mm.
DIGITS = 6


def chain_robot_blocks(robot: ChainRobot, angle_unit: str = "deg") -> list[Block]:
    """The nominal chain table (angles in ``angle_unit``), the tool point and the transforms."""
    joints = robot.chain_joints
    reordered = any(j.order != URDF_ORDER for j in joints)
    named = any(j.name for j in joints)
    columns = ["joint", *(["name"] if named else []), "type", "axis", "tx [mm]", "ty [mm]", "tz [mm]",
               *(units.header(name, True, angle_unit) for name in ("roll", "pitch", "yaw")),
               "joint range"]
    if reordered:
        columns.append("factors")

    def angle(value: float) -> str:
        return fmt(units.to_shown(value, True, angle_unit), DIGITS)

    rows = []
    for n, joint in enumerate(joints, start=1):
        row = [str(n), *([joint.name] if named else []), joint.joint_type,
               " ".join(fmt(v, 4) for v in joint.axis),
               fmt(joint.tx, DIGITS), fmt(joint.ty, DIGITS), fmt(joint.tz, DIGITS),
               angle(joint.roll), angle(joint.pitch), angle(joint.yaw)]
        if joint.qlim is None:
            row.append("—")
        elif joint.joint_type == "revolute":
            lo, hi = (units.value_text(v, True, angle_unit, DIGITS) for v in joint.qlim)
            row.append(f"{lo} … {hi}")
        else:
            row.append(f"{joint.qlim[0]:g} … {joint.qlim[1]:g} mm")
        if reordered:
            row.append("URDF" if joint.order == URDF_ORDER else " · ".join(joint.order))
        rows.append(tuple(row))
    text = (f"{robot.dof} joints in chain (URDF) form: each joint is a fixed origin "
            "Tx·Ty·Tz·Rz(yaw)·Ry(pitch)·Rx(roll) followed by its motion about (revolute) or along "
            "(prismatic) its axis; tool point at "
            f"({', '.join(fmt(v, 4) for v in robot.tool)}) mm in the last frame"
            + ("; with a base transform" if robot.base is not None else "")
            + ("; with a flange transform" if robot.flange is not None else "") + "."
            + (" Joints converted from a D-H table multiply their factors in their row's order "
               "(the factors column)." if reordered else ""))
    return [Heading("The robot", 2), Paragraph(text),
            Table(tuple(columns), tuple(rows), caption="Nominal chain table.",
                  align="lll" + ("l" if named else "") + "r" * 6 + "l" + ("l" if reordered else ""))]
