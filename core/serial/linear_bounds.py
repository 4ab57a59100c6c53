"""First-order bounds of the tool point error at one pose (the parameter Jacobian, serial paper Eq. 4).

Units: mm and rad.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robotol.core.model import SerialRobot
from robotol.core.serial.kinematics import orientation_jacobian, parameter_jacobian

__all__ = ["LinearBounds", "linear_bounds"]


@dataclass(frozen=True)
class LinearBounds:
    """First-order estimates of the tool point error at one pose, mm.

    ``worst_case`` = |J c| + Σ_k ‖J_k‖ h_k (triangle inequality, c the interval
    centres, h the half-widths) bounds the linearised error over the box;
    ``corner_max`` is the exact maximum of ‖J δ‖ over the box's corners (the
    linear model's true worst case, computed when there are at most 20
    parameters); ``per_axis`` = |J c| + Σ|J| h per coordinate; ``rss`` =
    sqrt(Σ ‖J_k‖² h_k²). ``angle_worst_case`` = |J_ω c| + Σ_k ‖J_ω,k‖ h_k, rad, is
    the same bound of the tool frame's rotation angle (J_ω the orientation
    Jacobian; for symmetric tolerances it is Σ h_k over the angular parameters,
    which bounds the exact angle too, as rotation angles add at most).
    """

    q: tuple[float, ...]
    worst_case: float
    corner_max: float | None
    per_axis: tuple[float, float, float]
    rss: float
    angle_worst_case: float = 0.0


def linear_bounds(robot: SerialRobot, q: Sequence[float]) -> LinearBounds:
    """Linear bounds from the parameter Jacobian (compare with the exact check)."""
    tolerances = robot.tolerances()
    ids = list(tolerances)
    jac = parameter_jacobian(robot, q, ids)
    turn = orientation_jacobian(robot, q, ids)
    centre = np.array([tolerances[p].center for p in ids])
    half = np.array([tolerances[p].half_width for p in ids])
    shift = jac @ centre
    col_norm = np.linalg.norm(jac, axis=0)
    corner_max = None
    if len(ids) <= 20:
        signs = ((np.arange(1 << len(ids))[:, None] >> np.arange(len(ids))) & 1) * 2.0 - 1.0
        corner_max = float(np.linalg.norm(shift + (signs * half) @ jac.T, axis=1).max())
    return LinearBounds(
        q=tuple(float(v) for v in q),
        worst_case=float(np.linalg.norm(shift) + col_norm @ half),
        corner_max=corner_max,
        per_axis=tuple(float(v) for v in np.abs(shift) + np.abs(jac) @ half),  # type: ignore[arg-type]
        rss=float(math.sqrt(np.sum((col_norm * half) ** 2))),
        angle_worst_case=float(np.linalg.norm(turn @ centre) + np.linalg.norm(turn, axis=0) @ half),
    )
