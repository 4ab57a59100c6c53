"""URDF import: the chain from a base link to a tip link as a :class:`~robotol.core.serial.chain.ChainRobot`.

A URDF joint is a fixed origin (``<origin xyz rpy>``, metres and radians, the
rotation ``Rz(yaw)·Ry(pitch)·Rx(roll)``) followed by its motion about or along
``<axis xyz>`` — one :class:`~robotol.core.serial.chain.ChainJoint` each, lengths turned into
mm. Fixed joints are folded into the next movable joint's origin (the trailing ones
after the last movable joint become the robot's flange); revolute, continuous and
prismatic joints are kept, their ``<limit lower upper>`` as the joint range
(continuous joints have none). Mimic, floating and planar joints on the chain are
refused with a message naming the joint.

The file is parsed with the standard library's ElementTree through ``defusedxml``
(no entity expansion, no external entities): URDF kinematics is a handful of
attributes, and the PyPI URDF parsers either pull in a mesh stack (yourdfpy needs
trimesh and lxml) or are unmaintained (urdfpy).
"""

from __future__ import annotations

import math
import os
import stat
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TypedDict
from xml.etree.ElementTree import Element

import defusedxml.ElementTree as SafeET  # type: ignore[import-untyped]
import numpy as np
from defusedxml import DefusedXmlException
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from robotol.core import limits
from robotol.core.errors import RoboTolError
from robotol.core.model import JointType, Project, RobotStudy
from robotol.core.serial.chain import ChainJoint, ChainRobot, with_default_tolerances

#: A URDF file larger than this is refused before it is read (bytes); real robot descriptions
#: (xacro expanded, meshes in their own files) are well under a megabyte.
MAX_URDF_BYTES = 16 * 1024 * 1024
#: XML elements a URDF file may hold; counted while it is parsed, so a file of a million tiny
#: links is refused after reading this many (a 1,000-link robot with visuals has ~20,000).
MAX_URDF_ELEMENTS = 100_000
#: Elements whose content the import never reads; emptied as soon as they are parsed.
_UNREAD = frozenset({"visual", "collision", "inertial", "gazebo", "transmission", "material",
                     "dynamics", "safety_controller", "calibration"})
#: Default half-widths: ``length`` mm (origin tx/ty/tz, prismatic q), ``angle`` rad (origin
#: roll/pitch/yaw), ``joint`` rad (revolute q).
DEFAULT_TOLERANCES: Mapping[str, float] = {"length": 0.05, "angle": 1e-4, "joint": 1e-4}
#: URDF lengths are metres; RoboTol's are mm.
MM_PER_M = 1000.0

_MOVABLE: dict[str, JointType] = {"revolute": "revolute", "continuous": "revolute",
                                  "prismatic": "prismatic"}


class URDFError(RoboTolError):
    """A URDF file that cannot be imported; the message names the file and the joint or link."""


@dataclass(frozen=True)
class URDFImport:
    """What :func:`import_urdf` read.

    Attributes
    ----------
    robot : ChainRobot
        The chain from ``base`` to ``tip``, mm and rad, with the default tolerances.
    joint_names : tuple of str
        The URDF name of each of the robot's joints, in order.
    base, tip : str
        The links the chain runs between.
    folded : tuple of str
        The fixed joints folded into an origin or the flange.
    """

    robot: ChainRobot
    joint_names: tuple[str, ...]
    base: str
    tip: str
    folded: tuple[str, ...] = ()


# ---- Public API


def read_urdf(
    path: str | os.PathLike[str],
    base: str | None = None,
    tip: str | None = None,
    default_tolerances: Mapping[str, float] = DEFAULT_TOLERANCES,
) -> ChainRobot:
    """The chain robot from link ``base`` to link ``tip`` of a URDF file.

    Parameters
    ----------
    path : path-like
        The ``.urdf`` file.
    base, tip : str, optional
        Link names; default the tree's root and its only leaf (with several leaves
        the message lists them: give ``tip``).
    default_tolerances : mapping
        ± half-widths by kind: ``"length"`` (mm: non-zero origin tx/ty/tz and prismatic q),
        ``"angle"`` (rad: non-zero origin roll/pitch/yaw), ``"joint"`` (rad: revolute
        q); a missing kind or 0 sets none.

    Returns
    -------
    ChainRobot

    Raises
    ------
    URDFError
        Unreadable or malformed file, unknown links, no chain between them, or a
        mimic, floating or planar joint on the chain.
    """
    return import_urdf(path, base, tip, default_tolerances).robot


