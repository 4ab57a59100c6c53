"""Domain model: tolerances, D-H joints, serial robots, studies and projects.

Every object here is an immutable, validated value. Units: millimetres for
lengths, radians for angles. A tolerance is stored as a pair of *deviations*
from nominal, ``(lower, upper)``; the papers' "δd1 = 0.3" (a width) is
``Tolerance(-0.15, 0.15)``.

Parameter ids are stable strings ``<name><joint number>`` with the joint
numbered from 1: ``theta3``, ``d1``, ``a2``, ``alpha4``, ``beta2`` (Hayati) and
``q3`` for the joint variable. A chain robot (:mod:`robotol.core.serial.chain`) names its
origin numbers ``tx3``, ``ty3``, ``tz3``, ``roll3``, ``pitch3``, ``yaw3`` instead.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Literal, SupportsFloat

from robotol.core import limits
from robotol.core.distributions import StatisticalSettings

if TYPE_CHECKING:
    from robotol.core.delta import DeltaRobot

JointType = Literal["revolute", "prismatic"]
Convention = Literal["standard", "modified"]

#: D-H parameter names a joint carries (``beta`` is Hayati's rotation about y).
GEOMETRY_PARAMETERS = ("theta", "d", "a", "alpha", "beta")
#: Every name that can carry a tolerance: the geometry plus the joint variable ``q``.
PARAMETERS = (*GEOMETRY_PARAMETERS, "q")
#: Names measured in radians (the others are lengths in mm), for a revolute joint.
ANGULAR_PARAMETERS = frozenset({"theta", "alpha", "beta"})
LINK_PARAMETERS = frozenset({"d", "a"})
#: The origin numbers of a chain joint (:class:`robotol.core.serial.chain.ChainJoint`), mm and rad.
CHAIN_GEOMETRY_PARAMETERS = ("tx", "ty", "tz", "roll", "pitch", "yaw")
CHAIN_ANGULAR_PARAMETERS = frozenset({"roll", "pitch", "yaw"})

#: Characters a spreadsheet cell cannot hold (XML 1.0 forbids them), also refused in names.
_CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff]")  # and lone surrogates

_PARAM_ID = re.compile(r"^(theta|d|a|alpha|beta|q|tx|ty|tz|roll|pitch|yaw)([1-9][0-9]*)$")

#: Consecutive axes closer to parallel than this (rad) get a Hayati-β warning.
NEARLY_PARALLEL = math.radians(1.0)


def parse_parameter_id(param_id: str) -> tuple[str, int]:
    """Split ``"alpha4"`` into ``("alpha", 3)``: the name and the 0-based joint index."""
    match = _PARAM_ID.match(param_id)
    if match is None:
        raise ValueError(
            f"unknown parameter id {param_id!r}: expected one of "
            f"{', '.join(PARAMETERS)} followed by a joint number, e.g. 'd1' or 'q3'"
        )
    return match.group(1), int(match.group(2)) - 1


def is_angular(robot: SerialRobot, param_id: str) -> bool:
    """True if the parameter is an angle in radians (``q`` of a revolute joint included)."""
    name, index = parse_parameter_id(param_id)
    if name == "q":
        return robot.joints[index].joint_type == "revolute"
    return name in ANGULAR_PARAMETERS or name in CHAIN_ANGULAR_PARAMETERS


def _check_finite(value: object, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, SupportsFloat)):
        raise ValueError(f"{what} must be a number, got {_shown(value)}")
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{what} must be a finite number, got {_shown(value)}") from None
    if not math.isfinite(number):
        raise ValueError(f"{what} must be finite, got {number}")
    return number


def _check_bounded(value: object, what: str, bound: float, unit: str) -> float:
    """A finite number of magnitude at most ``bound`` (:mod:`robotol.core.limits`), else a ValueError."""
    number = _check_finite(value, what)
    if abs(number) > bound:
        raise ValueError(f"{what} {number:g} {unit} is beyond ±{bound:g} {unit}, "
                         "which no robot has (a typing or file error?)")
    return number


def _check_count(value: object, what: str, low: int, high: int) -> int:
    """An integer (or an integral float) in ``[low, high]``, else a ValueError naming ``what``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{what} must be a whole number, got {_shown(value)}")
    if isinstance(value, float) and not (math.isfinite(value) and value.is_integer()):
        raise ValueError(f"{what} must be a whole number, got {value}")
    if not low <= value <= high:
        raise ValueError(f"{what} must be between {low:,} and {high:,}, got {_shown(value)}")
    return int(value)


