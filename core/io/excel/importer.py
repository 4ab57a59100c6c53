"""Read a project back from an ``.xlsx`` workbook (any program's, by header name).

Columns are found by their header text in any order; extra columns and
sheets are ignored; the unit in each header (``[°]``/``[deg]``/``[rad]``,
``[mm]``/``[m]``, ``[°|mm]`` or ``[rad|mm]`` for joint variables) converts the
values to RoboTol's mm and rad, so any sheet may be edited in either angle unit.
The Settings sheet's ``angle unit`` becomes the project's display unit. Numbers
stored as text are accepted, with a decimal point or a decimal comma (``"0,15"``).

Safety: the file's size is checked before it is opened; the workbook is
read with openpyxl's read-only parser (defusedxml guards the XML), without
macros (a workbook carrying a VBA project is refused) and without external
links; no formula is evaluated: a formula in a cell RoboTol reads is an error
naming the cell. Any error refuses the whole workbook with
:class:`robotol.core.io.excel.schema.WorkbookError` naming the sheet, the cell and the
problem; nothing is returned half-read. The cells are read by
:mod:`robotol.core.io.excel.reader`, the sheets by :mod:`robotol.core.io.excel.read_robots`,
:mod:`robotol.core.io.excel.read_settings` and :mod:`robotol.core.io.excel.solver_sheet`.
"""

from __future__ import annotations

import os
import re
import stat
import zipfile
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from robotol.core.io.excel.laws import merge_laws
from robotol.core.io.excel.openpyxl_internals import failed_part, failure_words, load_values_twin
from robotol.core.io.excel.read_chain import ChainRows, read_chain_robot_sheet
from robotol.core.io.excel.read_robots import (
    RequirementRow,
    RobotRows,
    read_frames_sheet,
    read_poses_sheet,
    read_requirement_sheet,
    read_robot_sheet,
)
from robotol.core.io.excel.read_settings import (
    read_delta_sheet,
    read_parameter_settings_sheet,
    read_settings_sheet,
    statistics_of,
)
from robotol.core.io.excel.reader import IMPORT_TIME_LIMIT, ReadAborted, WorkbookReader
from robotol.core.io.excel.schema import (
    CHAIN_ROBOT,
    DEFAULT_MAX_BYTES,
    DELTA,
    FRAMES,
    PARAMETER_SETTINGS,
    POSES,
    REQUIREMENT,
    ROBOT,
    SETTINGS,
    SOLVER,
    WorkbookError,
)
from robotol.core.io.excel.solver_sheet import PREFER, read_solver_sheet, solver_conflicts, solver_tolerances
from robotol.core.model import (
    AllocationSettings,
    CheckSettings,
    DisplaySettings,
    Project,
    RobotStudy,
    SerialRobot,
)
from robotol.core.progress import Cancelled, ProgressCallback, report
from robotol.core.serial.chain import ChainRobot

if TYPE_CHECKING:
    from openpyxl.workbook.workbook import Workbook

_T = TypeVar("_T")

#: Uncompressed bytes of all the parts of a workbook RoboTol reads (robot A's full
#: 48 MB workbook with every combination unpacks to about 600 MB).
MAX_UNPACKED_BYTES = 1024 * 2**20
#: A part that inflates more than this many times its compressed size is a zip bomb
#: (spreadsheet XML compresses 5–30 times; a bomb compresses 1000 times).
MAX_PACKING_RATIO = 200
#: Parts smaller than this (unpacked) are not held to the ratio.
RATIO_EXEMPT_BYTES = 2**20
#: Parts of one workbook (RoboTol's own have about 40; Excel's rarely 200).
MAX_PARTS = 500
#: Unpacked bytes of the shared strings, which openpyxl parses whole when the workbook opens
#: (4 MiB, about 80,000 texts, take a few seconds and 40 MB): Excel keeps each distinct text
#: once, so real tables are far smaller.
MAX_SHARED_STRINGS_BYTES = 4 * 2**20
#: Unpacked bytes of every part but the worksheets (styles, themes, the workbook, pictures…):
#: these are read whole when the workbook opens; worksheets are streamed, and only the few
#: sheets RoboTol imports are read at all.
MAX_EAGER_BYTES = 64 * 2**20
_OLE2_MAGIC = b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1"
_READ_CHUNK = 2**20


