"""Batched forward kinematics and Jacobians of serial robots.

A D-H row is a product of elementary motions, each a rotation about or a
translation along one local axis (see :class:`robotol.core.model.SerialRobot` for the
order in each convention). Every parameter (θ, d, a, α, β, q) adds to exactly
one elementary motion, so both the forward kinematics (serial paper Eq. 1)
and the analytic parameter Jacobian follow from the list of motions.

Units: mm and rad. Transforms are ``base2tool`` 4×4 homogeneous matrices.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotol.core.model import SerialRobot
from robotol.core.serial.chain import ChainRobot, chain_joint_motions

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ElementaryMotion:
    """One factor of the kinematic chain.

    ``kind`` is ``"R"`` (rotation) or ``"T"`` (translation) about/along local
    ``axis`` (0 = x, 1 = y, 2 = z). Its value is the sum of the nominal values of
    ``params`` of joint ``joint`` (0-based), the joint variable included when
    ``"q"`` is among them, plus any deviations.
    """

    kind: Literal["R", "T"]
    axis: int
    joint: int
    params: tuple[str, ...]
    #: A fixed value added to the parameters' (a chain joint's axis alignment, rad).
    offset: float = 0.0

    def nominal(self, robot: SerialRobot) -> float:
        """The motion's nominal value: the offset plus its parameters' nominals (rad or mm)."""
        joint = robot.joints[self.joint]
        return float(self.offset + sum(joint.nominal(p) for p in self.params))

    @property
    def param_ids(self) -> tuple[str, ...]:
        """Parameter ids of the motion (``"theta2"``, ``"q2"``)."""
        return tuple(f"{p}{self.joint + 1}" for p in self.params)


def chain_motions(robot: SerialRobot) -> list[ElementaryMotion]:
    """The robot's chain as elementary motions from base to last frame."""
    return list(_chain_motions(robot))


@functools.lru_cache(maxsize=64)
def _chain_motions(robot: SerialRobot) -> tuple[ElementaryMotion, ...]:
    """:func:`chain_motions`, kept per robot (robots are frozen and hashable).

    The box bound and the search ask for them at every pose they evaluate.
    """
    if isinstance(robot, ChainRobot):
        return tuple(ElementaryMotion(*m) for i, joint in enumerate(robot.chain_joints)
                     for m in chain_joint_motions(joint, i))
    motions: list[ElementaryMotion] = []
    for i, joint in enumerate(robot.joints):
        revolute = joint.joint_type == "revolute"
        rz = ElementaryMotion("R", 2, i, ("theta", "q") if revolute else ("theta",))
        tz = ElementaryMotion("T", 2, i, ("d",) if revolute else ("d", "q"))
        tx = ElementaryMotion("T", 0, i, ("a",))
        rx = ElementaryMotion("R", 0, i, ("alpha",))
        ry = ElementaryMotion("R", 1, i, ("beta",))
        if robot.convention == "standard":
            motions += [rz, tz, tx, rx, ry]
        else:
            motions += [rx, ry, tx, rz, tz]
    return tuple(motions)


def elementary_matrices(kind: str, axis: int, values: ArrayLike) -> Array:
    """4×4 matrices of a rotation (rad) or translation (mm) for each value, shape (..., 4, 4)."""
    v = np.asarray(values, dtype=float)
    out = np.zeros(v.shape + (4, 4))
    out[..., 0, 0] = out[..., 1, 1] = out[..., 2, 2] = out[..., 3, 3] = 1.0
    if kind == "T":
        out[..., axis, 3] = v
        return out
    c, s = np.cos(v), np.sin(v)
    j, k = [(1, 2), (2, 0), (0, 1)][axis]
    out[..., j, j] = c
    out[..., k, k] = c
    out[..., j, k] = -s
    out[..., k, j] = s
    return out