def _check_pair(value: object, what: str) -> tuple[object, object]:
    """Two items (a list or tuple of length 2), else a ValueError naming ``what``."""
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable):
        raise ValueError(f"{what} must be a pair (lower, upper), got {_shown(value)}")
    items = tuple(value)
    if len(items) != 2:
        raise ValueError(f"{what} must be a pair (lower, upper), got {len(items)} values")
    return items[0], items[1]


def _shown(value: object) -> str:
    """``repr`` cut short, so a message never carries a megabyte of input."""
    text = repr(value) if not isinstance(value, int) or abs(value) < 10**30 else "a huge integer"
    return text if len(text) <= 60 else text[:57] + "..."


@dataclass(frozen=True)
class Tolerance:
    """A tolerance as deviations from nominal: ``nominal + lower … nominal + upper``.

    Parameters
    ----------
    lower, upper : float
        Deviations in the parameter's unit (mm or rad), ``lower <= upper``.
    """

    lower: float = 0.0
    upper: float = 0.0

    def __post_init__(self) -> None:
        lower = _check_finite(self.lower, "tolerance lower deviation")
        upper = _check_finite(self.upper, "tolerance upper deviation")
        if lower > upper:
            raise ValueError(f"tolerance lower deviation {lower} exceeds upper deviation {upper}")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)

    @classmethod
    def symmetric(cls, half_width: float) -> Tolerance:
        """``±half_width``."""
        half = abs(_check_finite(half_width, "tolerance half-width"))
        return cls(-half, half)

    @property
    def width(self) -> float:
        """``upper - lower``."""
        return self.upper - self.lower

    @property
    def half_width(self) -> float:
        """Half the width, mm or rad."""
        return 0.5 * self.width

    @property
    def center(self) -> float:
        """Mid-point deviation (0 for a symmetric tolerance)."""
        return 0.5 * (self.upper + self.lower)

    @property
    def is_zero(self) -> bool:
        """True if both deviations are 0."""
        return self.width == 0.0

    def scaled(self, factor: float) -> Tolerance:
        """Both deviations times ``factor >= 0`` (keeps the split between the two sides)."""
        if factor < 0:
            raise ValueError(f"tolerance scale factor must be >= 0, got {factor}")
        return Tolerance(self.lower * factor, self.upper * factor)

    def levels(self, count: int) -> tuple[float, ...]:
        """``count`` deviations spread evenly from lower to upper (one if the width is 0)."""
        if count < 1:
            raise ValueError(f"levels must be >= 1, got {count}")
        if self.is_zero or count == 1:
            return (self.center,) if count == 1 else (self.lower,)
        step = self.width / (count - 1)
        return tuple(self.lower + step * k for k in range(count - 1)) + (self.upper,)

    def __str__(self) -> str:
        if self.lower == -self.upper:
            return f"±{self.upper:g}"
        return f"{self.lower:+g}/{self.upper:+g}"


def tolerances_to_dict(tolerances: Mapping[str, Tolerance]) -> dict[str, list[float]]:
    """``{id: [lower, upper]}``, the plain-JSON form used by project files and CLI documents."""
    return {key: [tol.lower, tol.upper] for key, tol in tolerances.items()}


def _freeze_tolerances(
    tolerances: Mapping[str, Tolerance | tuple[float, float]], where: str,
    names: tuple[str, ...] = PARAMETERS,
) -> Mapping[str, Tolerance]:
    if not isinstance(tolerances, Mapping):
        raise ValueError(f"{where}: tolerances must map parameter names to (lower, upper), "
                         f"got {_shown(tolerances)}")
    frozen: dict[str, Tolerance] = {}
    for name, tol in tolerances.items():
        if name not in names:
            raise ValueError(f"{where}: unknown parameter {_shown(name)} (expected one of {names})")
        if not isinstance(tol, Tolerance):
            lower, upper = _check_pair(tol, f"{where} {name} tolerance")
            try:  # Tolerance's own first checks (its words), made here to give it two floats
                tol = Tolerance(_check_finite(lower, "tolerance lower deviation"),
                                _check_finite(upper, "tolerance upper deviation"))
            except ValueError as exc:
                raise ValueError(f"{where} {name}: {exc}") from None
        frozen[name] = tol
    return MappingProxyType(frozen)


