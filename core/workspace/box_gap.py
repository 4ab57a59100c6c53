"""The gap between the exact check's grid and the continuous tolerance box (issue 16 item 3).

The exact check (serial paper §III.II Eqs. 5–6, :func:`robotol.core.serial.check.scan_pose`)
evaluates ``L`` levels per toleranced parameter; the verdict is about every deviation
in the box. With ``e(δ) = p(q, δ) − p(q, 0)`` at a pose q and ρ₂ the second-order
remainder (‖e(δ) − J δ‖ ≤ ρ₂ for every δ in the box, :mod:`robotol.core.workspace.chain_bounds`):

* the first-order distance ‖J δ‖ is convex in δ, so its maximum over the box is at a
  corner, and every grid contains the corners (the levels always include both ends);
* hence for every δ in the box
  ‖e(δ)‖ ≤ max_corner ‖J δ_s‖ + ρ₂ ≤ max_corner ‖e(δ_s)‖ + 2ρ₂ ≤ grid max + 2ρ₂.

``box_upper_bound`` = min(linear corner max + ρ₂, grid max + 2ρ₂) is a proven bound of
the continuous box's maximum at that pose; the grid max is a real value, so the box's
true maximum lies in [grid max, box_upper_bound]. Units: mm.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robotol.core.errors import RoboTolError
from robotol.core.model import SerialRobot
from robotol.core.serial.check import scan_pose
from robotol.core.serial.kinematics import parameter_jacobian
from robotol.core.workspace.bounds import corner_max_bound
from robotol.core.workspace.chain_bounds import chain_bounds

#: Above this many toleranced parameters the exact corner maximum of the linear model (meet in the
#: middle, 2^P per pose) is skipped for the grid gap and only ``grid max + 2ρ₂`` is used.
GAP_CORNER_PARAMETERS = 26


@dataclass(frozen=True)
class GridGap:
    """Grid maximum against the continuous tolerance box at one pose, mm.

    Attributes
    ----------
    q : tuple of float
    levels : int
        Levels per parameter of the grid.
    grid_max : float
        Largest exact distance over the grid (a real value).
    linear_max : float or None
        Largest first-order distance ‖J δ‖ over the box (at a corner, meet in the middle
        beyond :data:`robotol.core.workspace.bounds.MAX_CORNER_PARAMETERS`); None above
        :data:`GAP_CORNER_PARAMETERS` parameters.
    remainder : float
        ρ₂, the bound of the second-order remainder over the box.
    box_upper_bound : float
        Proven bound of the exact distance over the continuous box.
    radius : float
    """

    q: tuple[float, ...]
    levels: int
    grid_max: float
    linear_max: float | None
    remainder: float
    box_upper_bound: float
    radius: float

    @property
    def gap(self) -> float:
        """``box_upper_bound − grid_max``: how far the box's maximum may exceed the grid's, mm."""
        return self.box_upper_bound - self.grid_max

    @property
    def box_passed(self) -> bool:
        """True if the whole continuous box is proven inside r at this pose."""
        return self.box_upper_bound <= self.radius

    def to_dict(self) -> dict[str, object]:
        """Plain-JSON form: the pose, the grid's maximum and the box bound (mm)."""
        return {
            "q": list(self.q), "levels": self.levels, "grid_max": self.grid_max,
            "linear_max": self.linear_max, "remainder": self.remainder,
            "box_upper_bound": self.box_upper_bound, "gap": self.gap, "radius": self.radius,
            "box_passed": self.box_passed,
        }


def grid_gap(robot: SerialRobot, q: Sequence[float], radius: float, levels: int = 3) -> GridGap:
    """The grid's maximum and a proven bound of the continuous box's maximum at pose ``q``.

    Parameters
    ----------
    robot : SerialRobot
        With its tolerances.
    q : sequence of float
        The pose (rad / mm).
    radius : float
        r, mm (reported; the bound does not depend on it).
    levels : int
        Levels of the exact check (≥ 2; the ends are always levels).
    """
    bounds = chain_bounds(robot)
    if not bounds.parameters:
        raise RoboTolError(f"robot {robot.name!r} has no toleranced parameter: nothing to verify")
    check = scan_pose(robot, q, radius, levels=levels)
    rho2 = bounds.rho2
    upper = check.max_distance + 2.0 * rho2
    linear = None
    if len(bounds.parameters) <= GAP_CORNER_PARAMETERS:
        jac = parameter_jacobian(robot, np.asarray(q, dtype=float)[None], list(bounds.parameters))
        linear = float(corner_max_bound(jac, bounds.centre, bounds.half)[0])
        # the corner max is a max of correctly rounded sums of ≤ 3P + 3 terms: ×(1 + 1e-12) covers γ_n
        upper = min(upper, linear * (1.0 + 1e-12) + rho2)
    return GridGap(
        q=check.q, levels=int(levels), grid_max=check.max_distance, linear_max=linear,
        remainder=rho2, box_upper_bound=upper, radius=float(radius),
    )