def changes_frame(motion: ElementaryMotion, value: Array) -> bool:
    """Whether the motion's matrix at ``value`` is not the identity.

    A motion without the joint variable whose value is exactly 0 everywhere (β = 0, a zero d, a
    or α without a deviation) is skipped: multiplying by an exact identity changes no bit, and it
    is 14 of robot A's 30 motions.
    """
    return "q" in motion.params or bool(np.any(value != 0.0))


def _pose_array(robot: SerialRobot, q: ArrayLike) -> Array:
    q_arr = np.asarray(q, dtype=float)
    if q_arr.ndim == 0 or q_arr.shape[-1] != robot.dof:
        raise ValueError(
            f"q must have shape (..., {robot.dof}) for robot {robot.name!r}, got {q_arr.shape}"
        )
    if not np.all(np.isfinite(q_arr)):
        raise ValueError("q contains NaN or infinite values")
    return q_arr


def motion_values(
    robot: SerialRobot,
    q: Array,
    deviations: Mapping[str, ArrayLike] | None = None,
) -> list[Array]:
    """Value of every elementary motion for a batch of poses, each shape ``q.shape[:-1]``."""
    deviations = deviations or {}
    batch = q.shape[:-1]
    values = []
    motions = _chain_motions(robot)
    for motion in motions:
        value = np.full(batch, motion.nominal(robot))
        if "q" in motion.params:
            value = value + q[..., motion.joint]
        if deviations:
            for pid in motion.param_ids:
                if pid in deviations:
                    value = value + np.asarray(deviations[pid], dtype=float)
        values.append(value)
    unknown = set(deviations) - {pid for m in motions for pid in m.param_ids} if deviations else set()
    if unknown:
        raise ValueError(f"deviations name unknown parameters: {', '.join(sorted(unknown))}")
    return values


def forward(
    robot: SerialRobot,
    q: ArrayLike,
    deviations: Mapping[str, ArrayLike] | None = None,
) -> Array:
    """World←tool transforms for a batch of poses.

    Parameters
    ----------
    robot : SerialRobot
    q : array-like, shape (..., n)
        Joint values (rad for revolute, mm for prismatic joints).
    deviations : mapping param id -> array-like broadcastable to ``q.shape[:-1]``
        Deviations from nominal added to the parameters (Eq. 2 of the serial paper).

    Returns
    -------
    ndarray, shape (..., 4, 4)
        The tool frame; its translation column is the tool point (mm).
    """
    q_arr = _pose_array(robot, q)
    values = motion_values(robot, q_arr, deviations)
    batch = np.broadcast_shapes(q_arr.shape[:-1], *(v.shape for v in values))
    transform = np.broadcast_to(_base(robot), batch + (4, 4)).copy()
    for motion, value in zip(_chain_motions(robot), values, strict=True):
        if changes_frame(motion, value):
            transform = transform @ elementary_matrices(motion.kind, motion.axis, value)
    return transform @ _tool_frame(robot)


def tool_position(
    robot: SerialRobot,
    q: ArrayLike,
    deviations: Mapping[str, ArrayLike] | None = None,
) -> Array:
    """Tool point for a batch of poses, shape (..., 3), mm."""
    return forward(robot, q, deviations)[..., :3, 3]


def _base(robot: SerialRobot) -> Array:
    return np.eye(4) if robot.base is None else np.array(robot.base, dtype=float)


def _tool_frame(robot: SerialRobot) -> Array:
    frame = np.eye(4) if robot.flange is None else np.array(robot.flange, dtype=float)
    point = np.eye(4)
    point[:3, 3] = robot.tool
    return frame @ point


def frames_along_chain(robot: SerialRobot, q: Array) -> list[Array]:
    """The frame just before each elementary motion, then the last frame: M + 1 of (..., 4, 4).

    ``q`` (..., n), nominal parameters; the flange and the tool point are not applied.
    """
    values = motion_values(robot, q)
    transform = np.broadcast_to(_base(robot), q.shape[:-1] + (4, 4)).copy()
    frames = []
    for motion, value in zip(_chain_motions(robot), values, strict=True):
        frames.append(transform)
        if changes_frame(motion, value):
            transform = transform @ elementary_matrices(motion.kind, motion.axis, value)
    frames.append(transform)
    return frames


