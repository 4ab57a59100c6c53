"""Chain (URDF) robots back to D-H tables, with Hayati's β where consecutive axes are parallel.

The forward kinematics of a serial robot is fixed by its joint axes in the zero pose
and the tool frame there: by the product-of-exponentials formula (Brockett 1984) the
pose is ``exp(ξ1·q1)…exp(ξn·qn)·T(0)``, where ``ξi`` is joint i's screw (a line for a
revolute joint, a direction for a prismatic one). Two parameterisations with the same
zero-pose axes (same directions, same sense) and the same ``T(0)`` agree at every pose.
So :func:`chain_to_dh` computes the chain's axis lines at q = 0 and lays D-H frames on
them, one pair of consecutive axes at a time:

* **Skew or intersecting axes** — the common normal construction (Denavit & Hartenberg
  1955): the x axis runs along the unique line meeting both axes at right angles; ``a``
  is its (signed) length, ``d`` the offset along the first axis to its foot, ``α`` the
  twist about it and ``θ`` the angle from the previous x axis. Intersecting axes give
  ``a = 0`` with x along the cross product of the two directions.
* **Parallel or nearly parallel axes** (closer than
  :data:`~robotol.core.model.NEARLY_PARALLEL`) — there the common normal is undefined or
  flies off to a far foot, so a small tilt gives a huge change of ``d``. Following Hayati
  & Mirmirani (1985), ``d`` is fixed at 0 and the second axis's direction is reached by
  a rotation ``α`` about x and a second small rotation ``β`` about y; in the standard
  convention the next frame's origin is where the second axis pierces the first
  frame's x–y plane, in the modified convention it is the foot of the perpendicular
  from the first frame's origin. Nearby axes then give nearby parameters.
* **Coincident axes** are the parallel case with ``a = 0`` and ``θ = 0``.

A joint whose zero differs from D-H's is only a ``θ`` (revolute) or ``d`` (prismatic)
offset, and any rigid base or flange goes into the D-H robot's ``base`` and ``flange``,
so every chain of revolute and prismatic joints is representable; the joint variables,
their ranges and the tool point carry over unchanged. Where x may point either way it
is chosen so that ``|θ| <= π/2`` (``a`` takes the sign), which gives e.g. UR's published
``a2 = -425`` rather than ``θ2 = π``. The axes of the result are checked against the
chain's; a mismatch (only possible with non-finite or absurdly large numbers) raises
:class:`ChainToDHError` naming the joint.

Tolerances do not map one-to-one between the forms (one origin number moves several
D-H numbers), so the input's tolerances are dropped and the D-H robot gets ± defaults
by kind, like URDF import: ``length`` (mm) on every non-zero ``d`` and ``a`` and on
prismatic ``q``, ``angle`` (rad) on every non-zero ``θ``, ``α``, ``β`` and on ``α`` and
``β`` of every Hayati row (the two tilts of a parallel axis), ``joint`` (rad) on every
revolute ``q``. Units: mm and rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from robotol.core.errors import RoboTolError
from robotol.core.model import NEARLY_PARALLEL, Convention, DHJoint, SerialRobot, Tolerance
from robotol.core.serial.chain import NEGLIGIBLE
from robotol.core.serial.kinematics import chain_motions, elementary_matrices

Array = NDArray[np.float64]

#: Angles this close to a multiple of π/2 (rad) are snapped onto it; lengths this small (mm) to 0.
ANGLE_SNAP = 1e-14
LENGTH_SNAP = 1e-11
#: Largest axis mismatch (mm, rad) accepted between the D-H form and the chain, per unit of reach.
MATCH_TOLERANCE = 1e-9


class ChainToDHError(RoboTolError):
    """A chain that cannot be written as a D-H table; the message names the joint."""


@dataclass(frozen=True)
class DHConversion:
    """What :func:`convert_chain_to_dh` produced.

    Attributes
    ----------
    robot : SerialRobot
        The D-H robot (``convention`` as asked), default tolerances set.
    hayati : tuple of int
        Numbers of the rows that use Hayati's β (their pair of axes is parallel or
        nearly so); row i pairs joints i and i+1 (standard) or i-1 and i (modified).
    """

    robot: SerialRobot
    hayati: tuple[int, ...] = ()

    def hayati_text(self) -> str:
        """One line naming the rows with β, or saying none needed it."""
        if not self.hayati:
            return "no joint needed Hayati's beta (no parallel consecutive axes)"
        step = 0 if self.robot.convention == "standard" else -1
        rows = ", ".join(f"beta{r} (joints {r + step} and {r + step + 1})" for r in self.hayati)
        return f"Hayati's beta for parallel axes: {rows}"


# ---- Public API


def chain_to_dh(robot: SerialRobot, convention: Convention = "standard", *, length: float = 0.0,
                angle: float = 0.0, joint: float = 0.0) -> SerialRobot:
    """The D-H robot (with Hayati β where needed) whose tool frame equals ``robot``'s at every pose.

    ``robot`` is a :class:`~robotol.core.serial.chain.ChainRobot` (any serial robot works: a D-H
    robot is re-derived, e.g. into the other convention). ``length`` (mm), ``angle``
    (rad) and ``joint`` (rad) are the default ± half-widths set on the result (see the
    module docstring; the input's own tolerances do not carry over; 0 sets none).

    Raises
    ------
    ChainToDHError
        The axes cannot be matched (non-finite or absurd numbers); names the joint.
    """
    return convert_chain_to_dh(robot, convention, length=length, angle=angle, joint=joint).robot


def convert_chain_to_dh(robot: SerialRobot, convention: Convention = "standard", *,
                        length: float = 0.0, angle: float = 0.0, joint: float = 0.0) -> DHConversion:
    """Like :func:`chain_to_dh`, also saying which rows use Hayati's β (for the CLI and window)."""
    if convention not in ("standard", "modified"):
        raise ChainToDHError(f"robot {robot.name!r}: convention must be 'standard' or 'modified', "
                             f"got {convention!r}")
    for kind, value in (("length", length), ("angle", angle), ("joint", joint)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                or value < 0:
            raise ChainToDHError(f"default {kind} tolerance must be a number >= 0, got {value!r}")
    lines, tool_frame = _zero_pose_axes(robot)
    try:
        rows, hayati, base, flange = (_standard_rows if convention == "standard" else _modified_rows)(
            lines, tool_frame)
        joints = tuple(DHJoint(theta=r[0], d=r[1], a=r[2], alpha=r[3], beta=r[4],
                               joint_type=j.joint_type, qlim=j.qlim, number=k)
                       for k, (r, j) in enumerate(zip(rows, robot.joints, strict=True), start=1))
        dh = SerialRobot(name=robot.name, joints=joints, convention=convention, tool=robot.tool,
                         base=_prefixed(robot.base, base), flange=_as_tuple(flange))
    except (ValueError, FloatingPointError, ArithmeticError) as exc:
        raise ChainToDHError(f"robot {robot.name!r}: no D-H table: {exc}") from None
    _check_axes(robot, dh)
    dh = _with_defaults(dh, hayati, length=length, angle=angle, joint=joint)
    return DHConversion(robot=dh, hayati=tuple(hayati))


# ---- Private API: the axes


def _zero_pose_axes(robot: SerialRobot, world: bool = False) -> tuple[list[tuple[Array, Array]], Array]:
    """Each joint's axis line (point, direction) at q = 0, and the tool frame.

    Both are in the frame after ``robot.base`` (with ``world``: before it); the tool frame
    includes ``robot.flange`` but not the tool point.
    """
    motions = chain_motions(robot)
    transform = np.eye(4) if robot.base is None or not world else np.array(robot.base, dtype=float)
    lines: list[tuple[Array, Array]] = [(np.zeros(3), np.zeros(3))] * robot.dof
    with np.errstate(over="ignore", invalid="ignore"):  # absurd numbers: refused below by name
        for motion in motions:
            if "q" in motion.params:
                lines[motion.joint] = (transform[:3, 3].copy(), transform[:3, motion.axis].copy())
            transform = transform @ elementary_matrices(motion.kind, motion.axis, motion.nominal(robot))
        if robot.flange is not None:
            transform = transform @ np.array(robot.flange, dtype=float)
    for number, (point, direction) in enumerate(lines, start=1):
        if not (np.all(np.isfinite(point)) and np.all(np.isfinite(direction))):
            raise ChainToDHError(f"robot {robot.name!r}: joint {number}: its axis is not finite "
                                 "in the zero pose")
    if not np.all(np.isfinite(transform)):
        raise ChainToDHError(f"robot {robot.name!r}: joint {robot.dof}: the tool frame after it is "
                             "not finite in the zero pose")
    return lines, transform


def _local(frame: Array, line: tuple[Array, Array]) -> tuple[Array, Array]:
    """A line in ``frame``'s coordinates."""
    rotation, origin = frame[:3, :3], frame[:3, 3]
    point, direction = line
    w = rotation.T @ direction
    return rotation.T @ (point - origin), w / np.linalg.norm(w)


def _parallel(w: Array) -> bool:
    """True if direction ``w`` is within :data:`NEARLY_PARALLEL` of ±z."""
    return bool(math.hypot(w[0], w[1]) < math.sin(NEARLY_PARALLEL))


def _first_frame(line: tuple[Array, Array]) -> Array:
    """Frame 0: z along the first axis, origin its point nearest the base origin, x near base x."""
    point, u = line
    u = u / np.linalg.norm(u)
    origin = point - (point @ u) * u
    for candidate in np.eye(3):
        if abs(candidate @ u) < 0.99:
            x = candidate - (candidate @ u) * u
            break
    x = x / np.linalg.norm(x)
    frame = np.eye(4)
    frame[:3, 0], frame[:3, 1], frame[:3, 2], frame[:3, 3] = x, np.cross(u, x), u, origin
    return _snapped_frame(frame)


# ---- Private API: one pair of axes


def _common_normal(p: Array, w: Array) -> tuple[float, float, float, float]:
    """(θ, d, a, α) from the z axis to the non-parallel line ``p + s·w`` (Denavit & Hartenberg).

    The feet of the common normal are ``t·e_z`` and ``p + s·w``; x runs along ``e_z × w``
    with the sign that keeps ``|θ| <= π/2``.
    """
    b = w[2]
    s = (b * p[2] - w @ p) / (1.0 - b * b)
    t = p[2] + s * b
    v = p + s * w - np.array([0.0, 0.0, t])
    normal = np.array([-w[1], w[0], 0.0]) / math.hypot(w[0], w[1])
    theta = math.atan2(normal[1], normal[0])
    if abs(theta) > math.pi / 2:
        normal, theta = -normal, math.atan2(-normal[1], -normal[0])
    alpha = math.atan2(np.cross([0.0, 0.0, 1.0], w) @ normal, w[2])
    return theta, t, float(v @ normal), alpha


def _tilt(w: Array) -> tuple[float, float]:
    """(α, β) with ``Rx(α)·Ry(β)·e_z = w`` (Hayati's two rotations)."""
    return math.atan2(-w[1], w[2]), math.asin(max(-1.0, min(1.0, w[0])))


def _half_turn(theta: float, a: float) -> tuple[float, float]:
    """(θ, a) or (θ ± π, -a), whichever keeps ``|θ| <= π/2``."""
    if abs(theta) > math.pi / 2:
        return theta - math.copysign(math.pi, theta), -a
    return theta, a


def _hayati_standard(p: Array, w: Array) -> tuple[float, float, float, float, float]:
    """(θ, d=0, a, α, β) for ``Rz(θ)·Tx(a)·Rx(α)·Ry(β)`` onto a nearly parallel line (Hayati).

    The next origin is where the line pierces the x–y plane; θ and a are its polar
    coordinates, α and β tilt z onto the line.
    """
    v = p - (p[2] / w[2]) * w
    radius = math.hypot(v[0], v[1])
    theta, a = (0.0, 0.0) if radius < LENGTH_SNAP else _half_turn(math.atan2(v[1], v[0]), radius)
    c, s = math.cos(theta), math.sin(theta)
    alpha, beta = _tilt(np.array([c * w[0] + s * w[1], -s * w[0] + c * w[1], w[2]]))
    return theta, 0.0, a, alpha, beta


def _hayati_modified(p: Array, w: Array) -> tuple[float, float, float, float, float]:
    """(θ, d=0 | α, β, a) for ``Rz(θ)·Tz(0) | Rx(α)·Ry(β)·Tx(a)`` onto a nearly parallel line.

    The next origin is the foot ``f`` of the perpendicular from the origin onto the line;
    θ turns x so that ``f`` lies along ``Rx(α)·Ry(β)·e_x``, i.e. so that ``(f × w)_x = 0``.
    """
    f = p - (p @ w) * w
    g = np.cross(f, w)
    theta = 0.0 if np.linalg.norm(f) < LENGTH_SNAP else math.atan2(g[0], -g[1])
    theta, _ = _half_turn(theta, 0.0)
    c, s = math.cos(theta), math.sin(theta)
    turn = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    alpha, beta = _tilt(turn @ w)
    x = np.array([math.cos(beta), math.sin(alpha) * math.sin(beta), -math.cos(alpha) * math.sin(beta)])
    return theta, 0.0, float((turn @ f) @ x), alpha, beta


def _last_row(frame: Array, tool_frame: Array) -> tuple[float, float]:
    """(θ, d) of a last row ``Rz(θ)·Tz(d)`` closest to the tool frame (the rest goes in the flange).

    d is the tool origin's height along the last axis, θ the twist of the tool rotation
    about it (``atan2(R10 - R01, R00 + R11)``; 0 if undefined).
    """
    local = _relative(frame, tool_frame)
    r = local[:3, :3]
    y, x = r[1, 0] - r[0, 1], r[0, 0] + r[1, 1]
    return (math.atan2(y, x) if math.hypot(x, y) > 1e-9 else 0.0), float(local[2, 3])


# ---- Private API: the tables


_Rows = tuple[list[tuple[float, float, float, float, float]], list[int], Array, Array]


def _standard_rows(lines: list[tuple[Array, Array]], tool_frame: Array) -> _Rows:
    """Rows ``Rz(θ)·Tz(d)·Tx(a)·Rx(α)·Ry(β)``; frame i-1's z is joint i's axis."""
    base = _first_frame(lines[0])
    frame = base
    rows, hayati = [], []
    for i in range(1, len(lines)):
        p, w = _local(frame, lines[i])
        if _parallel(w):
            row = _hayati_standard(p, w)
            hayati.append(i)
        else:
            theta, d, a, alpha = _common_normal(p, w)
            row = (theta, d, a, alpha, 0.0)
        row = _snapped_row(row)
        rows.append(row)
        frame = frame @ _standard_matrix(*row)
    theta, d = _last_row(frame, tool_frame)
    rows.append(_snapped_row((theta, d, 0.0, 0.0, 0.0)))
    frame = frame @ _standard_matrix(*rows[-1])
    return rows, hayati, base, _snapped_frame(_relative(frame, tool_frame))


def _modified_rows(lines: list[tuple[Array, Array]], tool_frame: Array) -> _Rows:
    """Rows ``Rx(α)·Ry(β)·Tx(a)·Rz(θ)·Tz(d)``; frame i's z is joint i's axis.

    Row i's α, β, a lead from axis i-1 to axis i; its θ, d are chosen with axis i+1.
    """
    base = _first_frame(lines[0])
    frame = base  # before Rz(θ)·Tz(d) of the row being built; its z is the row's axis
    rows: list[tuple[float, float, float, float, float]] = []
    lead = (0.0, 0.0, 0.0)  # α, β, a of the row being built
    hayati = []
    for i in range(1, len(lines)):
        p, w = _local(frame, lines[i])
        if _parallel(w):
            theta, d, a, alpha, beta = _hayati_modified(p, w)
            hayati.append(i + 1)
        else:
            theta, d, a, alpha = _common_normal(p, w)
            beta = 0.0
        row = _snapped_row((theta, d, lead[2], lead[0], lead[1]))
        rows.append(row)
        lead = _snapped_lead(alpha, beta, a)
        frame = frame @ _rz_tz(row[0], row[1]) @ _lead_matrix(*lead)
    theta, d = _last_row(frame, tool_frame)
    rows.append(_snapped_row((theta, d, lead[2], lead[0], lead[1])))
    frame = frame @ _rz_tz(rows[-1][0], rows[-1][1])
    return rows, hayati, base, _snapped_frame(_relative(frame, tool_frame))


def _relative(frame: Array, other: Array) -> Array:
    """``frame⁻¹ · other`` for a rigid ``frame`` (its inverse written out)."""
    inverse = np.eye(4)
    inverse[:3, :3] = frame[:3, :3].T
    inverse[:3, 3] = -frame[:3, :3].T @ frame[:3, 3]
    return inverse @ other


def _standard_matrix(theta: float, d: float, a: float, alpha: float, beta: float) -> Array:
    return (elementary_matrices("R", 2, theta) @ elementary_matrices("T", 2, d)
            @ elementary_matrices("T", 0, a) @ elementary_matrices("R", 0, alpha)
            @ elementary_matrices("R", 1, beta))


def _rz_tz(theta: float, d: float) -> Array:
    return elementary_matrices("R", 2, theta) @ elementary_matrices("T", 2, d)


def _lead_matrix(alpha: float, beta: float, a: float) -> Array:
    return (elementary_matrices("R", 0, alpha) @ elementary_matrices("R", 1, beta)
            @ elementary_matrices("T", 0, a))


# ---- Private API: rounding, checks, tolerances


def _snap_angle(value: float) -> float:
    quarter = round(value / (math.pi / 2))
    quarter = 2 if quarter == -2 else quarter  # a half turn is +π, whichever side rounding fell on
    return quarter * (math.pi / 2) if abs(value - quarter * (math.pi / 2)) < ANGLE_SNAP else float(value)


def _snap_length(value: float) -> float:
    return 0.0 if abs(value) < LENGTH_SNAP else float(value)


def _snapped_row(row: tuple[float, ...]) -> tuple[float, float, float, float, float]:
    theta, d, a, alpha, beta = row
    return (_snap_angle(theta), _snap_length(d), _snap_length(a), _snap_angle(alpha), _snap_angle(beta))


def _snapped_lead(alpha: float, beta: float, a: float) -> tuple[float, float, float]:
    return _snap_angle(alpha), _snap_angle(beta), _snap_length(a)


def _snapped_frame(frame: Array) -> Array:
    """``frame``, or the identity if it differs from it by rounding only."""
    if np.max(np.abs(frame[:3, :3] - np.eye(3))) < ANGLE_SNAP \
            and np.max(np.abs(frame[:3, 3])) < LENGTH_SNAP:
        return np.eye(4)
    return frame


def _as_tuple(frame: Array) -> tuple[tuple[float, ...], ...] | None:
    if np.array_equal(frame, np.eye(4)):
        return None
    return tuple(tuple(float(v) for v in row) for row in frame)


def _prefixed(base: tuple[tuple[float, ...], ...] | None,
              frame: Array) -> tuple[tuple[float, ...], ...] | None:
    """The chain's own base followed by D-H frame 0."""
    return _as_tuple(frame if base is None else np.array(base, dtype=float) @ frame)


def _check_axes(chain: SerialRobot, dh: SerialRobot) -> None:
    """Raise unless every D-H joint axis lies on the chain's (same sense) and the tool frames agree."""
    lines, chain_tool = _zero_pose_axes(chain, world=True)
    dh_lines, dh_tool = _zero_pose_axes(dh, world=True)
    reach = 1.0 + max(float(np.linalg.norm(p)) for p, _ in lines) + float(np.linalg.norm(chain_tool[:3, 3]))
    for number, ((p, u), (q, v), joint) in enumerate(
            zip(lines, dh_lines, chain.joints, strict=True), start=1):
        u, v = u / np.linalg.norm(u), v / np.linalg.norm(v)
        off = np.cross(q - p, u) if joint.joint_type == "revolute" else np.zeros(3)
        if np.linalg.norm(u - v) > MATCH_TOLERANCE or np.linalg.norm(off) > MATCH_TOLERANCE * reach:
            raise ChainToDHError(f"robot {chain.name!r}: joint {number}: its D-H axis does not lie "
                                 f"on the chain's axis (off by {np.linalg.norm(off):.3g} mm, "
                                 f"{np.linalg.norm(u - v):.3g} rad); the numbers are out of range")
    if not np.allclose(dh_tool, chain_tool, atol=MATCH_TOLERANCE * reach, rtol=0):
        raise ChainToDHError(f"robot {chain.name!r}: joint {chain.dof}: the D-H tool frame does not "
                             "match the chain's after the last joint")


def _with_defaults(robot: SerialRobot, hayati: list[int], *, length: float, angle: float,
                   joint: float) -> SerialRobot:
    joints = []
    for number, row in enumerate(robot.joints, start=1):
        tolerances: dict[str, Tolerance] = {}
        for name in ("theta", "d", "a", "alpha", "beta"):
            half = length if name in ("d", "a") else angle
            tilt = number in hayati and name in ("alpha", "beta")
            if half and (tilt or abs(row.nominal(name)) > NEGLIGIBLE):
                tolerances[name] = Tolerance.symmetric(half)
        half = joint if row.joint_type == "revolute" else length
        if half:
            tolerances["q"] = Tolerance.symmetric(half)
        joints.append(replace(row, tolerances=tolerances))
    return replace(robot, joints=tuple(joints))


__all__ = ["ChainToDHError", "DHConversion", "chain_to_dh", "convert_chain_to_dh"]
