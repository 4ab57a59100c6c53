"""Chain robots: a serial robot given joint by joint as elementary transforms (URDF's way).

A :class:`ChainJoint` is a fixed origin — translations ``tx``, ``ty``, ``tz`` (mm) and
rotations ``roll``, ``pitch``, ``yaw`` (rad) — and the joint's motion ``q`` about
(revolute) or along (prismatic) a unit ``axis`` of the joint frame. URDF writes the
origin as ``Tx·Ty·Tz·Rz(yaw)·Ry(pitch)·Rx(roll)`` (fixed-axis roll-pitch-yaw) followed by
the motion; that is the default :data:`URDF_ORDER`. Every one of the numbers can
carry a tolerance, keyed ``tx``, ``ty``, ``tz``, ``roll``, ``pitch``, ``yaw`` and ``q``
(parameter ids ``tx3``, ``roll3``, ``q3``…; ``tx`` rather than ``x`` keeps a bare
``z1`` out of the id grammar, where it was always refused).

The order of the seven factors is a property of the joint, so a D-H row, whose
factors come in another order, converts exactly (:func:`dh_to_chain`): θ→yaw,
d→z, a→x, α→roll, β→pitch, each tolerance carried over unchanged.

:class:`ChainRobot` is a :class:`~robotol.core.model.SerialRobot` whose rows are
chain joints, so everything that takes a serial robot (the exact check, Monte
Carlo, the linear bounds, allocation) takes it; :func:`chain_joint_motions` gives the
elementary motions the kinematics and the meet-in-the-middle check work on. A joint
axis off the coordinate axes is turned onto z by a fixed rotation before the motion
and back after it, so every motion stays elementary. Units: mm and rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Literal

from robotol.core import limits
from robotol.core.model import (
    CHAIN_ANGULAR_PARAMETERS,
    CHAIN_GEOMETRY_PARAMETERS,
    DHJoint,
    SerialRobot,
    Tolerance,
    _check_bounded,
    _check_finite,
    _shown,
)

#: URDF's order of a joint's factors: the origin Tx·Ty·Tz·Rz(yaw)·Ry(pitch)·Rx(roll), then the motion.
URDF_ORDER = ("tx", "ty", "tz", "yaw", "pitch", "roll", "q")
#: Origin numbers at most this large (mm or rad) count as zero for default tolerances.
NEGLIGIBLE = 1e-9
#: Every name a chain joint's tolerances may use.
CHAIN_PARAMETERS = (*CHAIN_GEOMETRY_PARAMETERS, "q")

#: The elementary motion of each origin number: (kind, local axis 0/1/2 = x/y/z).
_STEP: dict[str, tuple[Literal["R", "T"], int]] = {
    "tx": ("T", 0), "ty": ("T", 1), "tz": ("T", 2),
    "roll": ("R", 0), "pitch": ("R", 1), "yaw": ("R", 2),
}

#: D-H parameter -> chain parameter of the same elementary motion.
_DH_TO_CHAIN = {"theta": "yaw", "d": "tz", "a": "tx", "alpha": "roll", "beta": "pitch", "q": "q"}
#: Factor order of a D-H row in chain names: (convention, joint type) -> order.
_DH_ORDER = {
    ("standard", "revolute"): ("yaw", "q", "tz", "tx", "ty", "roll", "pitch"),
    ("standard", "prismatic"): ("yaw", "tz", "q", "tx", "ty", "roll", "pitch"),
    ("modified", "revolute"): ("roll", "pitch", "tx", "ty", "yaw", "q", "tz"),
    ("modified", "prismatic"): ("roll", "pitch", "tx", "ty", "yaw", "tz", "q"),
}

#: One elementary motion as plain values: (kind, axis, joint index, parameter names, offset).
MotionSpec = tuple[Literal["R", "T"], int, int, tuple[str, ...], float]


@dataclass(frozen=True, eq=False)
class ChainJoint(DHJoint):
    """One joint of a chain robot: a fixed origin, then the motion about or along ``axis``.

    Parameters
    ----------
    tx, ty, tz : float
        Origin translation, mm.
    roll, pitch, yaw : float
        Origin rotation, rad (URDF: ``Rz(yaw)·Ry(pitch)·Rx(roll)``).
    axis : (float, float, float)
        Joint axis in the joint frame; stored normalised to unit length.
    order : tuple of str
        The seven factors in chain order, each of ``x y z roll pitch yaw q`` once
        (default :data:`URDF_ORDER`).
    name : str
        The joint's name (a URDF joint's ``name``), shown beside its number; printable
        text of at most :data:`~robotol.core.limits.MAX_JOINT_NAME` characters, surrounding
        spaces dropped, empty for none. Not part of parameter ids.
    joint_type, qlim, tolerances
        As for :class:`~robotol.core.model.DHJoint`; tolerance names from
        :data:`CHAIN_PARAMETERS`. The D-H fields (theta, d, a, alpha, beta) stay 0.
    """

    tx: float = 0.0
    ty: float = 0.0
    tz: float = 0.0
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    order: tuple[str, ...] = URDF_ORDER
    name: str = ""

    def __post_init__(self) -> None:
        where = f"joint {self.number}" if self.number else "joint"
        object.__setattr__(self, "name", checked_joint_name(self.name, where))
        for name in CHAIN_GEOMETRY_PARAMETERS:
            angular = name in CHAIN_ANGULAR_PARAMETERS
            object.__setattr__(self, name, _check_bounded(
                getattr(self, name), f"{where} {name}",
                limits.MAX_ANGLE_RAD if angular else limits.MAX_LENGTH_MM, "rad" if angular else "mm"))
        for name in ("theta", "d", "a", "alpha", "beta"):
            if getattr(self, name) != 0.0:
                raise ValueError(f"{where}: a chain joint has no D-H {name}; use x y z roll pitch yaw")
        object.__setattr__(self, "axis", _unit_axis(self.axis, where))
        if isinstance(self.order, (str, bytes)) or not isinstance(self.order, (tuple, list)) \
                or sorted(map(str, self.order)) != sorted(CHAIN_PARAMETERS):
            raise ValueError(f"{where}: order must name each of {', '.join(CHAIN_PARAMETERS)} "
                             f"once, got {_shown(self.order)}")
        object.__setattr__(self, "order", tuple(self.order))
        super().__post_init__()

    def _key(self) -> tuple[object, ...]:
        return (*super()._key(), "chain", self.tx, self.ty, self.tz, self.roll, self.pitch, self.yaw,
                self.axis, self.order, self.name)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names the joint's tolerances may use, in chain order."""
        return self.order

    @property
    def geometry_names(self) -> tuple[str, ...]:
        """The origin numbers in chain order (everything but ``q``)."""
        return tuple(name for name in self.order if name != "q")

    @property
    def length_names(self) -> tuple[str, ...]:
        """The origin translations ``tx``, ``ty``, ``tz`` (mm)."""
        return ("tx", "ty", "tz")


