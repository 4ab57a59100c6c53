"""The accuracy map: the linear worst-case error over a grid of two joints (a heat map).

Part of the workspace verification (:mod:`robotol.core.workspace.search` re-exports it): each
cell gets the linear bound of :mod:`robotol.core.workspace.bounds` at its pose, the other
joints fixed or maximised over by sampling. With an orientation limit the same bound of
the tool frame's rotation angle (from the orientation Jacobian, rad) is mapped beside it.

Units: mm and rad (prismatic joint values in mm).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from robotol.core.model import RobotStudy, SerialRobot
from robotol.core.progress import ProgressCallback, report
from robotol.core.serial.kinematics import orientation_jacobian, parameter_jacobian
from robotol.core.workspace.bounds import (
    Array,
    BoundKind,
    joint_ranges,
    linear_error,
    resolve_bound,
    tolerance_vectors,
)
from robotol.core.workspace.defaults import DEFAULT_MAP_STEPS, DEFAULT_SEED


@dataclass(frozen=True)
class AccuracyMap:
    """Linear worst-case error over a grid of two joints (a heat map).

    Attributes
    ----------
    joint_x, joint_y : int
        Joint numbers (from 1) on the two axes.
    x_values : ndarray, shape (nx,)
    y_values : ndarray, shape (ny,)
        Joint values of the grid (rad / mm).
    error_grid : ndarray, shape (ny, nx)
        Linear worst-case error, mm; row ``i`` is ``y_values[i]`` (image order:
        ``imshow(error_grid, origin="lower", extent=...)``).
    radius : float
        Permitted sphere radius r, mm.
    bound : {"worst_case", "corner_max"}
    fixed_q : tuple of float
        Values of the other joints (used when ``samples == 0``).
    samples : int
        Random settings of the other joints maximised over per cell (0: fixed).
    angle_grid : ndarray, shape (ny, nx), or None
        With an orientation limit: the same linear bound of the tool frame's rotation
        angle, rad (None without a limit).
    angle_limit : float or None
        The orientation limit, rad.
    """

    joint_x: int
    joint_y: int
    x_values: Array
    y_values: Array
    error_grid: Array
    radius: float
    bound: str = "worst_case"
    fixed_q: tuple[float, ...] = ()
    samples: int = 0
    units: tuple[str, str] = ("rad", "rad")
    robot: str = field(default="", compare=False)
    angle_grid: Array | None = field(default=None, compare=False)
    angle_limit: float | None = None

    @property
    def max_angle(self) -> float | None:
        """Largest linear bound of the rotation angle over the grid, rad (None without a limit)."""
        if self.angle_grid is None:
            return None
        return float(self.angle_grid.max()) if self.angle_grid.size else 0.0

    @property
    def exceeding_angle_cells(self) -> int | None:
        """Grid cells whose rotation bound exceeds the limit (None without a limit)."""
        if self.angle_grid is None or self.angle_limit is None:
            return None
        return int(np.count_nonzero(self.angle_grid > self.angle_limit))

    @property
    def max_error(self) -> float:
        """Largest linear worst-case error of the grid, mm."""
        return float(self.error_grid.max()) if self.error_grid.size else 0.0

    @property
    def worst_cell(self) -> tuple[float, float]:
        """(x, y) joint values of the largest error."""
        i, j = np.unravel_index(int(np.argmax(self.error_grid)), self.error_grid.shape)
        return float(self.x_values[j]), float(self.y_values[i])

    @property
    def exceeding_cells(self) -> int:
        """Grid cells whose error exceeds r."""
        return int(np.count_nonzero(self.error_grid > self.radius))

    def to_dict(self) -> dict[str, object]:
        """Plain data for the GUI heat map and the Excel sheet (lists, mm and rad/mm)."""
        return {
            "robot": self.robot,
            "joint_x": self.joint_x,
            "joint_y": self.joint_y,
            "x_values": [float(v) for v in self.x_values],
            "y_values": [float(v) for v in self.y_values],
            "units": list(self.units),
            "error_grid": [[float(v) for v in row] for row in self.error_grid],
            "radius": self.radius,
            "bound": self.bound,
            "fixed_q": list(self.fixed_q),
            "samples": self.samples,
            "max_error": self.max_error,
            "worst_cell": list(self.worst_cell),
            "exceeding_cells": self.exceeding_cells,
            "angle_limit": self.angle_limit,
            "angle_grid": None if self.angle_grid is None else
            [[float(v) for v in row] for row in self.angle_grid],
            "max_angle": self.max_angle,
            "exceeding_angle_cells": self.exceeding_angle_cells,
        }



def _joint_index(robot: SerialRobot, joint: int, what: str) -> int:
    if int(joint) != joint or not 1 <= joint <= robot.dof:
        raise ValueError(f"{what} must be a joint number from 1 to {robot.dof}, got {joint!r}")
    return int(joint) - 1


def accuracy_map(
    study: RobotStudy,
    joint_x: int,
    joint_y: int,
    *,
    steps: int | tuple[int, int] = DEFAULT_MAP_STEPS,
    x_values: Sequence[float] | None = None,
    y_values: Sequence[float] | None = None,
    q: Sequence[float] | None = None,
    samples: int = 0,
    bound: BoundKind = "auto",
    seed: int | None = DEFAULT_SEED,
    progress: ProgressCallback | None = None,
) -> AccuracyMap:
    """Linear worst-case error of the tool point over a grid of two joints.

    Parameters
    ----------
    study : RobotStudy
        Robot with tolerances and the radius r (mm).
    joint_x, joint_y : int
        Joint numbers (from 1) on the x and y axes; different.
    steps : int or (int, int)
        Grid points along x and y over each joint's ``qrange`` (ignored for an
        axis whose values are given).
    x_values, y_values : sequence of float, optional
        Explicit grid values (rad / mm).
    q : sequence of float, optional
        Values of the other joints (default: the first survey pose, or the
        middle of each range).
    samples : int
        0 keeps the other joints at ``q``; ``n > 0`` maximises each cell over
        ``n`` random settings of the other joints over their ranges (the same
        settings for every cell, ``default_rng(seed)``).
    bound : {"auto", "worst_case", "corner_max"}
        ``auto`` takes ``corner_max`` (the linear model's exact worst case)
        when the corners are affordable, else ``worst_case``.

    Returns
    -------
    AccuracyMap
        ``error_grid`` has shape (ny, nx), mm; with an orientation limit (``study.max_angle``)
        also ``angle_grid``, the same bound of the rotation angle, rad.
    """
    robot = study.robot
    ix = _joint_index(robot, joint_x, "joint_x")
    iy = _joint_index(robot, joint_y, "joint_y")
    if ix == iy:
        raise ValueError(f"joint_x and joint_y must differ, both are {joint_x}")
    if int(samples) != samples or samples < 0:
        raise ValueError(f"samples must be an integer >= 0, got {samples}")
    nx, ny = (steps, steps) if isinstance(steps, int) else steps
    lower, upper = joint_ranges(robot)

    def axis(values: Sequence[float] | None, count: int, index: int, what: str) -> Array:
        if values is None:
            if int(count) != count or count < 2:
                raise ValueError(f"steps must be >= 2 per axis, got {count}")
            return np.linspace(lower[index], upper[index], int(count))
        arr = np.asarray(values, dtype=float).reshape(-1)
        if arr.size == 0 or not np.all(np.isfinite(arr)):
            raise ValueError(f"{what} must be a non-empty list of finite joint values")
        return arr

    xs = axis(x_values, nx, ix, "x_values")
    ys = axis(y_values, ny, iy, "y_values")
    if q is None:
        base_q = np.array(study.poses[0], dtype=float) if study.poses else 0.5 * (lower + upper)
    else:
        base_q = np.asarray(q, dtype=float).reshape(-1)
        if base_q.size != robot.dof or not np.all(np.isfinite(base_q)):
            raise ValueError(f"q must have {robot.dof} finite joint values, got {list(base_q)}")
    ids, centre, half = tolerance_vectors(robot)
    cells = xs.size * ys.size
    others = int(samples) if samples else 1
    corners_ok = cells * others * (1 << min(len(ids), 30)) <= 1 << 28
    kind = resolve_bound(bound, len(ids), corners_affordable=corners_ok)

    if samples:
        rng = np.random.default_rng(seed)
        other_q = rng.uniform(lower, upper, (int(samples), robot.dof))
    else:
        other_q = base_q[None]
    grid = np.empty((ys.size, xs.size))
    limit = study.max_angle
    angles = None if limit is None else np.empty((ys.size, xs.size))
    report(progress, 0, ys.size)
    for i, y in enumerate(ys):
        poses = np.broadcast_to(other_q, (xs.size,) + other_q.shape).copy()  # (nx, m, n)
        poses[..., ix] = xs[:, None]
        poses[..., iy] = y
        jac = parameter_jacobian(robot, poses.reshape(-1, robot.dof), ids)
        grid[i] = linear_error(jac, centre, half, kind).reshape(xs.size, -1).max(axis=1)
        if angles is not None:
            turn = orientation_jacobian(robot, poses.reshape(-1, robot.dof), ids)
            angles[i] = linear_error(turn, centre, half, kind).reshape(xs.size, -1).max(axis=1)
        report(progress, i + 1, ys.size)

    def unit(index: int) -> str:
        return "mm" if robot.joints[index].joint_type == "prismatic" else "rad"

    return AccuracyMap(
        joint_x=ix + 1, joint_y=iy + 1, x_values=xs, y_values=ys, error_grid=grid,
        radius=study.radius, bound=kind, fixed_q=tuple(float(v) for v in base_q),
        samples=int(samples), units=(unit(ix), unit(iy)), robot=robot.name,
        angle_grid=angles, angle_limit=limit,
    )



__all__ = ["AccuracyMap", "accuracy_map"]
