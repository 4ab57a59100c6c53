"""The latest results saved with a project: the optional ``"results"`` section of a project file.

A project file may carry, beside the project, the results the window last showed::

    "results": {"version": 1, "items": [
        {"kind": "check", "robot": "robot-a", "inputs": "<sha256>", "result": {...}},
        {"kind": "allocation" | "auto-fix", "robot": ..., "inputs": ..., "result": {...}},
        {"kind": "delta", "robot": "", "inputs": ..., "result": {...}}]}

``result`` is the result's own ``to_dict()`` (the CLI's JSON; a check's poses also keep
``worst_index`` and, with an orientation limit, ``worst_angle_index``; a check stored before
orientation limits existed reads back as position only), ``inputs`` the :func:`inputs_hash`
of the project parts it was computed from, so a reader can tell whether it still describes
the project. Old files have no such section; readers that do not know it
(:func:`~robotol.core.io.project.load_project`, older RoboTols) ignore it.
:func:`results_from_dict` and :func:`load_project_and_results` are total: any malformed
section raises :class:`~robotol.core.io.project.ProjectFileError`.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from robotol.core.io.bounded_json import BoundedJSONError, read_json
from robotol.core.io.project import (
    ProjectFileError,
    _allocation_to_dict,
    _study_to_dict,
    load_project,
    project_from_dict,
    project_to_dict,
    write_json_atomic,
)
from robotol.core.model import AllocationSettings, CheckSettings, Project, RobotStudy, Tolerance

RESULTS_VERSION = 1
#: Kinds of stored result.
KINDS = ("check", "allocation", "auto-fix", "delta")
#: At most this many stored results (one per kind and robot in practice).
MAX_ITEMS = 64


@dataclass(frozen=True)
class StoredResult:
    """One stored result: its ``kind``, the ``robot`` it is of, the hash of its inputs, its document."""

    kind: str
    robot: str
    inputs: str
    result: Mapping[str, Any] = field(default_factory=dict)

    def is_current(self, project: Project) -> bool:
        """True when ``project`` still has the inputs this result was computed from."""
        try:
            return inputs_hash(self.kind, project, self.robot) == self.inputs
        except ValueError:
            return False


def inputs_hash(kind: str, project: Project, robot: str) -> str:
    """SHA-256 (hex) of the parts of ``project`` a result of ``kind`` for ``robot`` depends on.

    A check depends on the robot's study and the check's levels; an allocation or
    auto-fix on the study and the check and allocation settings; a delta design on
    the delta robot. Raises ValueError when the project has no such robot.
    """
    if kind == "delta":
        if project.delta is None:
            raise ValueError("the project has no delta robot")
        return delta_inputs_hash(project.delta)
    study = next((s for s in project.studies if s.robot.name == robot), None)
    if study is None:
        raise ValueError(f"the project has no robot {robot!r}")
    if kind == "check":
        return check_inputs_hash(study, project.check.levels)
    return tolerance_inputs_hash(study, project.allocation, project.check)


def check_inputs_hash(study: RobotStudy, levels: int) -> str:
    """:func:`inputs_hash` of a check of ``study`` at ``levels``."""
    return _digest({"study": _study_to_dict(study), "levels": int(levels)})


def tolerance_inputs_hash(study: RobotStudy, allocation: AllocationSettings, check: CheckSettings) -> str:
    """:func:`inputs_hash` of an allocation or auto-fix of ``study``."""
    return _digest({"study": _study_to_dict(study), "allocation": _allocation_to_dict(allocation),
                    "check": {"levels": check.levels, "max_combinations": check.max_combinations}})


def delta_inputs_hash(delta: Any) -> str:
    """:func:`inputs_hash` of a design of the delta robot ``delta``."""
    return _digest({"delta": delta.to_dict()})


def _digest(inputs: Any) -> str:
    text = json.dumps(inputs, sort_keys=True, allow_nan=False, default=_plain)
    return hashlib.sha256(text.encode()).hexdigest()


def check_to_dict(check: Any) -> dict[str, Any]:
    """A CheckResult's ``to_dict()`` with each pose's ``worst_index`` (so it can be read back)."""
    doc = check.to_dict()
    for entry, pose in zip(doc["poses"], check.poses, strict=True):
        entry["worst_index"] = int(pose.worst_index)
        if pose.worst_angle_index is not None:
            entry["worst_angle_index"] = int(pose.worst_angle_index)
    return doc


def check_from_dict(doc: Mapping[str, Any]) -> Any:
    """The :class:`~robotol.core.check.CheckResult` of :func:`check_to_dict` (without distances)."""
    from robotol.core.check import CheckResult, PoseCheck

    radius = float(doc["radius"])
    limit = _optional_number(doc.get("angle_limit"), "angle_limit")
    if limit is not None and not 0 < limit <= math.pi:
        raise ValueError(f"\"angle_limit\" must be > 0 and <= pi rad, got {limit}")

    def orientation(p: Mapping[str, Any]) -> dict[str, Any]:
        if limit is None:
            return {}
        worst = p.get("worst_angle")
        outside = p.get("outside_angle")
        return {
            "angle_limit": limit, "max_angle": _optional_number(p.get("max_angle"), "max_angle"),
            "outside_angle": None if outside is None else int(outside),
            "worst_angle": None if worst is None else {str(k): float(v) for k, v in dict(worst).items()},
            "worst_angle_index": None if p.get("worst_angle_index") is None else int(p["worst_angle_index"]),
        }

    poses = tuple(PoseCheck(
        q=tuple(float(v) for v in p["q"]), radius=radius, combinations=int(p["combinations"]),
        max_distance=float(p["max_distance"]), outside=int(p["outside"]),
        worst={str(k): float(v) for k, v in dict(p["worst"]).items()},
        worst_index=int(p.get("worst_index", 0)),
        nominal=_point(p["nominal"]), worst_point=_point(p["worst_point"]), **orientation(p),
    ) for p in doc["poses"])
    return CheckResult(robot=str(doc["robot"]), radius=radius, levels=int(doc["levels"]), poses=poses,
                       parameters=tuple(str(pid) for pid in doc.get("parameters", ())),
                       angle_limit=limit)


def _optional_number(value: Any, key: str) -> float | None:
    """A finite number of a stored check (None stays None); ValueError naming ``key`` otherwise."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"\"{key}\" must be a finite number or null, got {str(value)[:40]}")
    return float(value)