def import_urdf(
    path: str | os.PathLike[str],
    base: str | None = None,
    tip: str | None = None,
    default_tolerances: Mapping[str, float] = DEFAULT_TOLERANCES,
) -> URDFImport:
    """Like :func:`read_urdf`, with the URDF joint names and the links it chose."""
    file = Path(path)
    root = _parse(file)
    joints = [_joint_of(e, file) for e in root.findall("joint")]
    links = {e.get("name") for e in root.findall("link")} | {j["child"] for j in joints} \
        | {j["parent"] for j in joints}
    by_child: dict[str, _URDFJoint] = {}
    for joint in joints:
        if joint["child"] in by_child:
            raise URDFError(f"{file}: link {joint['child']!r} is the child of two joints "
                            f"({by_child[joint['child']]['name']!r}, {joint['name']!r})")
        by_child[joint["child"]] = joint
    base = base if base is not None else _root_link(links, by_child, file)
    if base not in links:
        raise URDFError(f"{file}: no link named {base!r} (links: {_listed(links)})")
    tip = tip if tip is not None else _only_leaf(base, joints, file)
    if tip not in links:
        raise URDFError(f"{file}: no link named {tip!r} (links: {_listed(links)})")
    path_joints: list[_URDFJoint] = []
    link = tip
    while link != base:
        if link not in by_child or len(path_joints) > len(joints):  # the root, or a loop
            raise URDFError(f"{file}: link {tip!r} is not below link {base!r}")
        path_joints.append(by_child[link])
        link = by_child[link]["parent"]
    path_joints.reverse()
    movable = sum(1 for joint in path_joints if joint["type"] != "fixed")
    if movable > limits.MAX_JOINTS:  # refused before a joint is built
        raise URDFError(f"{file}: {movable:,} joints between {base!r} and {tip!r}, at most "
                        f"{limits.MAX_JOINTS} are supported")

    chain: list[ChainJoint] = []
    names: list[str] = []
    folded: list[str] = []
    pending: NDArray[np.float64] | None = None
    for joint in path_joints:
        where = f"{file}: joint {joint['name']!r}"
        if joint["type"] == "fixed":
            pending = _transform(joint) if pending is None else pending @ _transform(joint)
            if np.array_equal(pending, np.eye(4)):
                pending = None  # an identity origin: the next joint keeps its own numbers
            folded.append(joint["name"])
            continue
        if joint["type"] not in _MOVABLE:
            raise URDFError(f"{where}: a {joint['type']} joint cannot be imported (RoboTol "
                            "takes revolute, continuous, prismatic and fixed joints)")
        if joint["mimic"]:
            raise URDFError(f"{where}: a mimic joint follows another joint and cannot be "
                            "imported; choose a tip before it")
        xyz: tuple[float, ...] = joint["xyz"]
        rpy: tuple[float, ...] = joint["rpy"]
        if pending is not None:
            xyz, rpy = _origin_of(pending @ _transform(joint))
            pending = None
        kind = _MOVABLE[joint["type"]]
        scale = MM_PER_M if kind == "prismatic" else 1.0
        qlim = None
        if joint["type"] != "continuous" and joint["limit"] is not None \
                and joint["limit"] != (0.0, 0.0):
            qlim = (joint["limit"][0] * scale, joint["limit"][1] * scale)
        if kind == "prismatic" and qlim is None:
            raise URDFError(f"{where}: a prismatic joint needs <limit lower upper>")
        try:
            chain.append(ChainJoint(
                tx=xyz[0] * MM_PER_M, ty=xyz[1] * MM_PER_M, tz=xyz[2] * MM_PER_M,
                roll=rpy[0], pitch=rpy[1], yaw=rpy[2], axis=joint["axis"],
                joint_type=kind, qlim=qlim, number=len(chain) + 1,
                name=_joint_name(joint["name"]),
            ))
        except ValueError as exc:
            raise URDFError(f"{where}: {exc}") from None
        names.append(joint["name"])
    if not chain:
        raise URDFError(f"{file}: no revolute, continuous or prismatic joint between "
                        f"{base!r} and {tip!r}")
    flange = None
    if pending is not None and not np.array_equal(pending, np.eye(4)):
        pending[:3, 3] *= MM_PER_M
        flange = tuple(tuple(float(v) for v in row) for row in pending)
    try:
        robot = ChainRobot(name=_robot_name(root, file), joints=tuple(chain), flange=flange)
        robot = with_default_tolerances(
            robot, length=_half(default_tolerances, "length"),
            angle=_half(default_tolerances, "angle"), joint=_half(default_tolerances, "joint"))
    except ValueError as exc:
        raise URDFError(f"{file}: {exc}") from None
    _refuse_untoleranced(robot, file, base, tip)
    return URDFImport(robot=robot, joint_names=tuple(names), base=base, tip=tip,
                      folded=tuple(folded))


