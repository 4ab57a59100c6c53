"""Project files: ``*.robotol.json``.

The document is ``{"format": "robotol-project", "version": 1, ...}``. Files of
an unknown newer version are refused; saves are atomic (:mod:`robotol.core.io.atomic_file`),
so a crash never leaves half a file.
Floats are written with ``repr`` precision, so a round trip is exact.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from importlib.resources import files
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

from robotol.core import limits
from robotol.core.distributions import StatisticalSettings
from robotol.core.errors import RoboTolError
from robotol.core.io import atomic_file
from robotol.core.io.bounded_json import BoundedJSONError, check_structure, read_json
from robotol.core.model import (
    AllocationSettings,
    CheckSettings,
    DHJoint,
    DisplaySettings,
    Project,
    RobotStudy,
    SerialRobot,
    tolerances_to_dict,
)
from robotol.core.serial.chain import URDF_ORDER, ChainJoint, ChainRobot

FORMAT = "robotol-project"
VERSION = 1
#: The bundled samples, inside the installed package ``robotol.resources`` (read through
#: importlib.resources, so a wheel, an editable install and a frozen app all find them).
SAMPLES_DIR: Traversable = files("robotol.resources") / "samples"
SAMPLE_SUFFIX = ".robotol.json"


class ProjectFileError(RoboTolError):
    """A project file that cannot be read; the message names the file and the field."""


# ---- Public API


def project_to_dict(project: Project) -> dict[str, Any]:
    """Plain-JSON form of a project."""
    doc: dict[str, object] = {"format": FORMAT, "version": VERSION, "name": project.name}
    if project.notes:
        doc["notes"] = project.notes
    # A delta-only project holds no serial check or allocation settings unless they were changed:
    # writing their defaults would add blocks the file never had (a workbook round trip did).
    delta_only = project.delta is not None and not project.studies
    if not (delta_only and project.check == CheckSettings()):
        check: dict[str, object] = {"levels": project.check.levels,
                                    "max_combinations": project.check.max_combinations}
        if project.check.scope is not None:  # absent: automatic (older files stay byte-identical)
            check["scope"] = project.check.scope
        doc["check"] = check
    if not (delta_only and project.allocation == AllocationSettings()):
        doc["allocation"] = _allocation_to_dict(project.allocation)
    doc["display"] = {"angle_unit": project.display.angle_unit}
    if not project.statistics.is_default:  # absent: the defaults (older files stay byte-identical)
        doc["statistics"] = project.statistics.to_dict()
    doc["robots"] = [_study_to_dict(s) for s in project.studies]
    if project.delta is not None:
        doc["delta"] = project.delta.to_dict()
    return doc


def project_from_dict(doc: object, source: str = "project") -> Project:
    """Build a project from its JSON form; errors name ``source`` and the field."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ProjectFileError(f"{source}: not a RoboTol project (missing \"format\": \"{FORMAT}\")")
    version = doc.get("version")
    if isinstance(version, bool) or not isinstance(version, int):
        raise ProjectFileError(f"{source}: \"version\" must be an integer, got {json.dumps(version)[:40]}")
    if version < limits.MIN_FILE_VERSION:
        raise ProjectFileError(f"{source}: \"version\" {version} is not a project file version "
                               f"(versions count from {limits.MIN_FILE_VERSION})")
    if version > VERSION:
        raise ProjectFileError(
            f"{source}: written by a newer RoboTol (file version {version}, this one reads "
            f"up to {VERSION}); update RoboTol to open it"
        )
    try:
        robots = _field(doc, "robots", list, [])
        if len(robots) > limits.MAX_ROBOTS:
            raise ValueError(f"\"robots\": {len(robots):,} robots, at most {limits.MAX_ROBOTS}")
        studies = tuple(_study_from_dict(s, f"robots[{k}]") for k, s in enumerate(robots))
        check = CheckSettings(**_settings(_field(doc, "check", dict, {}), "check",
                                          ("levels", "max_combinations", "scope")))
        allocation = _allocation_from_dict(_field(doc, "allocation", dict, {}))
        display = DisplaySettings(**_settings(_field(doc, "display", dict, {}), "display", ("angle_unit",)))
        statistics = StatisticalSettings.from_dict(_field(doc, "statistics", dict, {}))
        delta = None
        if doc.get("delta") is not None:
            from robotol.core.delta import DeltaRobot

            delta = DeltaRobot.from_dict(_field(doc, "delta", dict, {}))
        return Project(
            name=_field(doc, "name", str, "untitled"), studies=studies, check=check,
            allocation=allocation, delta=delta, notes=_field(doc, "notes", str, ""), display=display,
            statistics=statistics,
        )
    except ProjectFileError:
        raise
    except (ValueError, TypeError, KeyError) as exc:
        raise ProjectFileError(f"{source}: {exc}") from None