@dataclass(frozen=True, eq=False)
class ChainRobot(SerialRobot):
    """A serial robot whose rows are :class:`ChainJoint` (``convention`` is not used).

    ``tool``, ``base`` and ``flange`` mean what they mean for a D-H robot.
    """

    def __post_init__(self) -> None:
        super().__post_init__()
        for number, joint in enumerate(self.joints, start=1):
            if not isinstance(joint, ChainJoint):
                raise ValueError(f"robot {self.name!r}: joint {number} is not a ChainJoint")

    @property
    def chain_joints(self) -> tuple[ChainJoint, ...]:
        """The joints, typed as the chain joints they are."""
        return tuple(j for j in self.joints if isinstance(j, ChainJoint))

    def parallel_axis_warnings(self) -> list[str]:
        """None: a chain's origins have no common-normal singularity (D-H's parallel axes)."""
        return []


# ---- Public API


def checked_joint_name(value: object, where: str = "joint") -> str:
    """``value`` as a joint name, surrounding spaces dropped.

    A name is printable text of at most :data:`limits.MAX_JOINT_NAME` characters; anything
    else raises ``ValueError`` naming ``where`` ("joint 3").
    """
    if not isinstance(value, str):
        raise ValueError(f"{where}: name must be text, got {_shown(value)}")
    if len(value) > limits.MAX_JOINT_NAME:
        raise ValueError(f"{where}: name has {len(value):,} characters, at most "
                         f"{limits.MAX_JOINT_NAME} (got {_shown(value)})")
    if not value.isprintable():
        raise ValueError(f"{where}: name {_shown(value)} contains a control or other "
                         "non-printable character; names are printable text")
    return value.strip()


def joint_label(joint: DHJoint, number: int) -> str:
    """``"3"``, or ``"3 elbow_joint"`` for a named chain joint (table row headers)."""
    name = getattr(joint, "name", "")
    return f"{number} {name}" if name else str(number)


