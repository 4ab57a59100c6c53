"""The exported workbook read by a second spreadsheet program: LibreOffice (headless).

LibreOffice opens the workbook, recalculates the Solver sheet's formulas and
writes every sheet as CSV; those values must equal RoboTol's (the linearised
errors of robotol.core.serial.linear_bounds.linear_bounds included). A workbook re-saved by
LibreOffice must import to the same project. The workbook carries the
Workspace and Accuracy map sheets (issue 8), whose numbers LibreOffice must
read as written. Every test runs on a workbook in degrees and on one in radians (the
project's ``display.angle_unit``, issue 17 item 2). This test needs ``soffice``
(Debian: ``apt-get install -y libreoffice-calc-nogui``) and fails, never
skips, without it.
"""

from __future__ import annotations

import csv
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from robotol.core.io.excel import export_workbook, read_workbook
from robotol.core.io.project import load_sample
from robotol.core.model import Project
from robotol.core.serial.check import check_study, combination_points
from robotol.core.serial.linear_bounds import linear_bounds
from robotol.core.workspace.search import accuracy_map, find_worst_pose

#: One worker (pytest-xdist --dist loadgroup) runs the module: its LibreOffice conversions run once.
pytestmark = pytest.mark.xdist_group("libreoffice")

CSV_FILTER = 'csv:Text - txt - csv (StarCalc):44,34,76,1,,0,false,true,false,false,false,-1'
INSTALL = "apt-get update && apt-get install -y libreoffice-calc-nogui"


def soffice() -> str:
    for name in ("soffice", "libreoffice"):
        found = shutil.which(name)
        if found:
            return found
    for candidate in ("/usr/lib/libreoffice/program/soffice", "/opt/libreoffice/program/soffice"):
        if Path(candidate).exists():
            return candidate
    pytest.fail(f"LibreOffice (soffice) is not installed; install it with: {INSTALL}")


#: LibreOffice's profile setting that makes it recalculate every formula of an .xlsx on load
#: (its default keeps the cached values RoboTol writes, which would make the comparison moot).
ALWAYS_RECALCULATE = """<?xml version="1.0" encoding="UTF-8"?>
<oor:items xmlns:oor="http://openoffice.org/2001/registry" xmlns:xs="http://www.w3.org/2001/XMLSchema"
 xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
<item oor:path="/org.openoffice.Office.Calc/Formula/Load"><prop oor:name="OOXMLRecalcMode" oor:op="fuse">
<value>0</value></prop></item>
</oor:items>
"""


def recalculating_profile(profile: Path) -> Path:
    """A fresh LibreOffice user profile that recalculates .xlsx formulas on load."""
    (profile / "user").mkdir(parents=True, exist_ok=True)
    (profile / "user" / "registrymodifications.xcu").write_text(ALWAYS_RECALCULATE, encoding="utf-8")
    return profile


def convert(book: Path | list[Path], target: str, out: Path, profile: Path) -> None:
    """Convert one workbook, or several in one LibreOffice start (each to ``out/<its stem>.*``)."""
    books = [book] if isinstance(book, Path) else book
    command = [soffice(), f"-env:UserInstallation=file://{profile}", "--headless", "--norestore",
               "--convert-to", target, "--outdir", str(out), *map(str, books)]
    done = subprocess.run(command, capture_output=True, text=True, timeout=180 * len(books), check=False)
    if done.returncode != 0:
        pytest.fail(f"soffice failed ({done.returncode}): {done.stderr or done.stdout}")