def save_project(project: Project, path: str | os.PathLike[str], *,
                 inputs: Sequence[str | os.PathLike[str]] = ()) -> None:
    """Write ``project`` to ``path`` atomically; writing over one of ``inputs`` is refused."""
    write_json_atomic(project_to_dict(project), path, inputs=inputs)


def load_project(path: str | os.PathLike[str]) -> Project:
    """Read a project file, or ``sample:NAME`` for a bundled sample."""
    text_path = os.fspath(path)
    if text_path.startswith("sample:"):
        return load_sample(text_path[len("sample:"):])
    file = Path(text_path)
    try:
        doc = read_json(file)
    except FileNotFoundError:
        raise ProjectFileError(f"{file}: no such file") from None
    except OSError as exc:
        raise ProjectFileError(f"{file}: cannot read: {exc.strerror or exc}") from None
    except BoundedJSONError as exc:
        raise ProjectFileError(str(exc)) from None
    return project_from_dict(doc, str(file))


def sample_names() -> list[str]:
    """Names of the bundled samples (use them as ``sample:NAME``)."""
    return sorted(p.name[: -len(SAMPLE_SUFFIX)] for p in SAMPLES_DIR.iterdir()
                  if p.name.endswith(SAMPLE_SUFFIX) and p.is_file())