def _frames_before_motions(robot: SerialRobot, q: Array) -> tuple[list[Array], Array]:
    """Frames just before each elementary motion and the tool point, batched."""
    frames = frames_along_chain(robot, q)
    return frames[:-1], (frames[-1] @ _tool_frame(robot))[..., :3, 3]


def parameter_jacobian(
    robot: SerialRobot, q: ArrayLike, param_ids: list[str] | None = None
) -> Array:
    """∂(tool point)/∂(parameter), analytic.

    Parameters
    ----------
    q : array-like, shape (..., n)
    param_ids : list of str, optional
        Columns, e.g. ``["d1", "a2", "q3"]``; default every parameter of
        :meth:`SerialRobot.parameter_ids`.

    Returns
    -------
    ndarray, shape (..., 3, len(param_ids))
        mm per mm for lengths, mm per rad for angles.
    """
    q_arr = _pose_array(robot, q)
    ids = robot.parameter_ids() if param_ids is None else list(param_ids)
    frames, tool = _frames_before_motions(robot, q_arr)
    column_of_motion: dict[str, int] = {}
    for k, motion in enumerate(chain_motions(robot)):
        for pid in motion.param_ids:
            column_of_motion[pid] = k
    jac = np.empty(q_arr.shape[:-1] + (3, len(ids)))
    for c, pid in enumerate(ids):
        if pid not in column_of_motion:
            robot.nominal(pid)  # raises a clear error for a bad id
        k = column_of_motion[pid]
        motion = chain_motions(robot)[k]
        frame = frames[k]
        axis = frame[..., :3, motion.axis]
        if motion.kind == "T":
            jac[..., :, c] = axis
        else:
            jac[..., :, c] = np.cross(axis, tool - frame[..., :3, 3])
    return jac


def orientation_jacobian(
    robot: SerialRobot, q: ArrayLike, param_ids: list[str] | None = None
) -> Array:
    """∂(tool-frame rotation)/∂(parameter) as angular velocity in the world frame, analytic.

    Column ``k`` is the world axis of the rotational motion parameter ``k`` adds to
    (zero for a translation): to first order ``R(δ)·R_nomᵀ = exp([J_ω δ]×)``, so the
    rotation error's angle is ``‖J_ω δ‖`` (the tool-frame components are ``R_nomᵀ J_ω``).

    Returns
    -------
    ndarray, shape (..., 3, len(param_ids))
        rad per rad for angles, 0 for lengths.
    """
    q_arr = _pose_array(robot, q)
    ids = robot.parameter_ids() if param_ids is None else list(param_ids)
    frames, _ = _frames_before_motions(robot, q_arr)
    motions = chain_motions(robot)
    motion_of = {pid: k for k, motion in enumerate(motions) for pid in motion.param_ids}
    jac = np.zeros(q_arr.shape[:-1] + (3, len(ids)))
    for c, pid in enumerate(ids):
        if pid not in motion_of:
            robot.nominal(pid)  # raises a clear error for a bad id
        motion = motions[motion_of[pid]]
        if motion.kind == "R":
            jac[..., :, c] = frames[motion_of[pid]][..., :3, motion.axis]
    return jac


def geometric_jacobian(robot: SerialRobot, q: ArrayLike) -> Array:
    """Geometric Jacobian of the tool point: rows (v; ω), columns joints, shape (..., 6, n)."""
    q_arr = _pose_array(robot, q)
    frames, tool = _frames_before_motions(robot, q_arr)
    jac = np.zeros(q_arr.shape[:-1] + (6, robot.dof))
    for k, motion in enumerate(chain_motions(robot)):
        if "q" not in motion.params:
            continue
        frame = frames[k]
        axis = frame[..., :3, motion.axis]
        i = motion.joint
        if motion.kind == "T":
            jac[..., :3, i] = axis
        else:
            jac[..., :3, i] = np.cross(axis, tool - frame[..., :3, 3])
            jac[..., 3:, i] = axis
    return jac