def check_workbook_file(path: Path, max_bytes: int = DEFAULT_MAX_BYTES) -> None:
    """Refuse a file before it is parsed.

    Missing, not a regular file, too large, an old ``.xls``, not a complete zip package, a
    zip bomb (declared or actual sizes), or with macros: each is a :class:`WorkbookError`
    naming the file. Every part is inflated once, in chunks and with a cap, so a part that
    lies about its size is caught without ever holding it in memory.
    """
    try:
        info = path.stat()
    except FileNotFoundError:
        raise WorkbookError(f"{path}: no such file") from None
    except OSError as exc:
        raise WorkbookError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if not stat.S_ISREG(info.st_mode):
        raise WorkbookError(f"{path}: not a regular file")
    if info.st_size > max_bytes:
        raise WorkbookError(f"{path}: {info.st_size / 1e6:.1f} MB is larger than the "
                            f"{max_bytes / 1e6:.0f} MB RoboTol imports; remove the combinations "
                            "sheets or export without them")
    with open(path, "rb") as handle:
        magic = handle.read(len(_OLE2_MAGIC))
    if magic == _OLE2_MAGIC:
        raise WorkbookError(f"{path}: an old Excel .xls (or encrypted) workbook; save it as .xlsx "
                            "first")
    if not zipfile.is_zipfile(path):
        kind = "damaged or truncated" if magic.startswith(b"PK") else "not an Excel .xlsx workbook:"
        raise WorkbookError(f"{path}: {kind} (not a complete zip package)")
    member: zipfile.ZipInfo | None = None
    try:
        with zipfile.ZipFile(path) as package:
            members = package.infolist()
            _check_sizes(path, members)
            for member in members:
                if not _is_worksheet(member.filename):  # read whole at opening: inflated now
                    _inflate_with_cap(path, package, member)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, EOFError, zlib.error,
            NotImplementedError, RuntimeError) as exc:
        part = f" (part {member.filename})" if member is not None else ""
        raise WorkbookError(f"{path}: damaged workbook{part}: the zip package cannot be unpacked "
                            f"({exc})") from None
    names = [m.filename.lower() for m in members]
    if any(n.endswith("vbaproject.bin") for n in names):
        raise WorkbookError(f"{path}: the workbook contains macros (a VBA project); RoboTol never runs "
                            "or keeps macros: save a copy as .xlsx (without macros) and import that")
    if "[content_types].xml" not in names or not any(n.startswith("xl/workbook") for n in names):
        raise WorkbookError(f"{path}: not an Excel workbook (no xl/workbook part)")


def _check_sizes(path: Path, members: list[zipfile.ZipInfo]) -> None:
    """The declared sizes: parts, the total, the parts read whole, each large part's packing ratio.

    zipfile never inflates a part beyond its declared size, so these bound what openpyxl reads.
    """
    if len(members) > MAX_PARTS:
        raise WorkbookError(f"{path}: {len(members):,} parts in the package, more than the "
                            f"{MAX_PARTS:,} a workbook RoboTol reads may have")
    strings = sum(m.file_size for m in members if m.filename.lower().endswith("sharedstrings.xml"))
    if strings > MAX_SHARED_STRINGS_BYTES:
        raise WorkbookError(f"{path}: the shared text table (xl/sharedStrings.xml) unpacks to "
                            f"{strings / 1e6:,.0f} MB, more than the "
                            f"{MAX_SHARED_STRINGS_BYTES / 1e6:,.0f} MB RoboTol reads")
    eager = sum(m.file_size for m in members if not _is_worksheet(m.filename))
    if eager > MAX_EAGER_BYTES:
        raise WorkbookError(f"{path}: the parts other than worksheets unpack to {eager / 1e6:,.0f} "
                            f"MB, more than the {MAX_EAGER_BYTES / 1e6:,.0f} MB RoboTol reads")
    total = sum(m.file_size for m in members)
    if total > MAX_UNPACKED_BYTES:
        raise WorkbookError(f"{path}: unpacks to {total / 1e6:,.0f} MB, more than the "
                            f"{MAX_UNPACKED_BYTES / 1e6:,.0f} MB RoboTol reads (a zip bomb?)")
    for member in members:
        ratio = member.file_size / max(member.compress_size, 1)
        if member.file_size > RATIO_EXEMPT_BYTES and ratio > MAX_PACKING_RATIO:
            raise WorkbookError(f"{path}: part {member.filename} inflates {ratio:,.0f} times "
                                f"(at most {MAX_PACKING_RATIO} for a workbook): a zip bomb")