def sample_document(name: str) -> dict[str, Any]:
    """The JSON document of the bundled sample ``name``, unparsed into a project.

    Only a name :func:`sample_names` lists is read, so ``sample:../x`` or ``sample:/etc/x``
    can never reach a file outside the samples.
    """
    if name not in sample_names():
        raise ProjectFileError(
            f"no bundled sample {name!r}; samples are: {', '.join(sample_names())}"
        )
    resource = SAMPLES_DIR / f"{name}{SAMPLE_SUFFIX}"
    try:
        return json.loads(resource.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ProjectFileError(f"sample:{name}: cannot read: {exc}") from None


def load_sample(name: str) -> Project:
    """The bundled sample ``name`` (one of :func:`sample_names`) as a project."""
    return project_from_dict(sample_document(name), str(SAMPLES_DIR / f"{name}{SAMPLE_SUFFIX}"))


def write_json_atomic(doc: object, path: str | os.PathLike[str], *,
                      inputs: Sequence[str | os.PathLike[str]] = ()) -> None:
    """Serialise ``doc`` and replace ``path`` with it in one step (:mod:`.atomic_file`).

    A document the reader would refuse (beyond :data:`~robotol.core.limits.MAX_PROJECT_BYTES`
    or the value counts of :func:`~robotol.core.io.bounded_json.check_structure`) is refused
    here too (:class:`~robotol.core.io.atomic_file.FileWriteError`): a saved file always opens.
    """
    text = json.dumps(doc, indent=1, allow_nan=False) + "\n"
    size = len(text.encode("utf-8"))
    try:
        if size > limits.MAX_PROJECT_BYTES:
            raise BoundedJSONError(f"{size:,} bytes, more than the {limits.MAX_PROJECT_BYTES:,} a "
                                   "project file may have")
        check_structure(text, "the project")
    except BoundedJSONError as exc:
        raise atomic_file.FileWriteError(f"cannot write {os.fspath(path)}: {exc}; it could not be "
                                         "opened again (remove survey poses or stored results)") from None
    atomic_file.write_text(text, path, inputs=inputs)


# ---- Private API


def _joint_to_dict(joint: DHJoint) -> dict[str, object]:
    doc: dict[str, object] = {"type": joint.joint_type}
    for name in ("theta", "d", "a", "alpha", "beta"):
        value = getattr(joint, name)
        if value or name != "beta":
            doc[name] = value
    if joint.qlim is not None:
        doc["qlim"] = list(joint.qlim)
    if joint.tolerances:
        doc["tolerances"] = tolerances_to_dict(joint.tolerances)
    return doc


def _field(doc: dict[str, Any], key: str, kind: type, default: Any) -> Any:
    """``doc[key]`` if it is of ``kind`` (``default`` when absent), else a ValueError naming it."""
    value = doc.get(key, default)
    if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
        names: dict[type, str] = {list: "a list", dict: "an object", str: "text"}
        raise ValueError(f"\"{key}\" must be {names.get(kind, kind.__name__)}, "
                         f"got {type(value).__name__}")
    return value


def _settings(doc: dict[str, Any], where: str, known: tuple[str, ...]) -> dict[str, Any]:
    unknown = sorted(set(doc) - set(known))
    if unknown:
        raise ValueError(f"\"{where}\": unknown setting(s) {', '.join(map(str, unknown))[:200]}")
    return doc


def _joint_from_dict(doc: object, number: int) -> DHJoint:
    if not isinstance(doc, dict):
        raise ValueError(f"joint {number}: must be an object with D-H fields, "
                         f"got {type(doc).__name__}")
    known = {"type", "theta", "d", "a", "alpha", "beta", "qlim", "tolerances"}
    unknown = set(doc) - known
    if unknown:
        raise ValueError(f"joint {number}: unknown field(s) {', '.join(sorted(unknown))}")
    return DHJoint(
        theta=doc.get("theta", 0.0), d=doc.get("d", 0.0), a=doc.get("a", 0.0),
        alpha=doc.get("alpha", 0.0), beta=doc.get("beta", 0.0),
        joint_type=doc.get("type", "revolute"),
        qlim=doc.get("qlim"),
        tolerances=doc.get("tolerances", {}), number=number,
    )


def _chain_joint_to_dict(joint: ChainJoint) -> dict[str, object]:
    doc: dict[str, object] = {"name": joint.name} if joint.name else {}
    doc["type"] = joint.joint_type
    for name in ("tx", "ty", "tz", "roll", "pitch", "yaw"):
        doc[name] = getattr(joint, name)
    doc["axis"] = list(joint.axis)
    if joint.order != URDF_ORDER:
        doc["order"] = list(joint.order)
    if joint.qlim is not None:
        doc["qlim"] = list(joint.qlim)
    if joint.tolerances:
        doc["tolerances"] = tolerances_to_dict(joint.tolerances)
    return doc


def _chain_joint_from_dict(doc: object, number: int) -> ChainJoint:
    if not isinstance(doc, dict):
        raise ValueError(f"joint {number}: must be an object with origin fields, "
                         f"got {type(doc).__name__}")
    known = {"name", "type", "tx", "ty", "tz", "roll", "pitch", "yaw", "axis", "order", "qlim", "tolerances"}
    unknown = set(doc) - known
    if unknown:
        raise ValueError(f"joint {number}: unknown field(s) {', '.join(sorted(map(str, unknown)))[:200]}")
    return ChainJoint(
        tx=doc.get("tx", 0.0), ty=doc.get("ty", 0.0), tz=doc.get("tz", 0.0),
        roll=doc.get("roll", 0.0), pitch=doc.get("pitch", 0.0), yaw=doc.get("yaw", 0.0),
        axis=doc.get("axis", [0.0, 0.0, 1.0]), order=doc.get("order", URDF_ORDER),
        joint_type=doc.get("type", "revolute"), qlim=doc.get("qlim"),
        tolerances=doc.get("tolerances", {}), number=number, name=doc.get("name", ""),
    )


def robot_to_dict(robot: SerialRobot) -> dict[str, object]:
    """The project-file document of ``robot`` (mm, rad); a chain robot has ``"form": "chain"``."""
    chain = isinstance(robot, ChainRobot)
    doc: dict[str, object] = {"name": robot.name}
    if chain:
        doc["form"] = "chain"
    else:
        doc["convention"] = robot.convention
    doc["tool"] = list(robot.tool)
    if robot.base is not None:
        doc["base"] = [list(r) for r in robot.base]
    if robot.flange is not None:
        doc["flange"] = [list(r) for r in robot.flange]
    doc["joints"] = [_chain_joint_to_dict(j) if isinstance(j, ChainJoint) else _joint_to_dict(j)
                     for j in robot.joints]
    return doc


def robot_from_dict(doc: dict[str, Any]) -> SerialRobot:
    """The robot of a project-file document; a ValueError names the field that is wrong."""
    name = _field(doc, "name", str, "robot")
    joints = doc.get("joints")
    if not isinstance(joints, list):
        raise ValueError(f"robot {name!r}: \"joints\" must be a list of D-H rows")
    if len(joints) > limits.MAX_JOINTS:
        raise ValueError(f"robot {name!r}: {len(joints):,} joints, at most {limits.MAX_JOINTS}")
    form = doc.get("form", "dh")
    if form == "chain":
        return ChainRobot(
            name=name,
            joints=tuple(_chain_joint_from_dict(j, k) for k, j in enumerate(joints, start=1)),
            tool=_field(doc, "tool", list, [0.0, 0.0, 0.0]),
            base=doc.get("base"), flange=doc.get("flange"),
        )
    if form != "dh":
        raise ValueError(f"robot {name!r}: \"form\" must be \"dh\" or \"chain\", got {str(form)[:40]!r}")
    return SerialRobot(
        name=name,
        joints=tuple(_joint_from_dict(j, k) for k, j in enumerate(joints, start=1)),
        convention=doc.get("convention", "standard"),
        tool=_field(doc, "tool", list, [0.0, 0.0, 0.0]),
        base=doc.get("base"), flange=doc.get("flange"),
    )


def _study_to_dict(study: RobotStudy) -> dict[str, object]:
    doc = robot_to_dict(study.robot)
    doc["radius"] = study.radius
    doc["poses"] = [list(q) for q in study.poses]
    if study.max_angle is not None:
        doc["max_angle"] = study.max_angle
    return doc


def _study_from_dict(doc: object, where: str) -> RobotStudy:
    if not isinstance(doc, dict):
        raise ValueError(f"{where}: must be an object")
    try:
        robot = robot_from_dict(doc)
        poses = _field(doc, "poses", list, [])
        if len(poses) > limits.MAX_POSES:
            raise ValueError(f"{len(poses):,} survey poses, at most {limits.MAX_POSES:,}")
        max_angle = doc.get("max_angle")
        if max_angle is not None and (isinstance(max_angle, bool) or not isinstance(max_angle, (int, float))
                                      or not 0 < max_angle <= math.pi):
            raise ValueError(f"robot {robot.name!r}: \"max_angle\" (the orientation limit) must be a "
                             f"number of rad > 0 and <= pi, got {str(max_angle)[:40]}")
        return RobotStudy(robot=robot, radius=doc.get("radius", 1.0), poses=tuple(poses),
                          max_angle=max_angle)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{where}: {exc}") from None


def _allocation_to_dict(settings: AllocationSettings) -> dict[str, object]:
    return {
        "link_share": settings.link_share,
        "cost_exponent": settings.cost_exponent,
        "weights": dict(settings.weights),
        "bounds": {k: list(v) for k, v in settings.bounds.items()},
        "encoder_counts": list(settings.encoder_counts),
        "link_grid": settings.link_grid,
        "iso_grades": settings.iso_grades,
        "divisions": settings.divisions,
    }


def _allocation_from_dict(doc: dict[str, Any]) -> AllocationSettings:
    known = ("link_share", "cost_exponent", "weights", "bounds", "encoder_counts", "link_grid",
             "iso_grades", "divisions")
    return AllocationSettings(**_settings(doc, "allocation", known))