@dataclass(frozen=True, eq=False)
class DHJoint:
    """One row of a D-H table, with its joint type, range and tolerances.

    The joint variable ``q`` adds to ``theta`` (revolute) or to ``d`` (prismatic).
    ``beta`` is Hayati's small rotation about y, for nearly parallel axes.

    Parameters
    ----------
    theta, alpha, beta : float
        Angles in rad (``theta`` is the fixed offset of a revolute joint).
    d, a : float
        Lengths in mm.
    joint_type : {"revolute", "prismatic"}
    qlim : (float, float) or None
        Joint range (rad or mm); required for a prismatic joint.
    tolerances : mapping of parameter name to Tolerance or (lower, upper)
        Names from :data:`PARAMETERS` (``"d"``, ``"q"``…), not ids.
    """

    theta: float = 0.0
    d: float = 0.0
    a: float = 0.0
    alpha: float = 0.0
    beta: float = 0.0
    joint_type: JointType = "revolute"
    qlim: tuple[float, float] | None = None
    tolerances: Mapping[str, Tolerance] = field(default_factory=dict)
    #: Used only to name the joint in error messages ("joint 3").
    number: int = 0

    def __post_init__(self) -> None:
        where = f"joint {self.number}" if self.number else "joint"
        for name in GEOMETRY_PARAMETERS:
            angular = name in ANGULAR_PARAMETERS
            object.__setattr__(self, name, _check_bounded(
                getattr(self, name), f"{where} {name}",
                limits.MAX_ANGLE_RAD if angular else limits.MAX_LENGTH_MM, "rad" if angular else "mm"))
        if not isinstance(self.joint_type, str) or self.joint_type not in ("revolute", "prismatic"):
            raise ValueError(
                f"{where}: joint type must be 'revolute' or 'prismatic', got {self.joint_type!r}"
            )
        if self.qlim is not None:
            lo, hi = _check_pair(self.qlim, f"{where} joint range (qlim)")
            bound, unit = joint_value_bound(self.joint_type)
            lo = _check_bounded(lo, f"{where} joint range lower limit", bound, unit)
            hi = _check_bounded(hi, f"{where} joint range upper limit", bound, unit)
            if lo > hi:
                raise ValueError(f"{where}: joint range lower limit {lo} exceeds upper limit {hi}")
            object.__setattr__(self, "qlim", (lo, hi))
        elif self.joint_type == "prismatic":
            raise ValueError(f"{where}: a prismatic joint needs a joint range (qlim)")
        object.__setattr__(self, "tolerances",
                           _freeze_tolerances(self.tolerances, where, self.parameter_names))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, DHJoint):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def _key(self) -> tuple[object, ...]:
        return (
            self.theta, self.d, self.a, self.alpha, self.beta, self.joint_type, self.qlim,
            tuple(sorted(self.tolerances.items(), key=lambda item: item[0])),
        )

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names this joint's tolerances may use (:data:`PARAMETERS`)."""
        return PARAMETERS

    @property
    def geometry_names(self) -> tuple[str, ...]:
        """The fixed geometry numbers of the joint (everything but ``q``)."""
        return GEOMETRY_PARAMETERS

    @property
    def length_names(self) -> tuple[str, ...]:
        """The geometry numbers that are lengths (mm)."""
        return ("d", "a")

    @property
    def length(self) -> float:
        """Sum of the absolute nominal lengths of the joint, mm (``|d| + |a|``)."""
        return sum(abs(self.nominal(name)) for name in self.length_names)

    def tolerance(self, name: str) -> Tolerance:
        """The tolerance on ``name`` (zero if none is set)."""
        return self.tolerances.get(name, Tolerance())

    def nominal(self, name: str) -> float:
        """Nominal value of a geometry parameter (``q`` has no nominal: it is the pose)."""
        if name == "q":
            return 0.0
        return float(getattr(self, name))

    @property
    def qrange(self) -> tuple[float, float]:
        """Joint range, defaulting to ±π for a revolute joint without one."""
        return self.qlim if self.qlim is not None else (-math.pi, math.pi)