def _is_worksheet(name: str) -> bool:
    """True for a worksheet part (streamed by openpyxl, and read only if RoboTol imports its sheet)."""
    return name.startswith("xl/worksheets/") and name.endswith(".xml")


def _inflate_with_cap(path: Path, package: zipfile.ZipFile, member: zipfile.ZipInfo) -> None:
    """Inflate one part in chunks; refuse it once it exceeds its declared size."""
    seen = 0
    with package.open(member) as stream:
        while chunk := stream.read(_READ_CHUNK):
            seen += len(chunk)
            if seen > member.file_size:
                raise WorkbookError(f"{path}: part {member.filename} is larger than it declares "
                                    "(a damaged or hostile file)")


#: (read the Solver sheet, round its values, where the robot and the changes are appended).
# (with the Solver sheet, round, which side wins a conflict, out: [(robot, changes)])
_SolverRequest = tuple[bool, bool, str | None, list[tuple[str, tuple[str, ...]]]]


@dataclass(frozen=True)
class SolverImport:
    """A project read with the Solver sheet's answer, and what that answer changed.

    Attributes
    ----------
    project : Project
    robot : str
        The robot whose tolerances were taken from the Solver sheet.
    changes : tuple of str
        One line per changed tolerance (``d1: ±0.15 mm -> ±0.1 mm (grid 0.01 mm)``).
    """

    project: Project
    robot: str
    changes: tuple[str, ...]


def read_solver_workbook(
    path: str | os.PathLike[str], *, round_values: bool = False, max_bytes: int = DEFAULT_MAX_BYTES,
    time_limit: float = IMPORT_TIME_LIMIT, progress: ProgressCallback | None = None,
    prefer: str | None = None,
) -> SolverImport:
    """Read a workbook with the Solver sheet's variable cells as the named robot's tolerances.

    ``round_values`` rounds those that differ from the project's toward tighter onto the
    project's encoder counts, ISO grades or link grid
    (:func:`robotol.core.io.excel.solver_sheet.solver_tolerances`). A tolerance sheet edited
    since export that disagrees with the Solver sheet is a conflict
    (:func:`robotol.core.io.excel.solver_sheet.solver_conflicts`): without ``prefer``
    (``"solver"`` or ``"sheet"``: which side wins) that raises :class:`WorkbookError` naming
    every conflict cell by cell.
    """
    found: list[tuple[str, tuple[str, ...]]] = []
    project = _read_file(path, (True, round_values, prefer, found), max_bytes, time_limit, progress)
    return SolverImport(project, *found[0])


def read_workbook(
    path: str | os.PathLike[str], *, solver: bool = False, max_bytes: int = DEFAULT_MAX_BYTES,
    time_limit: float = IMPORT_TIME_LIMIT, progress: ProgressCallback | None = None,
) -> Project:
    """Read a project from a workbook written by RoboTol or any spreadsheet program.

    Parameters
    ----------
    path : path-like
        An ``.xlsx`` file (not larger than ``max_bytes``).
    solver : bool
        Also read the Solver sheet's variable cells (the half-widths Excel Solver
        found) as tolerances of the robot it names (an asymmetric one keeps its shape;
        :func:`read_solver_workbook` also reports the changes and can round).
    max_bytes : int
        Larger files are refused before they are read.
    time_limit : float
        Seconds the reading may take before it is refused.
    progress : callable, optional
        ``progress(done, total) -> bool`` while the rows are read; False cancels
        (:class:`robotol.core.progress.Cancelled`).

    Returns
    -------
    Project
        A new project; nothing else is changed.

    Raises
    ------
    WorkbookError
        Naming the file, the sheet and cell (``Robot!E5``) and the problem.
    """
    return _read_file(path, (solver, False, "solver", []), max_bytes, time_limit, progress)