def tolerances_of(result: Mapping[str, Any]) -> dict[str, Tolerance]:
    """The ``{id: [lower, upper]}`` tolerances of a stored allocation / auto-fix document."""
    return {str(pid): Tolerance(float(lower), float(upper))
            for pid, (lower, upper) in dict(result["tolerances"]).items()}


def results_to_dict(results: Sequence[StoredResult]) -> dict[str, Any]:
    """The project file's ``"results"`` section: each stored result with its inputs' hash."""
    return {"version": RESULTS_VERSION,
            "items": [{"kind": r.kind, "robot": r.robot, "inputs": r.inputs, "result": dict(r.result)}
                      for r in results]}


def results_from_dict(doc: Any, source: str = "project") -> tuple[StoredResult, ...]:
    """The stored results of a ``"results"`` section; ProjectFileError if it is malformed.

    A check's document is read back (:func:`check_from_dict`) and an allocation's
    tolerances (:func:`tolerances_of`) here, so a reader never meets a bad one later.
    """
    where = f"{source}: \"results\""
    if not isinstance(doc, dict):
        raise ProjectFileError(f"{where} must be an object")
    version = doc.get("version")
    if not isinstance(version, int) or isinstance(version, bool):
        raise ProjectFileError(f"{where}: \"version\" must be an integer")
    if version > RESULTS_VERSION:
        return ()  # written by a newer RoboTol: its results are not read, the project is
    items = doc.get("items", [])
    if not isinstance(items, list) or len(items) > MAX_ITEMS:
        raise ProjectFileError(f"{where}: \"items\" must be a list of at most {MAX_ITEMS} results")
    out = []
    for k, item in enumerate(items):
        at = f"{where}[{k}]"
        if not isinstance(item, dict):
            raise ProjectFileError(f"{at} must be an object")
        kind, robot, inputs, result = (item.get(key) for key in ("kind", "robot", "inputs", "result"))
        if kind not in KINDS:
            raise ProjectFileError(f"{at}: \"kind\" must be one of {', '.join(KINDS)}")
        if not isinstance(robot, str) or not isinstance(inputs, str) or len(inputs) > 128:
            raise ProjectFileError(f"{at}: \"robot\" and \"inputs\" must be strings")
        if not isinstance(result, dict):
            raise ProjectFileError(f"{at}: \"result\" must be an object")
        try:
            if kind == "check":
                check_from_dict(result)
            elif kind in ("allocation", "auto-fix"):
                tolerances_of(result)
                check_from_dict_like(result.get("check"))
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise ProjectFileError(f"{at}: malformed {kind} result ({type(exc).__name__}: {exc})") from None
        out.append(StoredResult(kind, robot, inputs, result))
    return tuple(out)


def check_from_dict_like(doc: Any) -> None:
    """Check the summary fields of a check document nested in another result (ValueError if bad)."""
    if doc is None:
        return
    if not isinstance(doc, dict):
        raise ValueError("\"check\" must be an object")
    for key in ("max_distance", "radius"):
        value = doc.get(key)
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
            raise ValueError(f"\"check\".\"{key}\" must be a finite number")
    if not isinstance(doc.get("poses", []), list):
        raise ValueError("\"check\".\"poses\" must be a list")


def project_and_results_from_dict(doc: Any, source: str = "project",
                                  ) -> tuple[Project, tuple[StoredResult, ...]]:
    """The project of a project document and its stored results (none in an old file)."""
    project = project_from_dict(doc, source)
    section = doc.get("results") if isinstance(doc, dict) else None
    return project, (() if section is None else results_from_dict(section, source))


def load_project_and_results(path: str | os.PathLike[str]) -> tuple[Project, tuple[StoredResult, ...]]:
    """Read a project file (or ``sample:NAME``, which has no results) with its stored results."""
    text_path = os.fspath(path)
    if text_path.startswith("sample:"):
        return load_project(text_path), ()
    try:
        doc = read_json(text_path)
    except FileNotFoundError:
        raise ProjectFileError(f"{text_path}: no such file") from None
    except OSError as exc:
        raise ProjectFileError(f"{text_path}: cannot read: {exc.strerror or exc}") from None
    except BoundedJSONError as exc:
        raise ProjectFileError(str(exc)) from None
    return project_and_results_from_dict(doc, text_path)


def save_project_with_results(project: Project, results: Sequence[StoredResult],
                              path: str | os.PathLike[str]) -> None:
    """Write ``project`` and ``results`` (atomically) to ``path``."""
    doc = project_to_dict(project)
    if results:
        doc["results"] = results_to_dict(results)
    write_json_atomic(doc, path)


def _point(values: Any) -> tuple[float, float, float]:
    x, y, z = (float(v) for v in values)
    return (x, y, z)


def _plain(value: Any) -> Any:
    """JSON form of the numpy values a robot's dict may hold."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"cannot hash a {type(value).__name__}")