@dataclass(frozen=True, eq=False)
class SerialRobot:
    """A serial robot: a D-H table in a convention, with a tool point.

    Parameters
    ----------
    name : str
    joints : sequence of DHJoint
        Rows of the table from base to tool; at least one.
    convention : {"standard", "modified"}
        ``standard``: each row is Rz(θ+q)·Tz(d)·Tx(a)·Rx(α)·Ry(β) (Denavit–Hartenberg).
        ``modified``: each row is Rx(α)·Ry(β)·Tx(a)·Rz(θ+q)·Tz(d) (Craig).
    tool : (x, y, z)
        Tool point in the last frame, mm.
    base : 4×4 nested tuple or None
        Fixed transform world←frame 0 (identity if None); conversions between
        conventions may need one.
    flange : 4×4 nested tuple or None
        Fixed transform last frame←tool frame applied before the tool point
        (identity if None).
    """

    name: str
    joints: tuple[DHJoint, ...]
    convention: Convention = "standard"
    tool: tuple[float, float, float] = (0.0, 0.0, 0.0)
    base: tuple[tuple[float, ...], ...] | None = None
    flange: tuple[tuple[float, ...], ...] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or len(self.name) > limits.MAX_TEXT:
            raise ValueError(f"robot name must be text, got {_shown(self.name)}")
        if _CONTROL.search(self.name):
            raise ValueError(f"robot name {self.name!r} contains a control character; "
                             "names are printable text (spreadsheets cannot store the others)")
        joints = tuple(self.joints)
        if not joints:
            raise ValueError(f"robot {self.name!r}: the D-H table is empty")
        if len(joints) > limits.MAX_JOINTS:
            raise ValueError(f"robot {self.name!r}: {len(joints):,} joints, at most "
                             f"{limits.MAX_JOINTS} are supported")
        numbered = []
        for number, joint in enumerate(joints, start=1):
            if not isinstance(joint, DHJoint):
                raise ValueError(f"robot {self.name!r}: row {number} is not a DHJoint")
            if joint.number != number:
                joint = replace(joint, number=number)
            numbered.append(joint)
        object.__setattr__(self, "joints", tuple(numbered))
        if not isinstance(self.convention, str) or self.convention not in ("standard", "modified"):
            raise ValueError(
                f"robot {self.name!r}: convention must be 'standard' or 'modified', "
                f"got {self.convention!r}"
            )
        if isinstance(self.tool, (str, Mapping)) or not isinstance(self.tool, Iterable) \
                or len(tuple(self.tool)) != 3:
            raise ValueError(f"robot {self.name!r}: tool point must have 3 coordinates (x, y, z)")
        object.__setattr__(
            self, "tool",
            tuple(_check_bounded(v, f"robot {self.name!r} tool {axis}", limits.MAX_LENGTH_MM, "mm")
                  for v, axis in zip(self.tool, "xyz", strict=True)),
        )
        for attr in ("base", "flange"):
            value = getattr(self, attr)
            if value is not None:
                object.__setattr__(self, attr, _check_transform(value, f"robot {self.name!r} {attr}"))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SerialRobot):
            return NotImplemented
        return (self.name, self.joints, self.convention, self.tool, self.base, self.flange) == (
            other.name, other.joints, other.convention, other.tool, other.base, other.flange)

    def __hash__(self) -> int:
        return hash((self.name, self.joints, self.convention, self.tool))

    # ---- Public API

    @property
    def dof(self) -> int:
        """Number of joints."""
        return len(self.joints)

    def parameter_ids(self) -> list[str]:
        """Every parameter id of the robot, joint by joint (``theta1, d1, a1, alpha1, beta1, q1…``)."""
        return [f"{name}{i}" for i, joint in enumerate(self.joints, start=1)
                for name in joint.parameter_names]

    def tolerance(self, param_id: str) -> Tolerance:
        """The tolerance of parameter ``param_id`` (``"d1"``, ``"q3"``)."""
        name, index = self._locate(param_id)
        return self.joints[index].tolerance(name)

    def nominal(self, param_id: str) -> float:
        """Nominal value of a parameter (0 for ``q``, which is set by the pose)."""
        name, index = self._locate(param_id)
        return self.joints[index].nominal(name)

    def tolerances(self) -> dict[str, Tolerance]:
        """Every non-zero tolerance by parameter id, in joint order."""
        return {
            f"{name}{i}": joint.tolerances[name]
            for i, joint in enumerate(self.joints, start=1)
            for name in joint.parameter_names
            if name in joint.tolerances and not joint.tolerances[name].is_zero
        }

    def with_tolerances(
        self, tolerances: Mapping[str, Tolerance | tuple[float, float]], *, clear: bool = False
    ) -> SerialRobot:
        """A copy with the given tolerances set (``clear=True`` drops all others first)."""
        per_joint: list[dict[str, Tolerance]] = [
            {} if clear else dict(joint.tolerances) for joint in self.joints
        ]
        for param_id, tol in tolerances.items():
            name, index = self._locate(param_id)
            if not isinstance(tol, Tolerance):
                try:
                    tol = Tolerance(*tol)
                except (TypeError, ValueError) as exc:
                    raise ValueError(f"{param_id}: {exc}") from None
            per_joint[index][name] = tol
        joints = tuple(replace(j, tolerances=t) for j, t in zip(self.joints, per_joint, strict=True))
        return replace(self, joints=joints)

    def with_nominal(self, values: Mapping[str, float]) -> SerialRobot:
        """A copy with new nominal geometry values by parameter id."""
        joints = list(self.joints)
        for param_id, value in values.items():
            name, index = self._locate(param_id)
            if name == "q":
                raise ValueError(f"{param_id}: the joint variable has no nominal value")
            nominal: dict[str, Any] = {name: value}  # one of the float fields theta, d, a, alpha, beta
            joints[index] = replace(joints[index], **nominal)
        return replace(self, joints=tuple(joints))

    def parallel_axis_warnings(self) -> list[str]:
        """Warnings for consecutive joint axes that are nearly (not exactly) parallel.

        With plain D-H a tiny misalignment between nearly parallel axes turns into a
        huge common-normal offset; model it with Hayati's β instead.
        """
        warnings = []
        for i, joint in enumerate(self.joints[1:] if self.convention == "modified" else
                                  self.joints[:-1], start=1):
            twist = math.remainder(joint.alpha, math.pi)
            if 0.0 < abs(twist) < NEARLY_PARALLEL:
                warnings.append(
                    f"joints {i} and {i + 1}: axes are nearly parallel "
                    f"(alpha {math.degrees(joint.alpha):.4g}°); D-H turns a small misalignment "
                    f"into a large offset, consider Hayati's beta{i + (self.convention == 'modified')}"
                )
        return warnings

    # ---- Private API

    def _locate(self, param_id: str) -> tuple[str, int]:
        name, index = parse_parameter_id(param_id)
        if index >= self.dof:
            raise ValueError(
                f"parameter {param_id!r} names joint {index + 1}, "
                f"but robot {self.name!r} has {self.dof} joints"
            )
        if name not in self.joints[index].parameter_names:
            raise ValueError(
                f"parameter {param_id!r}: joint {index + 1} of robot {self.name!r} has no "
                f"{name!r} (its parameters: {', '.join(self.joints[index].parameter_names)})"
            )
        return name, index