def _read_file(path: str | os.PathLike[str], solver: _SolverRequest,
               max_bytes: int, time_limit: float, progress: ProgressCallback | None) -> Project:
    from openpyxl import load_workbook

    file = Path(path)
    check_workbook_file(file, max_bytes)
    # openpyxl keeps the zip open while a read-only workbook is read, and leaves it open when it
    # fails: the handle is ours, so it is closed whatever happens.
    with open(file, "rb") as handle, open(file, "rb") as cached_handle:
        try:
            wb = load_workbook(handle, read_only=True, data_only=False, keep_vba=False, keep_links=False)
            # The values a spreadsheet program saved for formula cells (a second, lazy reader).
            cached = load_values_twin(cached_handle, wb)  # the shared strings parsed once
        except Exception as exc:  # noqa: BLE001 - openpyxl raises many kinds on a damaged file
            raise WorkbookError(_damaged(file, "cannot open the workbook", exc)) from None
        reader = WorkbookReader(wb, str(file), time_limit=time_limit, progress=progress, cached=cached)
        try:
            project = _read_project(reader, solver)
        except ReadAborted:
            reader.raise_if_errors()
            raise WorkbookError(f"{file}: cannot import") from None  # pragma: no cover
        except (WorkbookError, Cancelled):
            raise
        except Exception as exc:  # noqa: BLE001 - openpyxl parses lazily: a damaged part fails here
            raise WorkbookError(_damaged(file, "damaged workbook", exc)) from None
        finally:
            wb.close()
            cached.close()
    report(progress, 1, 1)
    return project


def _damaged(file: Path, head: str, exc: BaseException) -> str:
    """One line naming the file, the part openpyxl failed in (when its frames show it) and why."""
    try:
        with zipfile.ZipFile(file) as package:
            names = package.namelist()
    except (OSError, zipfile.BadZipFile):
        names = []
    part = failed_part(exc, names)
    where = f" (part {part}{_sheet_of(file, part)})" if part else ""
    return f"{file}: {head}{where}: {failure_words(exc)}"[:500]


def _sheet_of(file: Path, part: str) -> str:
    """``, sheet 'Poses'`` for a worksheet part whose sheet the workbook names, else ""."""
    if not part.startswith("xl/worksheets/"):
        return ""
    try:
        import defusedxml.ElementTree as SafeET  # type: ignore[import-untyped]

        with zipfile.ZipFile(file) as package:
            rels = SafeET.fromstring(package.read("xl/_rels/workbook.xml.rels"))
            book = SafeET.fromstring(package.read("xl/workbook.xml"))
        targets = {r.get("Id"): (r.get("Target") or "").lstrip("/").removeprefix("xl/")
                   for r in rels}
        for sheet in book.iter("{http://schemas.openxmlformats.org/spreadsheetml/2006/main}sheet"):
            rid = sheet.get("{http://schemas.openxmlformats.org/officeDocument/2006/relationships}id")
            if "xl/" + targets.get(rid, "") == part:
                return f", sheet {sheet.get('name')!r}"
    except Exception:  # noqa: BLE001 - a best-effort name in an error message
        return ""
    return ""


def _solver_base(wb: Workbook, robot: str) -> dict[str, tuple[float, float]] | None:
    """What the Solver sheet and the tolerance sheet held at export (None: no record of it)."""
    import json

    from robotol.core.io.excel.merge import SOLVER_BASE_PROPERTY

    for prop in getattr(wb, "custom_doc_props", ()):
        if getattr(prop, "name", None) == SOLVER_BASE_PROPERTY and isinstance(prop.value, str):
            try:
                doc = json.loads(prop.value)
                if doc.get("robot") != robot:
                    return None
                return {str(pid): (float(v[0]), float(v[1])) for pid, v in doc["h"].items()}
            except (ValueError, TypeError, KeyError, IndexError, AttributeError):
                return None
    return None


def _each_sheet(reader: WorkbookReader, failed: set[str], sheet: str, read: Callable[[], _T],
                default: _T) -> _T:
    """``read()`` of one sheet with its own list of problems.

    A sheet with problems gives ``default`` (and is noted in ``failed``) so the next sheets are
    still read, and every problem of the workbook is listed at once, sheet by sheet (issue 26).
    """
    earlier, reader.errors = reader.errors, []
    try:
        return read()
    except (WorkbookError, ReadAborted):
        if not reader.errors:
            raise
        failed.add(sheet)
        return default
    finally:
        reader.errors = earlier + reader.errors