@dataclass(frozen=True)
class URDFLinks:
    """The links of a URDF file, for choosing a chain's ends (:func:`urdf_links`).

    Attributes
    ----------
    links : tuple of str
        Every link, sorted.
    base : str or None
        The default base: the tree's root (None if there are several roots).
    tips : tuple of str
        The leaves below ``base`` (sorted); :func:`import_urdf` takes the only one by default.
    tip : str or None
        A suggested tip: the only leaf, else the first leaf named like a tool frame
        (``tcp``, ``tool``, ``end_effector``, ``flange``, ``ee``), else None.
    """

    links: tuple[str, ...]
    base: str | None
    tips: tuple[str, ...]
    tip: str | None


#: Name parts of a tool frame, most telling first (for :attr:`URDFLinks.tip`).
TOOL_FRAME_NAMES = ("tcp", "tool", "end_effector", "flange", "ee")


def urdf_links(path: str | os.PathLike[str]) -> URDFLinks:
    """The links of the URDF file ``path``, its root and its leaves (raises :class:`URDFError`)."""
    file = Path(path)
    root = _parse(file)
    joints = [_joint_of(e, file) for e in root.findall("joint")]
    links = {e.get("name") for e in root.findall("link")} | {j["child"] for j in joints} \
        | {j["parent"] for j in joints}
    names = tuple(sorted(str(link) for link in links if link))
    by_child = {j["child"]: j for j in joints}
    roots = [link for link in names if link not in by_child]
    if len(roots) != 1:
        return URDFLinks(names, None, (), None)
    children: dict[str, list[str]] = {}
    for joint in joints:
        children.setdefault(joint["parent"], []).append(joint["child"])
    leaves, stack, seen = [], [roots[0]], set()
    while stack:
        link = stack.pop()
        if link not in seen:
            seen.add(link)
            below = children.get(link, [])
            leaves += [] if below else [link]
            stack.extend(below)
    tips = tuple(sorted(leaves))
    tip = tips[0] if len(tips) == 1 else next(
        (t for part in TOOL_FRAME_NAMES for t in tips if part in t.lower()), None)
    return URDFLinks(names, roots[0], tips, tip)


def urdf_project(imported: URDFImport, source: str, *, radius: float = 1.0,
                 poses: int = 5) -> Project:
    """The project of an import: one study of the robot, ``radius`` mm, :func:`default_poses`.

    ``source`` (the file's name) and the URDF joint names go into the project's notes.
    """
    robot = imported.robot
    joints = ", ".join(f"{k} {n}" for k, n in enumerate(imported.joint_names, start=1))
    return Project(
        name=robot.name,
        studies=(RobotStudy(robot, radius, default_poses(robot, poses)),),
        notes=f"Imported from {source}, links {imported.base} to {imported.tip}; joints: {joints}.",
    )


def default_poses(robot: ChainRobot, count: int = 5, seed: int = 0) -> tuple[tuple[float, ...], ...]:
    """Survey poses for an imported robot: the middle of the joint ranges, then random ones.

    The ``count - 1`` further poses are uniform in the ranges (±π for a joint without one),
    from a generator seeded with ``seed`` so an import is repeatable (rad / mm).
    """
    lower = np.array([j.qrange[0] for j in robot.joints])
    upper = np.array([j.qrange[1] for j in robot.joints])
    rng = np.random.default_rng(seed)
    poses = [0.5 * (lower + upper)] + [rng.uniform(lower, upper) for _ in range(max(count, 1) - 1)]
    return tuple(tuple(float(v) for v in q) for q in poses)


# ---- Private API


