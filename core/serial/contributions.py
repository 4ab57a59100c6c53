"""Each toleranced parameter's contribution to the tool point error, ranked (pure, no Qt).

Two measures per parameter k, both in mm:

* **one at a time** (3DCS's HLM, "high-low-median"): parameter k alone moved to
  its lower and to its upper limit, every other parameter nominal; the larger
  exact (forward-kinematics) distance of the tool point from the nominal one;
* **linear**, ``‖J_k‖ h_k`` (below).

A parameter's *share of the worst case* is its one-at-a-time distance over the
sum of all of them (to first order that sum is the worst case's linear bound,
apart from the centre shift ``‖J c‖``); ranked largest first with a cumulative
share, this answers "which tolerances drive the error". Over all poses each
parameter takes its largest value over the poses (:func:`contributions_over_poses`).

With the parameter Jacobian ``J`` (``robotol.core.serial.kinematics.parameter_jacobian``, columns
``J_k`` in mm per mm or mm per rad) and each tolerance's half-width ``h_k`` and
centre ``c_k``, the linearised error over the tolerance box is bounded by

    ‖J c‖ + Σ_k ‖J_k‖ h_k            (``robotol.core.serial.linear_bounds.linear_bounds().worst_case``),

so ``‖J_k‖ h_k`` is parameter k's share of that bound: how far the tool point
moves, to first order, when parameter k alone goes from its interval's centre
to either end. Units: mm.

For the orientation limit the same one-at-a-time measure is taken of the tool frame's
rotation-error angle (:func:`angle_one_at_a_time`, rad): the exact angle of ``R_nomᵀ·R``
with parameter k alone at either limit. Lengths and prismatic joints score 0 (they do not
turn the tool); the auto-fix ranks the parameters by it when a pose fails on the angle.

Moved from ``robotol.app.figures.contributions`` (the numerics belong in core).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from robotol.core.model import SerialRobot
from robotol.core.serial.kinematics import forward, parameter_jacobian, tool_position
from robotol.core.serial.rotation_split import rotation_angle

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Contributions:
    """Contributions at one pose (or the largest over several, :func:`contributions_over_poses`).

    Attributes
    ----------
    parameters : tuple of str, length P
        Toleranced parameter ids, in the robot's order.
    values : ndarray, shape (P,)
        ``‖J_k‖·h_k`` per parameter, mm.
    centre_shift : float
        ``‖J c‖``: the displacement caused by the intervals' centres (0 for
        symmetric tolerances), mm.
    one_at_a_time : ndarray, shape (P,)
        Exact distance of the tool point from nominal with parameter k alone at
        its lower or upper limit, the larger of the two, mm.
    """

    parameters: tuple[str, ...]
    values: Array
    centre_shift: float
    one_at_a_time: Array = field(default_factory=lambda: np.zeros(0))

    def worst_case_shares(self) -> Array:
        """Each parameter's one-at-a-time distance over their sum: its share of the worst case (sums to 1)."""
        total = float(self.one_at_a_time.sum())
        return self.one_at_a_time / total if total > 0 else np.zeros_like(self.one_at_a_time)

    def ranking(self) -> NDArray[np.int64]:
        """Parameter indices, the largest one-at-a-time contribution first (ties: robot order)."""
        return np.argsort(-self.one_at_a_time, kind="stable").astype(np.int64)

    @property
    def bound(self) -> float:
        """The first-order worst-case bound ``‖J c‖ + Σ ‖J_k‖ h_k``, mm."""
        return self.centre_shift + float(self.values.sum())

    def shares(self) -> Array:
        """Each parameter's fraction of ``Σ ‖J_k‖ h_k`` (zeros when nothing is toleranced)."""
        total = float(self.values.sum())
        return self.values / total if total > 0 else np.zeros_like(self.values)