def _check_transform(value: Iterable[Iterable[float]], what: str) -> tuple[tuple[float, ...], ...]:
    message = f"{what} must be a 4×4 homogeneous transform (4 rows of 4 numbers)"
    if not isinstance(value, (list, tuple)) or len(value) != 4 \
            or any(not isinstance(row, (list, tuple)) or len(row) != 4 for row in value):
        raise ValueError(message)
    return tuple(tuple(_check_bounded(v, what, limits.MAX_LENGTH_MM, "mm") for v in row) for row in value)


def check_pose(robot: SerialRobot, q: Iterable[float], where: str = "pose") -> tuple[float, ...]:
    """Validate a joint vector for ``robot`` (length, finiteness, prismatic range)."""
    if isinstance(q, (str, bytes, Mapping)) or not isinstance(q, Iterable):
        raise ValueError(f"{where}: must be a list of {robot.dof} joint values, got {_shown(q)}")
    q = tuple(q)
    if len(q) != robot.dof:
        raise ValueError(
            f"{where}: has {len(q)} joint values, robot {robot.name!r} has {robot.dof} joints"
        )
    values = tuple(_check_bounded(v, f"{where} q{i}", *joint_value_bound(joint.joint_type))
                   for i, (v, joint) in enumerate(zip(q, robot.joints, strict=True), start=1))
    return values