def _parse(file: Path) -> Element:
    """The root element of ``file``: a regular file within the size and element bounds."""
    try:
        info = os.stat(file)
    except FileNotFoundError:
        raise URDFError(f"{file}: no such file") from None
    except OSError as exc:
        raise URDFError(f"{file}: cannot read: {exc.strerror or exc}") from None
    if not stat.S_ISREG(info.st_mode):  # a FIFO or a device would block or never end
        raise URDFError(f"{file}: not a regular file (a URDF import reads a .urdf file)")
    if info.st_size > MAX_URDF_BYTES:
        raise URDFError(f"{file}: {info.st_size:,} bytes, more than a URDF file may have "
                        f"({MAX_URDF_BYTES:,})")
    root: Element | None = None
    try:
        elements = 0
        for event, element in SafeET.iterparse(str(file), events=("start", "end")):
            if event == "end":
                if element.tag in _UNREAD:
                    element.clear()
                continue
            root = element if root is None else root
            elements += 1
            if elements > MAX_URDF_ELEMENTS:
                raise URDFError(f"{file}: more than {MAX_URDF_ELEMENTS:,} XML elements, more than "
                                "a URDF robot description has")
    except FileNotFoundError:
        raise URDFError(f"{file}: no such file") from None
    except OSError as exc:
        raise URDFError(f"{file}: cannot read: {exc.strerror or exc}") from None
    except DefusedXmlException as exc:
        raise URDFError(f"{file}: refused unsafe XML ({type(exc).__name__})") from None
    except SafeET.ParseError as exc:
        raise URDFError(f"{file}: not well-formed XML: {exc}") from None
    if root is None:  # pragma: no cover - the parser refuses a document without an element
        raise URDFError(f"{file}: not well-formed XML: no element")
    if root.tag != "robot":
        raise URDFError(f"{file}: not a URDF file (the root element is <{root.tag}>, not <robot>)")
    return root


def _joint_name(name: str) -> str:
    """A URDF joint name as a chain joint's name: printable characters only, cut to the limit."""
    return "".join(c for c in name if c.isprintable()).strip()[:limits.MAX_JOINT_NAME]


def _robot_name(root: Element, file: Path) -> str:
    name = (root.get("name") or file.name.removesuffix(".urdf")).strip()
    return "".join(c for c in name if c.isprintable())[:200] or "robot"


class _URDFJoint(TypedDict):
    """One ``<joint>`` element as read: lengths in metres, angles in rad."""

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    limit: tuple[float, float] | None
    mimic: bool


def _joint_of(element: Element, file: Path) -> _URDFJoint:
    name = element.get("name") or "(unnamed)"
    where = f"{file}: joint {name!r}"
    parent, child = element.find("parent"), element.find("child")
    parent_link = None if parent is None else parent.get("link")
    child_link = None if child is None else child.get("link")
    if not parent_link or not child_link:
        raise URDFError(f"{where}: needs <parent link=...> and <child link=...>")
    origin = element.find("origin")
    axis = element.find("axis")
    limit = element.find("limit")
    joint_type = element.get("type") or ""
    return {
        "name": name, "type": joint_type, "parent": parent_link, "child": child_link,
        "xyz": _numbers(origin, "xyz", (0.0, 0.0, 0.0), where, _MAX_METRES, "m"),
        "rpy": _numbers(origin, "rpy", (0.0, 0.0, 0.0), where, limits.MAX_ANGLE_RAD, "rad"),
        "axis": _numbers(axis, "xyz", (1.0, 0.0, 0.0), where, _MAX_METRES, ""),
        "limit": None if limit is None else (
            _number(limit, "lower", where), _number(limit, "upper", where)),
        "mimic": element.find("mimic") is not None,
    }


#: The largest length a URDF may give, metres (:data:`~robotol.core.limits.MAX_LENGTH_MM`).
_MAX_METRES = limits.MAX_LENGTH_MM / MM_PER_M


def _numbers(element: Element | None, attr: str, default: tuple[float, ...],
             where: str, bound: float, unit: str) -> tuple[float, float, float]:
    text = None if element is None else element.get(attr)
    if text is None:
        return (default[0], default[1], default[2])
    parts = text.split()
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise URDFError(f"{where}: {attr}={text[:60]!r} must be 3 finite numbers")
    if any(abs(v) > bound for v in values):
        raise URDFError(f"{where}: {attr}={text[:60]!r} is beyond ±{bound:g} {unit}".rstrip()
                        + ", which no robot has")
    return (values[0], values[1], values[2])


def _number(element: Element, attr: str, where: str) -> float:
    text = element.get(attr, "0")
    try:
        value = float(text)
    except ValueError:
        raise URDFError(f"{where}: limit {attr}={text[:60]!r} is not a number") from None
    if not math.isfinite(value):
        raise URDFError(f"{where}: limit {attr} must be finite, got {text[:60]!r}")
    return value