def chain_joint_motions(joint: ChainJoint, index: int) -> list[MotionSpec]:
    """Elementary motions of chain joint ``index`` (0-based), in chain order.

    The joint motion about or along a coordinate axis is one motion; about any other
    unit axis ``a = Rz(φ)·Ry(θ)·e_z`` it is ``Rz(φ)·Ry(θ)·[Rz|Tz](q)·Ry(-θ)·Rz(-φ)``
    with the four fixed rotations carried as offsets (rad).
    """
    motions: list[MotionSpec] = []
    for name in joint.order:
        if name != "q":
            kind, axis = _STEP[name]
            motions.append((kind, axis, index, (name,), 0.0))
            continue
        kind = "R" if joint.joint_type == "revolute" else "T"
        for k in range(3):
            if joint.axis == tuple(1.0 if j == k else 0.0 for j in range(3)):
                motions.append((kind, k, index, ("q",), 0.0))
                break
        else:
            ax, ay, az = joint.axis
            tilt = math.acos(max(-1.0, min(1.0, az)))
            turn = math.atan2(ay, ax)
            motions += [("R", 2, index, (), turn), ("R", 1, index, (), tilt),
                        (kind, 2, index, ("q",), 0.0),
                        ("R", 1, index, (), -tilt), ("R", 2, index, (), -turn)]
    return motions


def dh_to_chain(robot: SerialRobot) -> ChainRobot:
    """The D-H robot as a chain robot with the same kinematics and tolerances, exactly.

    Each D-H row becomes one chain joint whose factors keep the row's order
    (θ→yaw, d→tz, a→tx, α→roll, β→pitch, q→q, a zero ``ty`` beside ``tx``); base,
    flange, tool, joint ranges and every tolerance carry over unchanged.
    """
    if isinstance(robot, ChainRobot):
        return robot
    joints = []
    for joint in robot.joints:
        tolerances: dict[str, Tolerance] = {
            _DH_TO_CHAIN[name]: tol for name, tol in joint.tolerances.items()}
        joints.append(ChainJoint(
            tx=joint.a, tz=joint.d, roll=joint.alpha, pitch=joint.beta, yaw=joint.theta,
            joint_type=joint.joint_type, qlim=joint.qlim, tolerances=tolerances,
            order=_DH_ORDER[(robot.convention, joint.joint_type)], number=joint.number,
        ))
    return ChainRobot(name=robot.name, joints=tuple(joints), tool=robot.tool, base=robot.base,
                      flange=robot.flange)


def with_default_tolerances(
    robot: ChainRobot, *, length: float = 0.0, angle: float = 0.0, joint: float = 0.0
) -> ChainRobot:
    """A copy with ± defaults on every non-zero origin number and on every joint's ``q``.

    ``length`` (mm) on non-zero ``tx``/``ty``/``tz``, ``angle`` (rad) on non-zero
    ``roll``/``pitch``/``yaw``, ``joint`` (rad) on every revolute ``q`` and ``length`` on
    every prismatic ``q``; a default of 0 sets none. Zero origin numbers (at most
    :data:`NEGLIGIBLE`, e.g. the rounding left by folding fixed joints) stay exact:
    tolerancing them all would multiply the exact check's combinations for features that
    are not there.
    """
    joints = []
    for j in robot.joints:
        tolerances = dict(j.tolerances)
        for name in j.geometry_names:
            half = length if name in j.length_names else angle
            if half and abs(j.nominal(name)) > NEGLIGIBLE:
                tolerances[name] = Tolerance.symmetric(half)
        half = joint if j.joint_type == "revolute" else length
        if half:
            tolerances["q"] = Tolerance.symmetric(half)
        joints.append(replace(j, tolerances=tolerances))
    return replace(robot, joints=tuple(joints))


# ---- Private API


def _unit_axis(value: object, where: str) -> tuple[float, float, float]:
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list)) or len(value) != 3:
        raise ValueError(f"{where}: axis must be 3 numbers (x, y, z), got {_shown(value)}")
    numbers = [_check_finite(v, f"{where} axis") for v in value]
    norm = math.sqrt(sum(v * v for v in numbers))
    if not norm > 1e-12 or not math.isfinite(norm):
        raise ValueError(f"{where}: axis must not be zero, got {_shown(value)}")
    if abs(norm - 1.0) < 1e-15:
        return (numbers[0], numbers[1], numbers[2])
    return (numbers[0] / norm, numbers[1] / norm, numbers[2] / norm)


__all__ = ["CHAIN_PARAMETERS", "NEGLIGIBLE", "URDF_ORDER", "ChainJoint", "ChainRobot", "MotionSpec",
           "chain_joint_motions", "checked_joint_name", "dh_to_chain", "joint_label",
           "with_default_tolerances"]