def joint_value_bound(joint_type: str) -> tuple[float, str]:
    """The largest magnitude of a joint value or range end of ``joint_type``, and its unit."""
    if joint_type == "prismatic":
        return limits.MAX_LENGTH_MM, "mm"
    return limits.MAX_JOINT_ANGLE_RAD, "rad"


@dataclass(frozen=True, eq=False)
class RobotStudy:
    """A robot with what it must achieve: the permitted sphere and the survey poses.

    Parameters
    ----------
    robot : SerialRobot
    radius : float
        Radius r of the permitted error sphere around the nominal tool point, mm.
    poses : sequence of joint vectors
        Survey poses, each of length ``robot.dof`` (rad / mm).
    max_angle : float or None
        Orientation limit, rad: the largest permitted angle of the tool frame's rotation
        error ``R_nomᵀ·R`` (``arccos((trace - 1) / 2)``), ``0 < max_angle <= π``; None checks
        the position only.
    """

    robot: SerialRobot
    radius: float
    poses: tuple[tuple[float, ...], ...] = ()
    max_angle: float | None = None

    def __post_init__(self) -> None:
        radius = _check_finite(self.radius, f"robot {self.robot.name!r} radius")
        if radius <= 0:
            raise ValueError(f"robot {self.robot.name!r}: radius must be > 0 mm, got {radius}")
        if not limits.MIN_RADIUS_MM <= radius <= limits.MAX_LENGTH_MM:
            raise ValueError(f"robot {self.robot.name!r}: radius {radius:g} mm is outside "
                             f"{limits.MIN_RADIUS_MM:g} to {limits.MAX_LENGTH_MM:g} mm, which no "
                             "requirement has (a typing or file error?)")
        object.__setattr__(self, "radius", radius)
        if self.max_angle is not None:
            limit = _check_finite(self.max_angle, f"robot {self.robot.name!r} orientation limit (max_angle)")
            if not 0 < limit <= math.pi:
                raise ValueError(f"robot {self.robot.name!r}: orientation limit (max_angle) must be "
                                 f"> 0 and <= pi rad, got {limit}")
            object.__setattr__(self, "max_angle", limit)
        if isinstance(self.poses, (str, Mapping)) or not isinstance(self.poses, Iterable):
            raise ValueError(f"robot {self.robot.name!r}: survey poses must be a list of joint vectors")
        poses = tuple(self.poses)
        if len(poses) > limits.MAX_POSES:
            raise ValueError(f"robot {self.robot.name!r}: {len(poses):,} survey poses, at most "
                             f"{limits.MAX_POSES:,} are supported")
        object.__setattr__(self, "poses", poses)
        object.__setattr__(
            self, "poses",
            tuple(check_pose(self.robot, q, f"robot {self.robot.name!r} survey pose {k}")
                  for k, q in enumerate(self.poses, start=1)),
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, RobotStudy):
            return NotImplemented
        return (self.robot, self.radius, self.poses, self.max_angle) == (
            other.robot, other.radius, other.poses, other.max_angle)

    def __hash__(self) -> int:
        return hash((self.robot, self.radius, self.poses, self.max_angle))

    def with_robot(self, robot: SerialRobot) -> RobotStudy:
        """A copy with ``robot`` instead."""
        return replace(self, robot=robot)


#: What a verdict may cover: the survey poses, or the whole workspace.
SCOPES = ("survey", "workspace")


@dataclass(frozen=True)
class CheckSettings:
    """How the exact combination check runs.

    ``levels`` per toleranced parameter (2 = corners, 3 = lower/nominal/upper);
    ``max_combinations`` per pose above which the check refuses and suggests
    corners or Monte Carlo; ``scope`` what a verdict covers: ``"survey"`` (the
    survey poses, the papers' procedure), ``"workspace"`` (the joint ranges / the
    delta's work region) or None (automatic: :func:`robotol.core.workspace.scope.resolve_scope`).
    """

    levels: int = 3
    max_combinations: int = 200_000_000
    scope: str | None = None

    def __post_init__(self) -> None:
        if self.scope not in SCOPES + (None,):
            raise ValueError(f"check scope: expected one of {', '.join(SCOPES)} (or none for "
                             f"automatic), got {self.scope!r}")
        object.__setattr__(self, "levels",
                           _check_count(self.levels, "check levels", 2, limits.MAX_LEVELS))
        object.__setattr__(self, "max_combinations", _check_count(
            self.max_combinations, "max_combinations", 1, limits.MAX_COMBINATION_BUDGET))