def _transform(joint: _URDFJoint) -> NDArray[np.float64]:
    """The joint's origin as a 4×4 matrix, metres."""
    out = np.eye(4)
    out[:3, :3] = Rotation.from_euler("xyz", joint["rpy"]).as_matrix()  # extrinsic: Rz·Ry·Rx
    out[:3, 3] = joint["xyz"]
    return out


def _origin_of(matrix: NDArray[np.float64]) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(xyz in metres, (roll, pitch, yaw)) of a 4×4 origin."""
    with warnings.catch_warnings():  # gimbal lock still gives an exact decomposition
        warnings.simplefilter("ignore", UserWarning)
        rpy = Rotation.from_matrix(matrix[:3, :3]).as_euler("xyz")
    return tuple(float(v) for v in matrix[:3, 3]), tuple(float(v) for v in rpy)


def _root_link(links: set[str | None], by_child: Mapping[str, _URDFJoint], file: Path) -> str:
    roots = sorted(str(link) for link in links if link is not None and link not in by_child)
    if len(roots) != 1:
        raise URDFError(f"{file}: {len(roots)} root links ({_listed(roots)}); give the base link")
    return roots[0]


def _only_leaf(base: str, joints: list[_URDFJoint], file: Path) -> str:
    children: dict[str, list[str]] = {}
    for joint in joints:
        children.setdefault(joint["parent"], []).append(joint["child"])
    leaves, stack, seen = [], [base], set()
    while stack:
        link = stack.pop()
        if link in seen:
            continue
        seen.add(link)
        below = children.get(link, [])
        if not below:
            leaves.append(link)
        stack.extend(below)
    if len(leaves) != 1:
        raise URDFError(f"{file}: the tree below {base!r} has {len(leaves)} tip links "
                        f"({_listed(leaves)}); give the tip link")
    return leaves[0]


#: Poses (a fraction of each joint's range from its middle) at which a toleranced number must move the tip.
_PROBE_FRACTIONS = (0.0, 0.31, -0.27)
#: Tip movement (mm per unit of the number) below which a toleranced number counts as moving nothing.
_NO_MOVEMENT = 1e-9


def _refuse_untoleranced(robot: ChainRobot, file: Path, base: str, tip: str) -> None:
    """Refuse a chain whose check would say "PASS 0.000000 mm" whatever it is made of (issue 27 item 9).

    That is a chain with no toleranced number (every origin number zero and every default 0),
    or one whose toleranced numbers cannot move the tip point: each column of the analytic
    parameter Jacobian :func:`~robotol.core.serial.kinematics.parameter_jacobian` is zero at
    three poses spread over the joint ranges.
    """
    from robotol.core.serial.kinematics import parameter_jacobian

    toleranced = list(robot.tolerances())
    if not toleranced:
        raise URDFError(f"{file}: no toleranced number between {base!r} and {tip!r}: every origin "
                        "number is zero and the default tolerances set none, so there is nothing "
                        "to check")
    poses = []
    for fraction in _PROBE_FRACTIONS:
        pose = []
        for joint in robot.joints:
            low, high = joint.qrange
            pose.append(0.5 * (low + high) + fraction * (high - low))
        poses.append(pose)
    jacobian = parameter_jacobian(robot, np.array(poses), toleranced)
    if not np.any(np.abs(jacobian) > _NO_MOVEMENT):
        raise URDFError(f"{file}: no toleranced number between {base!r} and {tip!r} moves the tip "
                        f"(tip {tip!r} lies on every joint axis; toleranced: {', '.join(toleranced)}), "
                        "so every check would pass at 0 mm; choose another tip link")


def _listed(names: Iterable[str | None]) -> str:
    shown = sorted(str(n) for n in names if n is not None)
    return ", ".join(shown[:12]) + (f" and {len(shown) - 12} more" if len(shown) > 12 else "")


def _half(defaults: Mapping[str, float], kind: str) -> float:
    value = defaults.get(kind, 0.0)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or value < 0:
        raise URDFError(f"default {kind} tolerance must be a number >= 0, got {value!r}")
    return float(value)


__all__ = ["DEFAULT_TOLERANCES", "MAX_URDF_BYTES", "MAX_URDF_ELEMENTS", "TOOL_FRAME_NAMES", "URDFError",
           "URDFImport", "URDFLinks", "default_poses", "import_urdf", "read_urdf", "urdf_links",
           "urdf_project"]
