"""What the Results tab shows of one pose, prepared off the GUI thread (no Qt here).

:func:`prepare_pose` computes, for one pose of an exact check, everything the
Results panel needs beyond the check itself: every combination's tool point and
the table's default order (for :class:`~robotol.app.gui.models.combinations_model.CombinationsModel`),
the scatter's down-sample and its points, each parameter's first-order
contribution, and (with the first pose of a check) the contributions over all
poses. The window runs it in a worker; the panel then only hands arrays to its
model and artists.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from robotol.app.figures.draw import scatter_sample
from robotol.app.gui.models.combinations_model import visible_order
from robotol.core.model import RobotStudy
from robotol.core.serial.check import CheckResult, combination_points
from robotol.core.serial.contributions import Contributions, contributions_over_poses, error_contributions

Array = NDArray[np.float64]
#: Above this many combinations the tool points of a pose are not kept whole (8 bytes × 3 each).
KEEP_POINTS_LIMIT = 4_000_000


@dataclass(frozen=True)
class PoseView:
    """One pose of a check as the Results tab shows it.

    Attributes
    ----------
    pose : int
        The pose, from 0.
    points : ndarray, shape (N, 3), or None
        Every combination's tool point, mm (None without distances or above
        :data:`KEEP_POINTS_LIMIT`).
    order : ndarray of int, shape (N,), or None
        The combinations by distance, largest first (the table's default order).
    scatter_points : ndarray, shape (k, 3)
        The tool points the scatter shows, mm.
    scatter_outside : ndarray of bool, shape (k,)
    contributions : Contributions
        First-order contribution of each toleranced parameter at the pose.
    over_poses : Contributions or None
        Each parameter's largest contribution over every survey pose of the study
        (:func:`~robotol.core.serial.contributions.contributions_over_poses`), when asked for.
    """

    pose: int
    points: Array | None
    order: NDArray[np.int64] | None
    scatter_points: Array
    scatter_outside: NDArray[np.bool_]
    contributions: Contributions
    over_poses: Contributions | None = None

    def fits(self, study: RobotStudy, result: CheckResult) -> bool:
        """Whether this view belongs to pose :attr:`pose` of ``result`` (sizes agree)."""
        if not 0 <= self.pose < len(result.poses):
            return False
        check = result.poses[self.pose]
        return self.points is None or (check.distances is not None
                                       and self.points.shape[0] == check.distances.size)


def prepare_pose(study: RobotStudy, result: CheckResult, pose: int, *,
                 over_poses: bool = False) -> PoseView:
    """The :class:`PoseView` of pose ``pose`` (from 0) of ``result``, the check of ``study``.

    ``over_poses`` also computes the contributions over every pose of the study.
    """
    check = result.poses[pose]
    robot = study.robot
    points: Array | None = None
    order: NDArray[np.int64] | None = None
    if check.distances is None:
        scatter = np.array([check.worst_point], dtype=float)
        outside = np.array([check.max_distance > check.radius])
    else:
        count = check.distances.size
        indices = scatter_sample(check.distances, check.radius)
        if count <= KEEP_POINTS_LIMIT:
            points = combination_points(robot, check.q, np.arange(count), levels=result.levels)
            scatter = points[indices]
            order = visible_order(check.distances, count, descending=True)
        else:
            scatter = combination_points(robot, check.q, indices, levels=result.levels)
        outside = check.distances[indices] > check.radius
    over = contributions_over_poses(robot, study.poses) if over_poses else None
    return PoseView(pose, points, order, scatter, outside, error_contributions(robot, check.q), over)


def prepare_worst(study: RobotStudy, result: CheckResult) -> dict[int, PoseView]:
    """``{worst pose: PoseView}``: what the Results tab shows first (empty without poses)."""
    if not result.poses:
        return {}
    return {result.worst_pose: prepare_pose(study, result, result.worst_pose, over_poses=True)}