@dataclass(frozen=True)
class DisplaySettings:
    """How the project shows its values: angles in ``"deg"`` or ``"rad"`` (lengths always in mm).

    Every table, plot, report and command-line text of the project follows it
    (formatting in :mod:`robotol.core.units`); the values themselves stay in rad.
    """

    angle_unit: str = "deg"

    def __post_init__(self) -> None:
        if self.angle_unit not in ("deg", "rad"):
            raise ValueError(f"display angle unit must be 'deg' or 'rad', got {_shown(self.angle_unit)}")


@dataclass(frozen=True)
class AllocationSettings:
    """Settings of the first allocation and auto-fix (serial paper §III.II).

    Parameters
    ----------
    link_share : float
        Fraction of r given to the link group (Eq. 3); the joint group gets the rest (Eq. 4).
    cost_exponent : float
        k in the reciprocal-power cost c·size^k / t (parallel paper Eq. 20 uses 0.34).
    weights : mapping param id -> float
        Cost weight c per parameter (default 1).
    bounds : mapping param id -> (tightest, loosest) half-widths
    encoder_counts : tuple of int
        Joint tolerances restricted to 2π/N for these counts per revolution (empty: free).
    link_grid : float or None
        Round link half-widths down to this grid (mm).
    iso_grades : bool
        Round link tolerances down to ISO 286 IT grades for their nominal size.
    divisions : int
        m of Eq. 7: equal divisions of each interval used by the auto-fix narrowing.
    """

    link_share: float = 0.5
    cost_exponent: float = 0.34
    weights: Mapping[str, float] = field(default_factory=dict)
    bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    encoder_counts: tuple[int, ...] = ()
    link_grid: float | None = None
    iso_grades: bool = False
    divisions: int = 20

    def __post_init__(self) -> None:
        share = _check_finite(self.link_share, "link_share")
        if not 0.0 < share < 1.0:
            raise ValueError(f"link_share must be between 0 and 1, got {share}")
        object.__setattr__(self, "link_share", share)
        exponent = _check_finite(self.cost_exponent, "cost_exponent")
        if not 0.0 <= exponent <= 10.0:
            raise ValueError(f"cost_exponent must be between 0 and 10, got {exponent}")
        object.__setattr__(self, "cost_exponent", exponent)
        object.__setattr__(self, "divisions",
                           _check_count(self.divisions, "divisions", 3, limits.MAX_DIVISIONS))
        if isinstance(self.encoder_counts, (str, Mapping)) or not isinstance(self.encoder_counts, Iterable):
            raise ValueError(f"encoder_counts must be a list of counts, got {_shown(self.encoder_counts)}")
        object.__setattr__(self, "encoder_counts", tuple(
            _check_count(n, "encoder count", 1, limits.MAX_ENCODER_COUNTS) for n in self.encoder_counts))
        if self.link_grid is not None:
            grid = _check_finite(self.link_grid, "link_grid")
            if grid <= 0:
                raise ValueError(f"link_grid must be > 0 mm, got {grid}")
            object.__setattr__(self, "link_grid", grid)
        if not isinstance(self.iso_grades, bool):
            raise ValueError(f"iso_grades must be true or false, got {_shown(self.iso_grades)}")
        object.__setattr__(self, "weights", MappingProxyType(_check_weights(self.weights)))
        object.__setattr__(self, "bounds", MappingProxyType(_check_bounds(self.bounds)))


def _check_parameter_id(key: object, what: str) -> str:
    if not isinstance(key, str) or _PARAM_ID.match(key) is None:
        raise ValueError(f"{what}: {_shown(key)} is not a parameter id such as 'd1' or 'q3'")
    return key


def _check_weights(weights: object) -> dict[str, float]:
    if not isinstance(weights, Mapping):
        raise ValueError(f"weights must map parameter ids to numbers, got {_shown(weights)}")
    checked = {}
    for key, value in weights.items():
        weight = _check_finite(value, f"weight of {_check_parameter_id(key, 'weights')}")
        if weight <= 0:
            raise ValueError(f"weight of {key} must be > 0, got {weight}")
        checked[key] = weight
    return checked


