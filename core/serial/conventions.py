"""Conversion of a D-H table between the standard and the modified convention.

Both describe the same kinematics: regroup the standard chain

    Π_i Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)
  = Rz(θ_1) Tz(d_1) · Π_{i<n} [Rx(α_i) Tx(a_i) Rz(θ_{i+1}) Tz(d_{i+1})] · Tx(a_n) Rx(α_n)

(a translation along x commutes with a rotation about x), so the modified row
i+1 takes (α_i, a_i) of standard row i, and the last (a_n, α_n) become a fixed
flange transform. The reverse moves the first modified (α, a) into the base.
Tolerances move with their parameters; one that would land in a fixed base
or flange transform cannot be kept and is refused, as is a Hayati β (whose
rotation about y does not commute with the translation along x).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from robotol.core.model import Convention, DHJoint, SerialRobot, Tolerance
from robotol.core.serial.kinematics import elementary_matrices


def convert(robot: SerialRobot, convention: Convention) -> SerialRobot:
    """``robot`` in ``convention`` with the same tool-point kinematics and tool frame."""
    if convention == robot.convention:
        return robot
    if convention == "modified":
        return to_modified(robot)
    if convention == "standard":
        return to_standard(robot)
    raise ValueError(f"convention must be 'standard' or 'modified', got {convention!r}")


def _refuse_beta(robot: SerialRobot) -> None:
    for i, joint in enumerate(robot.joints, start=1):
        if joint.beta != 0.0 or not joint.tolerance("beta").is_zero:
            raise ValueError(
                f"joint {i}: a Hayati beta cannot be carried across D-H conventions; "
                "convert the table without it"
            )


def _matrix(rows: tuple[tuple[float, ...], ...] | None) -> np.ndarray:
    return np.eye(4) if rows is None else np.array(rows, dtype=float)


def _as_rows(matrix: np.ndarray) -> tuple[tuple[float, ...], ...] | None:
    if np.array_equal(matrix, np.eye(4)):
        return None
    return tuple(tuple(float(v) for v in row) for row in matrix)


def _split_tolerances(
    joint: DHJoint, moving: tuple[str, ...]
) -> tuple[dict[str, Tolerance], dict[str, Tolerance]]:
    stay = {k: v for k, v in joint.tolerances.items() if k not in moving}
    move = {k: v for k, v in joint.tolerances.items() if k in moving}
    return stay, move


def to_modified(robot: SerialRobot) -> SerialRobot:
    """Standard D-H → modified (Craig) D-H."""
    if robot.convention == "modified":
        return robot
    _refuse_beta(robot)
    joints = robot.joints
    last = joints[-1]
    for name in ("a", "alpha"):
        if not last.tolerance(name).is_zero:
            raise ValueError(
                f"joint {robot.dof}: a tolerance on {name}{robot.dof} would move into the fixed "
                "flange transform in the modified convention; it cannot be kept"
            )
    rows = []
    carried: dict[str, Tolerance] = {}
    alpha_prev, a_prev = 0.0, 0.0
    for joint in joints:
        stay, move = _split_tolerances(joint, ("a", "alpha"))
        rows.append(replace(joint, alpha=alpha_prev, a=a_prev, beta=0.0,
                            tolerances={**stay, **carried}))
        carried = move
        alpha_prev, a_prev = joint.alpha, joint.a
    flange = (elementary_matrices("T", 0, last.a) @ elementary_matrices("R", 0, last.alpha)
              @ _matrix(robot.flange))
    return replace(robot, joints=tuple(rows), convention="modified", flange=_as_rows(flange))


def to_standard(robot: SerialRobot) -> SerialRobot:
    """Modified (Craig) D-H → standard D-H."""
    if robot.convention == "standard":
        return robot
    _refuse_beta(robot)
    joints = robot.joints
    first = joints[0]
    for name in ("a", "alpha"):
        if not first.tolerance(name).is_zero:
            raise ValueError(
                f"joint 1: a tolerance on {name}1 would move into the fixed base transform in "
                "the standard convention; it cannot be kept"
            )
    base = (_matrix(robot.base) @ elementary_matrices("R", 0, first.alpha)
            @ elementary_matrices("T", 0, first.a))
    rows = []
    for i, joint in enumerate(joints):
        nxt = joints[i + 1] if i + 1 < len(joints) else None
        stay, _ = _split_tolerances(joint, ("a", "alpha"))
        moved = {} if nxt is None else {k: v for k, v in nxt.tolerances.items() if k in ("a", "alpha")}
        rows.append(replace(
            joint,
            alpha=0.0 if nxt is None else nxt.alpha,
            a=0.0 if nxt is None else nxt.a,
            beta=0.0,
            tolerances={**stay, **moved},
        ))
    return replace(robot, joints=tuple(rows), convention="standard", base=_as_rows(base))