@pytest.fixture(scope="module")
def profile(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One recalculating LibreOffice profile for the module's conversions (made on first start)."""
    return recalculating_profile(tmp_path_factory.mktemp("lo-profile"))


UNITS = ("deg", "rad")


def _project_in(unit: str) -> Project:
    import dataclasses

    from robotol.core.model import DisplaySettings

    sample = load_sample("robot-a")
    # With an orientation limit (issue 19 item 3): the Requirement and Results sheets carry angles.
    sample = sample.replace_study(0, sample.main.__class__(sample.main.robot, 0.6, sample.main.poses,
                                                           max_angle=math.radians(0.08)))
    return dataclasses.replace(sample, display=DisplaySettings(unit))


@pytest.fixture(scope="module", params=UNITS)
def project(request: pytest.FixtureRequest) -> Project:
    return _project_in(request.param)


@pytest.fixture(scope="module")
def converted_books(tmp_path_factory: pytest.TempPathFactory, profile: Path) -> dict[str, dict[str, object]]:
    """Export the workbook in each angle unit, then let LibreOffice write every sheet of both as
    CSV (one start) and re-save both as .xlsx (one start)."""
    folder = tmp_path_factory.mktemp("lo")
    made: dict[str, dict[str, object]] = {}
    for unit in UNITS:
        project = _project_in(unit)
        book = folder / f"book-{unit}.xlsx"
        check = check_study(project.main, levels=2)
        workspace = find_worst_pose(project.main, samples=2000, levels=2, refine=1, max_evaluations=60)
        amap = accuracy_map(project.main, 2, 3, steps=(9, 7), q=workspace.worst_q)
        export_workbook(project, book, check=check, workspace=workspace, accuracy_map=amap,
                        combination_selection="all")
        made[unit] = {"book": book, "check": check, "workspace": workspace, "map": amap, "unit": unit,
                      "resaved": folder / "resaved" / book.name}
    books = [made[unit]["book"] for unit in UNITS]
    convert(books, CSV_FILTER, folder / "csv", profile)
    convert(books, "xlsx", folder / "resaved", profile)
    for unit in UNITS:
        sheets = {}
        for path in (folder / "csv").glob(f"book-{unit}-*.csv"):
            with path.open(encoding="utf-8", newline="") as handle:
                sheets[path.stem[len(f"book-{unit}-"):]] = list(csv.reader(handle))
        made[unit]["sheets"] = sheets
    return made


@pytest.fixture(scope="module")
def converted(converted_books: dict[str, dict[str, object]], project: Project) -> dict[str, object]:
    """The workbook of ``project``'s angle unit, its sheets as LibreOffice wrote them as CSV and
    its LibreOffice re-save."""
    return converted_books[project.display.angle_unit]


def rows_of(book: Path, sheet: str) -> list[list[object]]:
    import openpyxl

    wb = openpyxl.load_workbook(book, read_only=True)
    try:
        return [list(r) for r in wb[sheet].iter_rows(values_only=True)]
    finally:
        wb.close()


def same(ours: object, theirs: str) -> bool:
    """LibreOffice's CSV text of a cell against the value RoboTol wrote."""
    if ours is None:
        return theirs == ""
    if isinstance(ours, bool):
        return theirs.upper() == ("TRUE" if ours else "FALSE")
    if isinstance(ours, (int, float)):
        # LibreOffice's CSV writes small numbers in fixed notation with 20 decimals
        # (1.2722218725854067e-14 as 0.00000000000001272222): absolute error < 1e-20.
        return math.isclose(float(theirs), ours, rel_tol=1e-14, abs_tol=1e-20)
    return theirs == str(ours)


def test_every_sheet_is_written(converted: dict[str, object]) -> None:
    sheets = converted["sheets"]
    for name in ("Read me", "Settings", "Robot", "Requirement", "Poses", "Results", "Workspace",
                 "Accuracy map", "Combinations", "Solver"):
        assert name in sheets, f"LibreOffice wrote no CSV for sheet {name!r}: {sorted(sheets)}"


@pytest.mark.parametrize("sheet", ["Settings", "Robot", "Requirement", "Poses", "Results", "Workspace",
                                   "Accuracy map", "Combinations"])
def test_libreoffice_reads_the_same_values(converted: dict[str, object], sheet: str) -> None:
    ours = rows_of(converted["book"], sheet)
    theirs = converted["sheets"][sheet]
    assert len(theirs) == len(ours)
    for r, (a, b) in enumerate(zip(ours, theirs, strict=True), start=1):
        b = b + [""] * (len(a) - len(b))
        for c, (x, y) in enumerate(zip(a, b, strict=False), start=1):
            assert same(x, y), f"{sheet} row {r} column {c}: RoboTol wrote {x!r}, LibreOffice read {y!r}"


def test_libreoffice_reads_the_orientation_figures(converted: dict[str, object], project: Project) -> None:
    """The Requirement sheet's orientation limit and the Results sheet's max angle per pose, as
    LibreOffice reads them, are the check's (in the project's angle unit)."""
    shown = math.degrees if converted["unit"] == "deg" else float
    symbol = "°" if converted["unit"] == "deg" else "rad"
    requirement = converted["sheets"]["Requirement"]
    limit = requirement[0].index(f"orientation limit [{symbol}]")
    assert float(requirement[1][limit]) == pytest.approx(shown(project.main.max_angle), rel=1e-14)
    results = converted["sheets"]["Results"]
    largest = results[0].index(f"max angle [{symbol}]")
    outside = results[0].index("outside angle")
    check = converted["check"]
    assert [float(r[largest]) for r in results[1:]] == pytest.approx(
        [shown(p.max_angle) for p in check.poses], rel=1e-14)
    assert [int(r[outside]) for r in results[1:]] == [p.outside_angle for p in check.poses]


def test_combinations_sheet_holds_the_exact_points(converted: dict[str, object], project: Project) -> None:
    check = converted["check"]
    worst = check.worst_pose
    body = converted["sheets"]["Combinations"][2:]
    assert len(body) == 2 ** 12
    points = combination_points(project.main.robot, project.main.poses[worst], np.arange(4096), levels=2)
    px = np.array([[float(v) for v in row[13:16]] for row in body])
    assert np.allclose(px, points, rtol=1e-14, atol=1e-12)
    flags = [row[-1] == "TRUE" for row in body]
    assert sum(flags) == check.poses[worst].outside > 0


def test_accuracy_map_read_by_libreoffice_is_the_grid(converted: dict[str, object]) -> None:
    """LibreOffice's Accuracy map sheet: x values along row 2, y values down column A, the
    error grid of search.accuracy_map in the cells; the worst pose on the Workspace sheet."""
    amap = converted["map"]
    rows = converted["sheets"]["Accuracy map"]
    unit = converted["unit"]
    symbol = "°" if unit == "deg" else "rad"
    assert rows[1][0] == f"rows: q3 [{symbol}]; columns: q2 [{symbol}]; cells: error [mm]"
    xs = [float(v) for v in rows[1][1:10]]
    ys = [float(r[0]) for r in rows[2:9]]
    grid = np.array([[float(v) for v in r[1:10]] for r in rows[2:9]])
    shown = np.degrees if unit == "deg" else np.asarray
    assert np.allclose(xs, shown(amap.x_values), rtol=1e-14, atol=1e-12)
    assert np.allclose(ys, shown(amap.y_values), rtol=1e-14, atol=1e-12)
    assert np.allclose(grid, amap.error_grid, rtol=1e-14, atol=0)
    assert rows[9] == [] or not any(rows[9])  # the grid ends where the map ends
    workspace = converted["workspace"]
    summary = dict(zip(converted["sheets"]["Workspace"][1], converted["sheets"]["Workspace"][2],
                       strict=False))
    assert float(summary["max distance [mm]"]) == pytest.approx(workspace.max_distance, rel=1e-14)
    assert summary["verdict"] == "FAIL"  # r = 0.6 mm here
    # LibreOffice understood the conditional formats: it keeps both when it saves the workbook.
    import openpyxl

    ws = openpyxl.load_workbook(converted["resaved"])["Accuracy map"]
    kinds = {(r.type, str(cf.sqref)) for cf in ws.conditional_formatting for r in cf.rules}
    assert {("cellIs", "B3:J9"), ("colorScale", "B3:J9")} <= kinds


def test_solver_formulas_recalculated_by_libreoffice_equal_linear_bounds(
        converted: dict[str, object], project: Project) -> None:
    """LibreOffice's recalculation of the Solver sheet against RoboTol's own numbers: the per-axis
    errors (core.check.linear_bounds), the constraint norms (first_allocation.surrogate_worst_case,
    what allocate solves) and the objective (robotol.core.allocation.cost.tolerance_cost)."""
    from robotol.core.allocation.cost import tolerance_cost
    from robotol.core.allocation.first_allocation import surrogate_worst_case
    from robotol.core.serial.kinematics import parameter_jacobian

    sheet = converted["sheets"]["Solver"]
    labels = [row[0] if row else "" for row in sheet]
    robot = project.main.robot
    pids = [p for p in sheet[labels.index("parameter")][2:] if p]
    assert pids == list(robot.tolerances())
    n, m = len(pids), len(project.main.poses)
    # The variables in the project's angle unit, named in the unit row (the formulas convert).
    from robotol.core.model import is_angular

    unit = project.display.angle_unit
    symbols = sheet[labels.index("unit")][2:2 + n]
    variables = [float(v) for v in sheet[labels.index("half-width h (variable)")][2:2 + n]]
    for pid, symbol, h in zip(pids, symbols, variables, strict=True):
        angular = is_angular(robot, pid)
        assert symbol == (("°" if unit == "deg" else "rad") if angular else "mm"), pid
        half_width = robot.tolerance(pid).half_width
        expected = math.degrees(half_width) if angular and unit == "deg" else half_width
        assert h == pytest.approx(expected, rel=1e-14), pid
    header = labels.index("pose")
    links = robot.with_tolerances({p: (0, 0) for p in pids if p.startswith("q")})
    joints = robot.with_tolerances({p: (0, 0) for p in pids if not p.startswith("q")})
    jac = parameter_jacobian(robot, np.array(project.main.poses), pids)
    half = np.array([robot.tolerance(p).half_width for p in pids])
    is_joint = np.array([p.startswith("q") for p in pids])
    norms = [surrogate_worst_case(jac, np.where(is_joint, 0.0, half)),
             surrogate_worst_case(jac, np.where(is_joint, half, 0.0))]
    for p, q in enumerate(project.main.poses):
        bounds = [np.array(linear_bounds(r, q).per_axis) for r in (links, joints, robot)]
        for axis in range(3):
            row = sheet[header + 1 + 3 * p + axis]
            assert row[1] == "xyz"[axis]
            for g in range(3):
                assert float(row[2 + n + g]) == pytest.approx(bounds[g][axis], rel=1e-12), (p, axis, g)
        row = sheet[header + 3 * m + 3 + p]
        assert float(row[1]) == pytest.approx(norms[0][p], rel=1e-12)
        assert float(row[3]) == pytest.approx(norms[1][p], rel=1e-12)
        assert float(row[2]) == pytest.approx(0.6 * project.allocation.link_share, rel=1e-14)
    cost = float(sheet[labels.index("cost (objective)")][1])
    assert cost == pytest.approx(tolerance_cost(robot, project.allocation), rel=1e-12)


def test_workbook_resaved_by_libreoffice_imports_to_the_same_project(
        converted: dict[str, object], project: Project) -> None:
    back = read_workbook(converted["resaved"])
    assert back.name == project.name
    assert back.display == project.display
    assert back.main.radius == project.main.radius
    assert back.main.max_angle == pytest.approx(project.main.max_angle, rel=1e-14)
    assert np.allclose(back.main.poses, project.main.poses, rtol=1e-14, atol=1e-15)
    for j0, j1 in zip(project.main.robot.joints, back.main.robot.joints, strict=True):
        for name in ("theta", "d", "a", "alpha", "beta"):
            assert getattr(j1, name) == pytest.approx(getattr(j0, name), rel=1e-14, abs=1e-15)
        assert j1.tolerances.keys() == j0.tolerances.keys()
        for key, tol in j0.tolerances.items():
            assert j1.tolerances[key].lower == pytest.approx(tol.lower, rel=1e-14)
            assert j1.tolerances[key].upper == pytest.approx(tol.upper, rel=1e-14)


def test_solver_cached_values_equal_libreoffice_recalculation(converted: dict[str, object]) -> None:
    """Every formula cell carries a cached value (what previewers and data_only readers see);
    LibreOffice, made to recalculate on load, computes the same numbers."""
    import openpyxl

    from robotol.core.io.excel.solver_sheet import ROW_JACOBIAN_HEADER

    sheet = converted["sheets"]["Solver"]
    # Read-only: only the Solver sheet is parsed (not the 4,096 combinations), twice.
    formulas = openpyxl.load_workbook(converted["book"], read_only=True)
    values = openpyxl.load_workbook(converted["book"], read_only=True, data_only=True)
    checked = 0
    for row, cached_row in zip(formulas["Solver"].iter_rows(), values["Solver"].iter_rows(), strict=True):
        for cell, cached_cell in zip(row, cached_row, strict=True):
            if cell.data_type != "f":
                continue
            assert cached_cell.coordinate == cell.coordinate
            cached = cached_cell.value
            assert isinstance(cached, float), f"Solver!{cell.coordinate} has no cached value"
            theirs = float(sheet[cell.row - 1][cell.column - 1])
            assert cached == pytest.approx(theirs, rel=1e-12, abs=1e-15), cell.coordinate
            checked += 1
    formulas.close()
    values.close()
    assert checked > 3 * ROW_JACOBIAN_HEADER


def test_default_workbook_prints_as_a_handful_of_pages(tmp_path: Path, profile: Path) -> None:
    """Robot A's default workbook (worst combinations only, page setup on every sheet) prints as
    a few readable pages: before issue 18 it was 49 fragmented pages without the combinations.
    Since issue 26 every page prints at >= 85 % scale (wide tables over more pages, their key
    columns repeated), so the count is higher than the 55 %-scale print had."""
    import re

    from robotol.core.io.check_and_export import check_and_export

    book = tmp_path / "a.xlsx"
    check_and_export(load_sample("robot-a"), book)
    assert book.stat().st_size < 1_000_000
    convert(book, "pdf", tmp_path, profile)
    pages = len(re.findall(rb"/Type\s*/Page(?!s)", (tmp_path / "a.pdf").read_bytes()))
    assert 5 <= pages <= 26


def test_libreoffice_resave_of_the_default_workbook_imports_bit_exact(tmp_path: Path, profile: Path) -> None:
    """A LibreOffice re-save rewrites numbers with 15 significant digits; a cell that differs
    from the hidden exact copy only by that rounding counts as unedited, and the exact copy is
    kept as text, so the import is bit-exact (project_to_dict compared exactly)."""
    from robotol.core.io.check_and_export import check_and_export
    from robotol.core.io.project import project_to_dict

    project = load_sample("robot-a")
    book = tmp_path / "book.xlsx"
    check_and_export(project, book, levels=2)
    convert(book, "xlsx", tmp_path / "resaved", profile)
    back = read_workbook(tmp_path / "resaved" / "book.xlsx")
    assert project_to_dict(back) == project_to_dict(project)


def test_formula_saved_by_libreoffice_imports_through_its_cached_value(tmp_path: Path, profile: Path) -> None:
    """Issue 18 (two-way): ``=0.3/2`` typed in a tolerance cell and saved by a spreadsheet program
    imports as the value it computed (0.15); the same formula saved by openpyxl (no cached value)
    is refused, naming the cell."""
    import openpyxl

    from robotol.core.io.excel import WorkbookError

    project = load_sample("robot-a")
    book = tmp_path / "book.xlsx"
    export_workbook(project, book, combinations=False, solver=False)
    wb = openpyxl.load_workbook(book)
    ws = wb["Robot"]
    headers = [c.value for c in ws[1]]
    upper = headers.index("d upper [mm]") + 1
    ws.cell(2, upper).value = "=0.3/2"
    edited = tmp_path / "edited.xlsx"
    wb.save(edited)
    coordinate = ws.cell(2, upper).coordinate
    with pytest.raises(WorkbookError, match=rf"Robot!{coordinate}: holds a formula \(=0.3/2\) with no value"):
        read_workbook(edited)
    convert(edited, "xlsx", tmp_path / "resaved", profile)
    resaved = tmp_path / "resaved" / "edited.xlsx"
    assert openpyxl.load_workbook(resaved)["Robot"][coordinate].value == "=0.3/2"  # still a formula
    back = read_workbook(resaved)
    assert back.main.robot.joints[0].tolerances["d"].upper == 0.15
    before = project.main.robot.joints[0].tolerances["d"]
    assert back.main.robot.joints[0].tolerances["d"].lower == before.lower