def error_contributions(robot: SerialRobot, q: Sequence[float]) -> Contributions:
    """``‖J_k‖·h_k`` of every toleranced parameter of ``robot`` at pose ``q``.

    Parameters
    ----------
    robot : SerialRobot
        With its tolerances (zero-width ones are skipped).
    q : sequence of float, length n
        The pose, rad / mm.
    """
    tolerances = robot.tolerances()
    ids = list(tolerances)
    if not ids:
        return Contributions((), np.zeros(0), 0.0, np.zeros(0))
    pose = np.asarray(q, dtype=float)
    jac = parameter_jacobian(robot, pose, ids)
    half = np.array([tolerances[p].half_width for p in ids])
    centre = np.array([tolerances[p].center for p in ids])
    return Contributions(
        parameters=tuple(ids),
        values=np.linalg.norm(jac, axis=0) * half,
        centre_shift=float(np.linalg.norm(jac @ centre)),
        one_at_a_time=one_at_a_time(robot, pose, ids),
    )


def one_at_a_time(robot: SerialRobot, q: Sequence[float] | Array, parameters: Sequence[str]) -> Array:
    """Exact tool point distance with each parameter alone at its lower, then upper limit; the larger.

    One batched forward-kinematics call over the 2·P single-parameter deviations;
    shape (P,), mm.
    """
    count = len(parameters)
    if count == 0:
        return np.zeros(0)
    pose = np.asarray(q, dtype=float)
    deviations = _each_alone_at_its_limits(robot, parameters)
    nominal = tool_position(robot, pose)
    points = tool_position(robot, np.broadcast_to(pose, (2 * count, pose.size)), deviations)
    distances = np.linalg.norm(points - nominal, axis=1).reshape(count, 2)
    return distances.max(axis=1)


def angle_one_at_a_time(robot: SerialRobot, q: Sequence[float] | Array,
                        parameters: Sequence[str]) -> Array:
    """Exact rotation-error angle with each parameter alone at its lower, then upper limit; the larger.

    The angle of ``R_nomᵀ·R`` (the tool frame's rotation error) from one batched forward
    kinematics call over the 2·P single-parameter deviations; shape (P,), rad.
    """
    count = len(parameters)
    if count == 0:
        return np.zeros(0)
    pose = np.asarray(q, dtype=float)
    deviations = _each_alone_at_its_limits(robot, parameters)
    nominal = forward(robot, pose)[:3, :3]
    frames = forward(robot, np.broadcast_to(pose, (2 * count, pose.size)), deviations)
    angles = rotation_angle(nominal.T @ frames[:, :3, :3]).reshape(count, 2)
    return angles.max(axis=1)


def angle_contributions_over_poses(robot: SerialRobot, poses: Sequence[Sequence[float]],
                                   parameters: Sequence[str] | None = None) -> Array:
    """Each parameter's largest one-at-a-time rotation angle over ``poses``, rad (zeros for none).

    ``parameters`` defaults to the robot's toleranced ones, in the robot's order.
    """
    ids = list(robot.tolerances()) if parameters is None else list(parameters)
    if not poses or not ids:
        return np.zeros(len(ids))
    return np.max([angle_one_at_a_time(robot, q, ids) for q in poses], axis=0)


def contributions_over_poses(robot: SerialRobot, poses: Sequence[Sequence[float]]) -> Contributions:
    """Each parameter's largest contribution over ``poses`` (one-at-a-time and linear), mm.

    The centre shift is the largest over the poses too; an empty ``poses`` gives zeros.
    """
    per_pose = [error_contributions(robot, q) for q in poses]
    ids = tuple(robot.tolerances())
    if not per_pose or not ids:
        return Contributions(ids, np.zeros(len(ids)), 0.0, np.zeros(len(ids)))
    return Contributions(
        parameters=ids,
        values=np.max([c.values for c in per_pose], axis=0),
        centre_shift=max(c.centre_shift for c in per_pose),
        one_at_a_time=np.max([c.one_at_a_time for c in per_pose], axis=0),
    )


def _each_alone_at_its_limits(robot: SerialRobot, parameters: Sequence[str]) -> dict[str, Array]:
    """Deviations of 2·P cases: parameter k alone at its lower (case 2k), then upper (2k+1) limit."""
    count = len(parameters)
    deviations = {}
    for k, pid in enumerate(parameters):
        tol = robot.tolerance(pid)
        values = np.zeros(2 * count)
        values[2 * k], values[2 * k + 1] = tol.lower, tol.upper
        deviations[pid] = values
    return deviations