def _pose_cells(reader: WorkbookReader) -> None:
    """The Poses sheet's own cell problems (non-numbers), when the robots could not be read."""
    table = reader.table(POSES, ["robot"], required_sheet=False)
    if table is None:
        return
    for _, row in table.rows:
        for label in table.columns:
            if re.fullmatch(r"q\d+", label):
                reader.number(table.cell(row, label), label)


def _read_project(reader: WorkbookReader, solver: _SolverRequest) -> Project:
    """Every sheet read back into one project; raises :class:`WorkbookError` listing the problems.

    The problems of every sheet are listed at once.
    """
    reader.read_exact()
    failed: set[str] = set()
    settings: dict[str, Any] = _each_sheet(reader, failed, SETTINGS, lambda: read_settings_sheet(reader), {})
    # A delta-only workbook has no serial sheets (Robot, Requirement, Poses).
    chained = reader.has_sheet(CHAIN_ROBOT)
    serial = (reader.has_sheet(ROBOT) or reader.has_sheet(REQUIREMENT) or chained
              or not reader.has_sheet(DELTA))
    # A workbook of chain robots only needs no Robot sheet.
    robot_rows: dict[str, RobotRows] = {}
    if serial and (reader.has_sheet(ROBOT) or not chained):
        robot_rows = _each_sheet(reader, failed, ROBOT, lambda: read_robot_sheet(reader), {})
    chain_rows: dict[str, ChainRows] = {}
    if chained:
        chain_rows = _each_sheet(reader, failed, CHAIN_ROBOT, lambda: read_chain_robot_sheet(reader), {})
    requirements: dict[str, RequirementRow] = {}
    if serial:
        requirements = _each_sheet(reader, failed, REQUIREMENT, lambda: read_requirement_sheet(reader), {})
    frames: dict[tuple[str, str], tuple[tuple[float, ...], ...]] = _each_sheet(
        reader, failed, FRAMES, lambda: read_frames_sheet(reader), {})
    robots_read = not failed & {ROBOT, CHAIN_ROBOT, REQUIREMENT, FRAMES}
    listed = len(reader.errors)
    if robots_read:
        for name, entry in chain_rows.items():
            if name in robot_rows:
                reader.error(f"{CHAIN_ROBOT}!A{entry.first_row}",
                             f"robot {name!r} is on both the {ROBOT} and the {CHAIN_ROBOT} sheet; keep one")
        sheets: tuple[tuple[str, Mapping[str, RobotRows | ChainRows]], ...] = (
            (ROBOT, robot_rows), (CHAIN_ROBOT, chain_rows))
        for sheet, rows in sheets:
            for name, rows_of in rows.items():
                if name not in requirements:
                    reader.error(f"{sheet}!A{rows_of.first_row}",
                                 f"robot {name!r} has no row on the {REQUIREMENT} sheet (its radius r)")
        for name, req in requirements.items():
            if name not in robot_rows and name not in chain_rows:
                where = f"the {ROBOT} sheet" + (f" or the {CHAIN_ROBOT} sheet" if chained else "")
                reader.error(f"{REQUIREMENT}!A{req.row}", f"robot {name!r} has no joints on {where}")
    robots: dict[str, SerialRobot] = {}
    robots_read = robots_read and len(reader.errors) == listed  # the sheets agree on the robots
    for name, req in requirements.items() if robots_read else ():
        base_frame, flange_frame = frames.get((name, "base")), frames.get((name, "flange"))
        try:
            if name in chain_rows:
                links = chain_rows[name].joints
                robots[name] = ChainRobot(name=name, joints=tuple(links[k] for k in sorted(links)),
                                          tool=req.tool, base=base_frame, flange=flange_frame)
                continue
            joints = robot_rows[name].joints
            robots[name] = SerialRobot(
                name=name, joints=tuple(joints[k] for k in sorted(joints)), convention=req.convention,  # type: ignore[arg-type]
                tool=req.tool, base=base_frame, flange=flange_frame)
        except ValueError as exc:
            reader.error(f"{REQUIREMENT}!A{req.row}", str(exc))
    if robots_read and len(robots) == len(requirements):
        poses: dict[str, list[tuple[float, ...]]] = _each_sheet(
            reader, failed, POSES, lambda: read_poses_sheet(reader, robots), {})
    else:  # the robots are not known: still name the Poses sheet's bad cells
        _each_sheet(reader, failed, POSES, lambda: _pose_cells(reader), None)
        poses = {}
    studies = []
    for name, robot in robots.items():
        try:
            studies.append(RobotStudy(robot, requirements[name].radius, tuple(poses.get(name, [])),
                                      requirements[name].max_angle))
        except ValueError as exc:
            req = requirements[name]
            at_radius = "radius" in str(exc) and req.radius_where
            at_limit = "max_angle" in str(exc) and req.max_angle_where
            where = (req.radius_where if at_radius else req.max_angle_where if at_limit
                     else f"{REQUIREMENT}!A{req.row}")
            reader.error(where, str(exc))
    main_robot = studies[0].robot if studies else None
    no_settings: tuple[dict[str, float], dict[str, tuple[float, float]]] = ({}, {})
    weights, bounds = _each_sheet(reader, failed, PARAMETER_SETTINGS,
                                  lambda: read_parameter_settings_sheet(reader, main_robot), no_settings)
    delta_doc = _each_sheet(reader, failed, DELTA, lambda: read_delta_sheet(reader), None)
    delta = None
    if delta_doc is not None:
        from robotol.core.delta import DeltaRobot

        try:
            delta = DeltaRobot.from_dict(delta_doc)
        except (ValueError, TypeError, KeyError) as exc:
            reader.error(DELTA, f"the delta robot is not valid: {exc}")
    reader.raise_if_errors()
    allocation_args = {k.split(".", 1)[1]: v for k, v in settings.items() if k.startswith("allocation.")}
    try:
        allocation = AllocationSettings(weights=weights, bounds=bounds, **allocation_args)
    except ValueError as exc:
        reader.error(SETTINGS, str(exc))
        allocation = AllocationSettings()
    with_solver, round_values, prefer, found = solver
    display = DisplaySettings(angle_unit=settings.get("display.angle_unit", "deg"))
    if with_solver:
        solver_cells: dict[str, str] = {}
        nothing: tuple[str | None, dict[str, float]] = (None, {})
        robot_name, halves = _each_sheet(reader, failed, SOLVER,
                                         lambda: read_solver_sheet(reader, solver_cells), nothing)
        index = next((k for k, s in enumerate(studies) if s.robot.name == robot_name), 0 if studies else -1)
        if SOLVER in failed or reader.errors:
            pass  # listed with the others; no conflict is judged on a workbook with problems
        elif index < 0:
            reader.error(SOLVER, "the workbook has no serial robot for the Solver result")
        else:
            robot = studies[index].robot
            base = _solver_base(reader.wb, robot.name)
            sheet_cells = {pid: where for (name, pid), where in reader.tolerance_cells.items()
                           if name == robot.name}
            conflicts = solver_conflicts(robot, halves, base, sheet_cells=sheet_cells,
                                         solver_cells=solver_cells)
            if conflicts and prefer not in PREFER:
                raise WorkbookError(
                    f"{reader.source}: the Solver sheet and the tolerance sheet disagree on "
                    f"{len(conflicts)} tolerance(s) edited since export: "
                    + "; ".join(c.text(robot, display.angle_unit) for c in conflicts)
                    + "; say which wins (--prefer solver or --prefer sheet); nothing was written")
            try:
                tolerances, changes = solver_tolerances(robot, halves, allocation, round_values=round_values,
                                                        angle_unit=display.angle_unit, conflicts=conflicts,
                                                        prefer=prefer)
                studies[index] = studies[index].with_robot(robot.with_tolerances(tolerances))
                found.append((robot.name, tuple(changes)))
            except ValueError as exc:
                reader.error(SOLVER, str(exc))
    reader.raise_if_errors()
    try:
        check = CheckSettings(levels=settings.get("check.levels", 3),
                              max_combinations=settings.get("check.max_combinations", 200_000_000))
    except ValueError as exc:
        reader.error(SETTINGS, str(exc))
        check = CheckSettings()
    overrides = merge_laws(reader, [*(e.laws for e in robot_rows.values()),
                                    *(e.laws for e in chain_rows.values())])
    reader.raise_if_errors()
    try:
        statistics = replace(statistics_of(settings), parameters=overrides)
        return Project(name=settings["name"], studies=tuple(studies), check=check, allocation=allocation,
                       delta=delta, notes=settings["notes"], display=display,
                       statistics=statistics)
    except ValueError as exc:
        raise WorkbookError(f"{reader.source}: {exc}") from None