def _check_bounds(bounds: object) -> dict[str, tuple[float, float]]:
    if not isinstance(bounds, Mapping):
        raise ValueError(f"bounds must map parameter ids to (tightest, loosest), got {_shown(bounds)}")
    checked = {}
    for key, value in bounds.items():
        what = f"bounds of {_check_parameter_id(key, 'bounds')}"
        low, high = _check_pair(value, what)
        low, high = _check_finite(low, what), _check_finite(high, what)
        if not 0.0 <= low <= high:
            raise ValueError(f"{what}: need 0 <= tightest <= loosest half-width, got ({low}, {high})")
        checked[key] = (low, high)
    return checked


@dataclass(frozen=True, eq=False)
class Project:
    """What a ``*.robotol.json`` file holds.

    ``studies[0]`` is the main (or sample) robot; further studies are the members
    of a family that a transfer targets. A delta-robot project has ``delta`` set
    and may have no serial study.
    """

    name: str = "untitled"
    studies: tuple[RobotStudy, ...] = ()
    check: CheckSettings = field(default_factory=CheckSettings)
    allocation: AllocationSettings = field(default_factory=AllocationSettings)
    delta: DeltaRobot | None = None
    notes: str = ""
    display: DisplaySettings = field(default_factory=DisplaySettings)
    #: How the toleranced parameters vary in production, and the yield target (issue 28).
    statistics: StatisticalSettings = field(default_factory=StatisticalSettings)

    def __post_init__(self) -> None:
        for attr in ("name", "notes"):
            value = getattr(self, attr)
            if not isinstance(value, str) or len(value) > limits.MAX_TEXT:
                raise ValueError(f"project {attr} must be text of at most {limits.MAX_TEXT:,} "
                                 f"characters, got {_shown(value)}")
            if _CONTROL.search(value):
                raise ValueError(f"project {attr} contains a control character; "
                                 "spreadsheets cannot store it")
        object.__setattr__(self, "studies", tuple(self.studies))
        if len(self.studies) > limits.MAX_ROBOTS:
            raise ValueError(f"project {self.name!r}: {len(self.studies):,} robots, at most "
                             f"{limits.MAX_ROBOTS} are supported")
        if not all(isinstance(s, RobotStudy) for s in self.studies):
            raise ValueError(f"project {self.name!r}: every robot must be a RobotStudy")
        if not isinstance(self.check, CheckSettings) or not isinstance(self.allocation, AllocationSettings):
            raise ValueError(f"project {self.name!r}: check and allocation must be their settings objects")
        if not isinstance(self.display, DisplaySettings):
            raise ValueError(f"project {self.name!r}: display must be a DisplaySettings")
        if not isinstance(self.statistics, StatisticalSettings):
            raise ValueError(f"project {self.name!r}: statistics must be a StatisticalSettings")
        if not self.studies and self.delta is None:
            raise ValueError(f"project {self.name!r} holds neither a serial robot nor a delta robot")
        names = [s.robot.name for s in self.studies]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"project {self.name!r}: robot names must be unique, "
                             f"repeated: {', '.join(duplicates)}")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Project):
            return NotImplemented
        return (self.name, self.studies, self.check, self.allocation, self.delta, self.notes,
                self.display, self.statistics) == (other.name, other.studies, other.check, other.allocation,
                                                   other.delta, other.notes, other.display, other.statistics)

    __hash__ = None  # type: ignore[assignment]

    @property
    def main(self) -> RobotStudy:
        """The first (sample) robot study."""
        if not self.studies:
            raise ValueError(f"project {self.name!r} has no serial robot")
        return self.studies[0]

    def study(self, name: str) -> RobotStudy:
        """The study of the robot named ``name``; KeyError if there is none."""
        for study in self.studies:
            if study.robot.name == name:
                return study
        raise KeyError(f"project {self.name!r} has no robot named {name!r}")

    def replace_study(self, index: int, study: RobotStudy) -> Project:
        """A copy with study ``index`` replaced by ``study``."""
        studies = list(self.studies)
        studies[index] = study
        return replace(self, studies=tuple(studies))
