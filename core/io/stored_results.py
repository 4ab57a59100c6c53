"""The latest results saved with a project: the optional ``"results"`` section of a project file.

A project file may carry, beside the project, the results the window last showed::

    "results": {"version": 1, "items": [
        {"kind": "check", "robot": "robot-a", "inputs": "<sha256>", "result": {...}},
        {"kind": "allocation" | "auto-fix", "robot": ..., "inputs": ..., "result": {...}},
        {"kind": "delta", "robot": "", "inputs": ..., "result": {...}},
        {"kind": "transfer", "robot": "<sample>", "inputs": ..., "result": {...}},
        {"kind": "workspace", "robot": ..., "inputs": ..., "result": {...}}]}

``result`` is the result's own ``to_dict()`` (the CLI's JSON; a check's poses also keep
``worst_index`` and, with an orientation limit, ``worst_angle_index``; a check stored before
orientation limits existed reads back as position only), ``inputs`` the :func:`inputs_hash`
of the project parts it was computed from, so a reader can tell whether it still describes
the project. Old files have no such section; readers that do not know it
(:func:`~robotol.core.io.project.load_project`, older RoboTols) ignore it, and an item of a
kind this reader does not know (a newer file's) is skipped. :func:`results_from_dict` and
:func:`load_project_and_results` are total: any malformed section raises
:class:`~robotol.core.io.project.ProjectFileError`.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, TypeVar, overload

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

if TYPE_CHECKING:
    from robotol.core.delta import DeltaRobot
    from robotol.core.serial.check import CheckResult
    from robotol.core.similarity.transfer import FamilyResult, TransferResult
    from robotol.core.similarity.working import AutofixRecord, IntermediateRobot, ScalingRow, TransferWorking
    from robotol.core.workspace.search import AccuracyMap, WorkspaceResult

RESULTS_VERSION = 1
_Number = TypeVar("_Number", int, float)
#: Kinds of stored result.
KINDS = ("check", "allocation", "auto-fix", "delta", "transfer", "workspace", "monte-carlo")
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
            return inputs_hash(self.kind, project, self.robot, self.result) == self.inputs
        except (ValueError, KeyError, TypeError):
            return False


def inputs_hash(kind: str, project: Project, robot: str, result: Mapping[str, Any] | None = None) -> str:
    """SHA-256 (hex) of the parts of ``project`` a result of ``kind`` for ``robot`` depends on.

    A check depends on the robot's study and the check's levels; an allocation or
    auto-fix on the study and the check and allocation settings; a delta design on
    the delta robot; a transfer on every study (the sample first), the allocation
    settings and the check's levels; a workspace search on the study, the check's
    levels and budget and the search's poses and seed, read from its ``result``
    document. Raises ValueError when the project has no such robot.
    """
    if kind == "delta":
        if project.delta is None:
            raise ValueError("the project has no delta robot")
        return delta_inputs_hash(project.delta)
    if kind == "transfer":
        if not project.studies or project.studies[0].robot.name != robot:
            raise ValueError(f"the project's sample robot is not {robot!r}")
        return transfer_inputs_hash(project.studies, project.allocation, project.check.levels)
    study = next((s for s in project.studies if s.robot.name == robot), None)
    if study is None:
        raise ValueError(f"the project has no robot {robot!r}")
    if kind == "check":
        return check_inputs_hash(study, project.check.levels)
    if kind == "monte-carlo":
        if result is None:
            raise ValueError("a Monte Carlo check's inputs hash needs its result (its settings)")
        return monte_carlo_inputs_hash(study, result["settings"])
    if kind == "workspace":
        if result is None:
            raise ValueError("a workspace search's inputs hash needs its result (poses screened, seed)")
        search = result["workspace"]
        return workspace_inputs_hash(study, project.check, int(search["screened"]), search["seed"])
    return tolerance_inputs_hash(study, project.allocation, project.check)


def check_inputs_hash(study: RobotStudy, levels: int) -> str:
    """:func:`inputs_hash` of a check of ``study`` at ``levels``."""
    return _digest({"study": _study_to_dict(study), "levels": int(levels)})


def tolerance_inputs_hash(study: RobotStudy, allocation: AllocationSettings, check: CheckSettings) -> str:
    """:func:`inputs_hash` of an allocation or auto-fix of ``study``."""
    return _digest({"study": _study_to_dict(study), "allocation": _allocation_to_dict(allocation),
                    "check": {"levels": check.levels, "max_combinations": check.max_combinations}})


def delta_inputs_hash(delta: DeltaRobot) -> str:
    """:func:`inputs_hash` of a design of the delta robot ``delta``."""
    return _digest({"delta": delta.to_dict()})


def transfer_inputs_hash(studies: Sequence[RobotStudy], allocation: AllocationSettings, levels: int) -> str:
    """:func:`inputs_hash` of a transfer of ``studies[0]`` to ``studies[1:]`` (what the transfer reads)."""
    return _digest({"studies": [_study_to_dict(s) for s in studies],
                    "allocation": _allocation_to_dict(allocation), "levels": int(levels)})


def workspace_inputs_hash(study: RobotStudy, check: CheckSettings, samples: int, seed: int | None) -> str:
    """:func:`inputs_hash` of a workspace search of ``study``.

    It covers the robot, its joint ranges, r, the poses and the orientation limit, the
    check's levels and budget, the ``samples`` poses screened and the ``seed``.
    """
    return _digest({"study": _study_to_dict(study), "levels": check.levels,
                    "max_combinations": check.max_combinations, "samples": int(samples),
                    "seed": None if seed is None else int(seed)})


def monte_carlo_inputs_hash(study: RobotStudy, settings: object) -> str:
    """:func:`inputs_hash` of a Monte Carlo check of ``study`` with ``settings``.

    It covers the robot, its poses, r and the orientation limit, and the distribution,
    samples per pose and seed. ``settings`` is the ``"settings"`` object of a
    :meth:`~robotol.core.serial.monte_carlo_study.MonteCarloStudy.to_dict` document
    (TypeError if it is not a mapping).
    """
    if not isinstance(settings, Mapping):
        raise TypeError(f"a Monte Carlo check's settings must be an object, got {type(settings).__name__}")
    return _digest({"study": _study_to_dict(study),
                    "settings": {key: settings.get(key) for key in ("distribution", "samples", "seed")}})


def _digest(inputs: object) -> str:
    text = json.dumps(inputs, sort_keys=True, allow_nan=False, default=_plain)
    return hashlib.sha256(text.encode()).hexdigest()


def check_to_dict(check: CheckResult) -> dict[str, object]:
    """A CheckResult's ``to_dict()`` with each pose's ``worst_index`` (so it can be read back)."""
    doc = check.to_dict()
    entries = [pose.to_dict() for pose in check.poses]  # what ``doc["poses"]`` holds
    for entry, pose in zip(entries, check.poses, strict=True):
        entry["worst_index"] = int(pose.worst_index)
        if pose.worst_angle_index is not None:
            entry["worst_angle_index"] = int(pose.worst_angle_index)
    doc["poses"] = entries
    return doc


def check_from_dict(doc: Mapping[str, Any]) -> CheckResult:
    """The :class:`~robotol.core.serial.check.CheckResult` of :func:`check_to_dict` (without distances)."""
    from robotol.core.serial.check import CheckResult, PoseCheck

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


def _optional_number(value: object, key: str) -> float | None:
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


def results_to_dict(results: Sequence[StoredResult]) -> dict[str, object]:
    """The project file's ``"results"`` section: each stored result with its inputs' hash."""
    return {"version": RESULTS_VERSION,
            "items": [{"kind": r.kind, "robot": r.robot, "inputs": r.inputs, "result": dict(r.result)}
                      for r in results]}


def results_from_dict(doc: object, source: str = "project") -> tuple[StoredResult, ...]:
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
        if isinstance(kind, str) and kind and kind not in KINDS:
            continue  # a kind of a newer RoboTol: skipped, the rest is read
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
                check_allocation_document(result, kind)
            elif kind == "transfer":
                transfer_from_dict(result)
            elif kind == "workspace":
                workspace_from_dict(result)
            elif kind == "monte-carlo":
                from robotol.core.serial.monte_carlo_study import monte_carlo_study_from_dict

                monte_carlo_study_from_dict(result)
        except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
            raise ProjectFileError(f"{at}: malformed {kind} result ({type(exc).__name__}: {exc})") from None
        out.append(StoredResult(kind, robot, inputs, result))
    return tuple(out)


def check_from_dict_like(doc: object) -> None:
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


#: What a reader of a stored allocation or auto-fix (the allocation panel, the report) takes
#: from it, by key: "number" a finite number, "count" an integer >= 0, "flag" a boolean,
#: "text" a string, "texts" a list of strings; a "?" suffix allows null or a missing key.
_CHECK_SUMMARY = {"robot": "text", "radius": "number", "levels": "count", "passed": "flag",
                  "max_distance": "number", "parameters": "texts"}
_POSE_SUMMARY = {"max_distance": "number", "outside": "count"}
_ALLOCATION_FIELDS = {"cost": "number", "groups": "object?"}
_GROUP_FIELDS = {"parameters": "texts", "share": "number", "max_distance": "number",
                 "factor": "number", "solver": "object", "rounding": "object?", "notes": "texts?"}
_SOLVER_FIELDS = {"success": "flag", "nit": "count"}
_AUTOFIX_FIELDS = {"passed": "flag", "cost_before": "number", "cost_after": "number",
                   "message": "text?", "steps": "list"}
_STEP_FIELDS = {"index": "count", "action": "text", "changed": "texts", "max_distance": "number",
                "outside": "count", "passed": "flag", "cost": "number?", "note": "text?",
                "tolerances": "object"}


def check_allocation_document(result: Mapping[str, object], kind: str) -> None:
    """Check every field a reader takes from a stored allocation / auto-fix (ValueError naming it).

    The loader calls it, so a document it accepts can be shown: a number is a finite number,
    a count an integer, a flag a boolean, text a string, whatever the file said.
    """
    check = result.get("check")
    if not isinstance(check, dict):
        raise ValueError("\"check\" must be an object (the exact check of the allocated tolerances)")
    _check_fields(check, _CHECK_SUMMARY, "check")
    poses = check.get("poses")
    if not isinstance(poses, list):
        raise ValueError("\"check\".\"poses\" must be a list")
    for k, pose in enumerate(poses):
        _check_fields(pose, _POSE_SUMMARY, f"check.poses[{k}]")
    check_from_dict(check)
    if kind == "allocation":
        _check_fields(result, _ALLOCATION_FIELDS, "allocation")
        groups = result.get("groups") or {}
        for name, group in (groups.items() if isinstance(groups, dict) else ()):  # checked: an object
            _check_fields(group, _GROUP_FIELDS, f"groups.{name}")
            _check_fields(group["solver"], _SOLVER_FIELDS, f"groups.{name}.solver")
    else:
        _check_fields(result, _AUTOFIX_FIELDS, "auto-fix")
        steps = result["steps"]
        for k, step in enumerate(steps if isinstance(steps, list) else ()):  # checked: a list
            _check_fields(step, _STEP_FIELDS, f"steps[{k}]")
            tolerances_of(step)


def _check_fields(doc: object, fields: Mapping[str, str], where: str) -> None:
    if not isinstance(doc, dict):
        raise ValueError(f"\"{where}\" must be an object")
    for key, kind in fields.items():
        value = doc.get(key)
        if kind.endswith("?"):
            if value is None:
                continue
            kind = kind[:-1]
        if not _is_kind(value, kind):
            shown = json.dumps(value)[:40] if key in doc else "missing"
            raise ValueError(f"\"{where}.{key}\" must be {_KIND_WORDS[kind]}, got {shown}")


_KIND_WORDS = {"number": "a finite number", "count": "a whole number >= 0", "flag": "true or false",
               "text": "text", "texts": "a list of texts", "object": "an object", "list": "a list"}


def _is_kind(value: object, kind: str) -> bool:
    if kind == "flag":
        return isinstance(value, bool)
    if isinstance(value, bool):
        return False
    if kind == "number":
        return isinstance(value, (int, float)) and math.isfinite(value)
    if kind == "count":
        return isinstance(value, int) and value >= 0
    if kind == "text":
        return isinstance(value, str)
    if kind == "texts":
        return isinstance(value, list) and all(isinstance(v, str) for v in value)
    if kind == "object":
        return isinstance(value, dict)
    return isinstance(value, list)


def project_and_results_from_dict(doc: object, source: str = "project",
                                  ) -> tuple[Project, tuple[StoredResult, ...]]:
    """The project of a project document and its stored results (none in an old file)."""
    project = project_from_dict(doc, source)
    section = doc.get("results") if isinstance(doc, dict) else None
    return project, (() if section is None else results_from_dict(section, source))


#: The project file's optional top-level list of the typed texts the project could not take
#: (a spreadsheet saves half-finished work too; the window shows them pink again on reopening).
INVALID_CELLS_KEY = "invalid_cells"


@dataclass(frozen=True)
class ProjectFile:
    """What a project file holds: the project, its stored results, and its invalid cells' texts.

    ``invalid_cells`` is the file's ``"invalid_cells"`` list as written (each entry a
    JSON object: ``sheet``, ``robot``, ``row``, ``column``, ``text``, ``message``); the
    window validates each entry as it restores it, so a malformed one is skipped, never fatal.
    """

    project: Project
    results: tuple[StoredResult, ...] = ()
    invalid_cells: tuple[Mapping[str, object], ...] = ()


def load_project_and_results(path: str | os.PathLike[str]) -> tuple[Project, tuple[StoredResult, ...]]:
    """Read a project file (or ``sample:NAME``, which has no results) with its stored results."""
    loaded = load_project_file(path)
    return loaded.project, loaded.results


def load_project_file(path: str | os.PathLike[str]) -> ProjectFile:
    """Read a project file (or ``sample:NAME``): the project, its results and its invalid cells."""
    text_path = os.fspath(path)
    if text_path.startswith("sample:"):
        return ProjectFile(load_project(text_path))
    try:
        doc = read_json(text_path)
    except FileNotFoundError:
        raise ProjectFileError(f"{text_path}: no such file") from None
    except OSError as exc:
        raise ProjectFileError(f"{text_path}: cannot read: {exc.strerror or exc}") from None
    except BoundedJSONError as exc:
        raise ProjectFileError(str(exc)) from None
    project, results = project_and_results_from_dict(doc, text_path)
    cells = doc.get(INVALID_CELLS_KEY) if isinstance(doc, dict) else None
    entries = tuple(e for e in cells if isinstance(e, dict)) if isinstance(cells, list) else ()
    return ProjectFile(project, results, entries)


def save_project_with_results(project: Project, results: Sequence[StoredResult],
                              path: str | os.PathLike[str],
                              invalid_cells: Sequence[Mapping[str, object]] = ()) -> None:
    """Write ``project``, ``results`` and the texts of ``invalid_cells`` (atomically) to ``path``.

    The invalid cells' texts go to the optional ``"invalid_cells"`` list (see :class:`ProjectFile`);
    a reader that does not know it ignores it and gets the project as its valid values stand.
    """
    doc = project_to_dict(project)
    if results:
        doc["results"] = results_to_dict(results)
    if invalid_cells:
        doc[INVALID_CELLS_KEY] = [dict(entry) for entry in invalid_cells]
    write_json_atomic(doc, path)


# ---- Transfer and workspace results (what the Transfer and Workspace tabs redraw)


def transfer_to_dict(family: FamilyResult) -> dict[str, object]:
    """A FamilyResult's ``to_dict()``, each target's study and check in full.

    Each robot's entry also holds its study (final tolerances, r, survey poses) and its
    check's ``worst_index``, so :func:`transfer_from_dict` can read it back.
    """
    doc = family.to_dict()
    entries = [result.to_dict() for result in family.results]  # what ``doc["robots"]`` holds
    for entry, result in zip(entries, family.results, strict=True):
        entry["check"] = check_to_dict(result.check)
        entry["study"] = _study_to_dict(result.study)
    doc["robots"] = entries
    return json_safe(doc)


def transfer_from_dict(doc: Mapping[str, Any]) -> FamilyResult:
    """The :class:`~robotol.core.similarity.transfer.FamilyResult` of :func:`transfer_to_dict`'s document.

    Each target's working, checks, study and summary row come back as the Transfer
    tab shows them; the auto-fix's own steps (``TransferResult.autofix``) do not (None:
    the working's auto-fix record keeps what it changed). Raises KeyError, TypeError or
    ValueError on a malformed document.
    """
    from robotol.core.similarity.transfer import FamilyResult

    robots = doc["robots"]
    summary = doc["summary"]
    if not isinstance(robots, list) or not isinstance(summary, list) or len(summary) != len(robots):
        raise ValueError("\"robots\" and \"summary\" must be lists of the same length")
    results = tuple(_transfer_result_from_dict(entry, f"robots[{k}]") for k, entry in enumerate(robots))
    return FamilyResult(sample=str(doc["sample"]), results=results,
                        summary=tuple(_summary_row(row) for row in summary))


def transfer_working_from_dict(doc: Mapping[str, Any]) -> TransferWorking:
    """The :class:`~robotol.core.similarity.working.TransferWorking` of its ``to_dict()``."""
    from robotol.core.similarity.working import COST_MODEL, FirstApproximation, TransferWorking

    sample, target, first = dict(doc["sample"]), dict(doc["target"]), dict(doc["first_approximation"])
    inter = doc["intermediate"]
    return TransferWorking(
        problem=int(doc["problem"]), sample=str(sample["name"]), sample_radius=float(sample["radius"]),
        sample_tolerances=_tolerance_map(sample["tolerances"]), target=str(target["name"]),
        target_radius=float(target["radius"]), similar=_flag(doc["similar"]), k=_number(doc["k"]),
        kr=_number(doc["kr"]), ratios={str(p): _number(v) for p, v in dict(doc["ratios"]).items()},
        differences=tuple(str(d) for d in doc["differences"]), rtol=float(doc["rtol"]),
        m=_optional(doc["m"], float), i1=_optional(doc["i1"], int), i2=_optional(doc["i2"], int),
        factor=_number(doc["factor"]), joint_rule=str(doc["joint_rule"]), levels=int(doc["levels"]),
        poses_from=str(doc["poses_from"]),
        intermediate=None if inter is None else _intermediate_from_dict(dict(inter)),
        rows=tuple(_scaling_row(row) for row in doc["rows"]),
        first_approximation=FirstApproximation(_tolerance_map(first["tolerances"]),
                                               check_from_dict(first["check"])),
        autofix=_autofix_record(dict(doc["autofix"])),
        failing_poses=tuple(int(p) for p in doc["failing_poses"]), verdict=str(doc["verdict"]),
        cost=_number(doc["cost"]), cost_model=str(doc.get("cost_model", COST_MODEL)))


def workspace_to_dict(study: RobotStudy, result: WorkspaceResult, amap: AccuracyMap | None = None,
                      ) -> dict[str, object]:
    """The study searched, the WorkspaceResult's and the AccuracyMap's (or None) ``to_dict()``.

    The search's worst pose is stored in full, as a check's pose is.
    """
    search = result.to_dict()
    search["worst"] = {**result.worst.to_dict(), "worst_index": int(result.worst.worst_index),
                       "split": [int(n) for n in result.worst.split]}
    return json_safe({"study": _study_to_dict(study), "workspace": search,
                      "accuracy_map": None if amap is None else amap.to_dict()})


def workspace_from_dict(doc: Mapping[str, Any]) -> tuple[RobotStudy, WorkspaceResult, AccuracyMap | None]:
    """``(study, WorkspaceResult, AccuracyMap or None)`` of :func:`workspace_to_dict`'s document.

    Raises KeyError, TypeError or ValueError on a malformed document.
    """
    from robotol.core.io.project import _study_from_dict
    from robotol.core.workspace.search import WorkspaceCandidate, WorkspaceResult

    study = _study_from_dict(doc["study"], "\"study\"")
    search = dict(doc["workspace"])
    radius, levels = float(search["radius"]), int(search["levels"])
    worst = check_from_dict({"robot": str(search["robot"]), "radius": radius, "levels": levels,
                             "poses": [search["worst"]]}).poses[0]
    split_a, split_b = (int(n) for n in search["worst"].get("split", (1, 1)))
    worst = replace(worst, split=(split_a, split_b))
    if len(worst.q) != study.robot.dof:
        raise ValueError(f"the worst pose has {len(worst.q)} joint values, the robot {study.robot.dof}")
    seed = search["seed"]
    result = WorkspaceResult(
        robot=str(search["robot"]), radius=radius, levels=levels, worst=worst,
        screened=int(search["screened"]), exceeding=int(search["exceeding"]),
        exceeding_worst_case=int(search["exceeding_worst_case"]), bound=str(search["bound"]),
        max_bound=_number(search["max_bound"]),
        candidates=tuple(WorkspaceCandidate(q=tuple(float(v) for v in c["q"]), bound=_number(c["bound"]),
                                            max_distance=_number(c["max_distance"]), origin=str(c["origin"]))
                         for c in search["candidates"]),
        evaluations=int(search["evaluations"]), seed=None if seed is None else int(seed))
    amap = doc.get("accuracy_map")
    return study, result, None if amap is None else accuracy_map_from_dict(dict(amap))


def accuracy_map_from_dict(doc: Mapping[str, Any]) -> AccuracyMap:
    """The :class:`~workspace.search.AccuracyMap` of its ``to_dict()`` (ValueError if malformed)."""
    import numpy as np

    from robotol.core.workspace.search import AccuracyMap

    x = np.array(doc["x_values"], dtype=float)
    y = np.array(doc["y_values"], dtype=float)
    grid = np.array(doc["error_grid"], dtype=float)
    if x.ndim != 1 or y.ndim != 1 or grid.shape != (y.size, x.size):
        raise ValueError(f"the error grid must be {y.size} × {x.size} values")
    joint_x, joint_y = int(doc["joint_x"]), int(doc["joint_y"])
    if joint_x < 1 or joint_y < 1:
        raise ValueError("the map's joints are numbered from 1")
    unit_x, unit_y = (str(u) for u in doc["units"])
    return AccuracyMap(joint_x=joint_x, joint_y=joint_y, x_values=x, y_values=y, error_grid=grid,
                       radius=float(doc["radius"]), bound=str(doc["bound"]),
                       fixed_q=tuple(float(v) for v in doc["fixed_q"]), samples=int(doc["samples"]),
                       units=(unit_x, unit_y), robot=str(doc.get("robot", "")))


@overload
def json_safe(value: dict[str, object]) -> dict[str, object]: ...


@overload
def json_safe(value: object) -> object: ...


def json_safe(value: object) -> object:
    """``value`` with every non-finite float (a NaN cost, an infinite bound) as None (JSON has none).

    A dict comes back as a dict (with the same keys), a list or tuple as a list.
    """
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _transfer_result_from_dict(doc: Mapping[str, Any], where: str) -> TransferResult:
    from robotol.core.io.project import _study_from_dict
    from robotol.core.similarity.classification import Classification
    from robotol.core.similarity.transfer import TransferResult

    study = _study_from_dict(doc["study"], f"{where}.study")
    working = transfer_working_from_dict(dict(doc["working"]))
    if study.robot.name != str(doc["name"]):
        raise ValueError(f"{where}: the study is of robot {study.robot.name!r}, not {doc['name']!r}")
    classification = Classification(similar=working.similar, k=working.k, ratios=working.ratios,
                                    differences=working.differences, rtol=working.rtol)
    return TransferResult(robot=study.robot, study=study, problem=int(doc["problem"]),
                          classification=classification, working=working,
                          first_check=working.first_approximation.check,
                          check=check_from_dict(doc["check"]), autofix=None, cost=_number(doc["cost"]))


def _summary_row(row: Any) -> Mapping[str, object]:
    """One family summary row: numbers (None: NaN) where the Transfer tab formats numbers."""
    from types import MappingProxyType

    out = dict(row)
    for key in ("radius", "k", "kr", "max_distance", "cost"):
        if key in out:
            out[key] = _number(out[key])
    for key in ("robot", "verdict"):
        out[key] = str(out.get(key, ""))
    out["problem"] = int(out["problem"])
    out["passed"] = _flag(out.get("passed", False))
    return MappingProxyType(out)


def _intermediate_from_dict(doc: dict[str, Any]) -> IntermediateRobot:
    from robotol.core.similarity.working import IntermediateRobot, RadiusSearch

    search = None
    if "radius_found" in doc:
        search = RadiusSearch(found=_number(doc["radius_found"]), chosen=_number(doc["radius_chosen"]),
                              step=float(doc["radius_step"]), levels=int(doc["radius_levels"]),
                              per_pose=tuple(_number(v) for v in doc["radius_per_pose"]))
    return IntermediateRobot(name=str(doc["name"]), robot=str(doc["robot"]), radius=_number(doc["radius"]),
                             rows=tuple(_scaling_row(row) for row in doc["rows"]),
                             tolerances=_tolerance_map(doc["tolerances"]),
                             check=check_from_dict(doc["check"]), radius_search=search)


def _scaling_row(doc: Any) -> ScalingRow:
    from robotol.core.similarity.working import ScalingRow

    before, after = _tolerance(doc["from"]), _tolerance(doc["to"])
    if before is None or after is None:
        raise ValueError(f"scaling row {doc['parameter']!r}: \"from\" and \"to\" must be [lower, upper]")
    return ScalingRow(parameter=str(doc["parameter"]), before=before, factor=_number(doc["factor"]),
                      after=after, rule=str(doc["rule"]))


def _autofix_record(doc: dict[str, Any]) -> AutofixRecord:
    from robotol.core.similarity.working import AutofixRecord, ToleranceChange

    return AutofixRecord(
        needed=_flag(doc["needed"]), applied=_flag(doc["applied"]), steps=int(doc.get("steps", 0)),
        changed=tuple(ToleranceChange(str(c["parameter"]), _tolerance(c["before"]), _tolerance(c["after"]))
                      for c in doc.get("changed", ())),
        cost_before=_optional(doc.get("cost_before"), float),
        cost_after=_optional(doc.get("cost_after"), float), message=str(doc.get("message", "")))


def _tolerance_map(doc: Any) -> dict[str, Tolerance]:
    return {str(pid): Tolerance(float(lower), float(upper)) for pid, (lower, upper) in dict(doc).items()}


def _tolerance(pair: Any) -> Tolerance | None:
    if pair is None:
        return None
    lower, upper = pair
    return Tolerance(float(lower), float(upper))


def _number(value: object) -> float:
    """A stored float; None (what :func:`json_safe` made of a NaN or infinity) reads as NaN."""
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"expected a number, got {str(value)[:40]}")
    return float(value)


def _optional(value: object, kind: Callable[[float], _Number]) -> _Number | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"expected a number or null, got {str(value)[:40]}")
    return kind(value)


def _flag(value: object) -> bool:
    if not isinstance(value, bool):
        raise TypeError(f"expected true or false, got {str(value)[:40]}")
    return value


def _point(values: Any) -> tuple[float, float, float]:
    x, y, z = (float(v) for v in values)
    return (x, y, z)


def _plain(value: object) -> object:
    """JSON form of the numpy values a robot's dict may hold."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"cannot hash a {type(value).__name__}")
