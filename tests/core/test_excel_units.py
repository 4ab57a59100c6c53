"""The workbook follows the project's angle unit (issue 17 item 2, "One unit system").

Every sheet writes angles and their headers in ``DisplaySettings.angle_unit`` (``[°]`` or
``[rad]``, spelled as robotol.core.units spells them), and the reader takes either unit on
any sheet. Oracles: the project's own rad values (read back to 1e-12 rad, in fact exactly),
the result documents' ``to_dict()`` values, and hand-made edits of an exported workbook.
The Solver sheet's formulas recalculated by LibreOffice in both units: test_libreoffice.py.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import openpyxl
import pytest

from robotol.core.allocation.first_allocation import allocate, autofix
from robotol.core.delta.design import design_tolerances
from robotol.core.io.excel import export_workbook, read_workbook
from robotol.core.io.project import load_sample, project_to_dict
from robotol.core.model import DisplaySettings, Project, RobotStudy, Tolerance, is_angular
from robotol.core.serial.check import check_study
from robotol.core.similarity.transfer import transfer
from robotol.core.workspace.search import accuracy_map, find_worst_pose
from tests.core.random_robots import random_robot

SYMBOL = {"deg": "°", "rad": "rad"}


def in_unit(project: Project, unit: str) -> Project:
    return dataclasses.replace(project, display=DisplaySettings(unit))


def sheet_rows(path: Path, name: str) -> list[list[object]]:
    wb = openpyxl.load_workbook(path, read_only=True)
    try:
        return [list(r) for r in wb[name].iter_rows(values_only=True)]
    finally:
        wb.close()


def shown(value: float, angular: bool, unit: str) -> float:
    return math.degrees(value) if angular and unit == "deg" else value


def rich_project() -> Project:
    """Robot A with asymmetric angle tolerances, ranges and allocation bounds, plus a random
    robot with prismatic joints (mm joint columns beside angle ones)."""
    sample = load_sample("robot-a")
    robot = sample.main.robot.with_tolerances({
        "alpha2": Tolerance(-1.3e-4, 2.1e-4), "theta3": Tolerance(-7e-5, 7e-5),
        "beta2": Tolerance(-1e-5, 3e-5)})
    other = None
    rng = np.random.default_rng(7)
    while other is None or all(j.joint_type == "revolute" for j in other.joints):
        other = random_robot(rng, 5, tolerance_names=("theta", "d", "a", "alpha", "q"))
    other = dataclasses.replace(other, name="random")
    poses = tuple(tuple(rng.uniform(-1, 1, 5)) for _ in range(3))
    allocation = dataclasses.replace(sample.allocation, weights={"q2": 2.0, "a1": 0.5},
                                     bounds={"q2": (1e-6, 1e-3), "a1": (0.001, 0.2)})
    return dataclasses.replace(sample, studies=(sample.main.with_robot(robot),
                                                RobotStudy(other, 0.5, poses)),
                               allocation=allocation)


@pytest.mark.parametrize("unit", ["deg", "rad"])
def test_project_round_trips_in_either_unit(tmp_path: Path, unit: str) -> None:
    project = in_unit(rich_project(), unit)
    path = tmp_path / "p.xlsx"
    export_workbook(project, path, combinations=False, solver=False)
    back = read_workbook(path)
    assert back.display.angle_unit == unit
    assert project_to_dict(back) == project_to_dict(project)  # bit-exact, so also to 1e-12 rad
    for s0, s1 in zip(project.studies, back.studies, strict=True):
        assert np.allclose(s1.poses, s0.poses, rtol=0, atol=1e-12)
        for j0, j1 in zip(s0.robot.joints, s1.robot.joints, strict=True):
            for name in ("theta", "alpha", "beta"):
                assert abs(getattr(j1, name) - getattr(j0, name)) <= 1e-12


@pytest.mark.parametrize("unit", ["deg", "rad"])
def test_robot_and_poses_sheets_hold_values_in_the_unit(tmp_path: Path, unit: str) -> None:
    project = in_unit(rich_project(), unit)
    path = tmp_path / "p.xlsx"
    export_workbook(project, path, combinations=False, solver=False)
    s = SYMBOL[unit]
    rows = sheet_rows(path, "Robot")
    header = rows[0]
    for expected in (f"theta [{s}]", "d [mm]", f"alpha [{s}]", f"beta [{s}]", f"qmin [{s}|mm]",
                     f"alpha lower [{s}]", f"q upper [{s}|mm]", "d lower [mm]"):
        assert expected in header
    column = {h: k for k, h in enumerate(header)}
    body = rows[1:]
    for row in body:
        study = next(st for st in project.studies if st.robot.name == row[0])
        joint = study.robot.joints[row[1] - 1]
        assert row[column[f"alpha [{s}]"]] == shown(joint.alpha, True, unit)
        assert row[column[f"theta [{s}]"]] == shown(joint.theta, True, unit)
        tol = joint.tolerances.get("q")
        if tol is not None:
            angular = joint.joint_type == "revolute"
            assert row[column[f"q lower [{s}|mm]"]] == shown(tol.lower, angular, unit)
    poses = sheet_rows(path, "Poses")
    assert poses[0][2] == f"q1 [{s}|mm]"
    first = project.studies[1]
    row = next(r for r in poses[1:] if r[0] == first.robot.name)
    for k, joint in enumerate(first.robot.joints):
        assert row[2 + k] == shown(first.poses[0][k], joint.joint_type == "revolute", unit)
    params = sheet_rows(path, "Parameters")
    assert params[0] == ["parameter", "weight c", f"tightest [{s}|mm]", f"loosest [{s}|mm]"]
    q2 = next(r for r in params[1:] if r[0] == "q2")
    assert q2[2:] == [shown(1e-6, True, unit), shown(1e-3, True, unit)]
    settings = {r[0]: r[1] for r in sheet_rows(path, "Settings")[1:]}
    assert settings["angle unit"] == unit


def every_text(path: Path) -> dict[str, list[str]]:
    """Every text cell of every sheet but the Read me, by sheet."""
    wb = openpyxl.load_workbook(path, read_only=True)
    try:
        return {name: [v for row in wb[name].iter_rows(values_only=True) for v in row if isinstance(v, str)]
                for name in wb.sheetnames if name != "Read me"}
    finally:
        wb.close()


@pytest.fixture(scope="module")
def results() -> dict[str, object]:
    """Results of robot A (check, allocation, auto-fix, workspace, accuracy map) at 2 levels."""
    project = load_sample("robot-a")
    study = project.main
    check = check_study(study, levels=2)
    workspace = find_worst_pose(study, samples=300, levels=2, refine=1, max_evaluations=20)
    return {
        "project": project, "check": check,
        "allocation": allocate(study, project.allocation, levels=2),
        "autofix": autofix(study, project.allocation, levels=2),
        "workspace": workspace,
        "map": accuracy_map(study, 2, 3, steps=(5, 4), q=workspace.worst_q),
    }


@pytest.fixture(scope="module", params=["deg", "rad"])
def full_book(request: pytest.FixtureRequest, results: dict[str, object],
              tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    unit = request.param
    path = tmp_path_factory.mktemp(unit) / "full.xlsx"
    export_workbook(in_unit(results["project"], unit), path, check=results["check"],
                    allocation=results["allocation"], autofix=results["autofix"],
                    workspace=results["workspace"], accuracy_map=results["map"])
    return path, unit


def test_every_header_and_unit_cell_names_the_project_unit(full_book: tuple[Path, str]) -> None:
    """One spelling per unit: [°] or [rad]; the other unit, and the spelling "deg", appear nowhere."""
    path, unit = full_book
    texts = every_text(path)
    assert {"Results", "Combinations", "Allocation", "Autofix", "Workspace", "Accuracy map",
            "Solver"} <= set(texts)
    other = "rad" if unit == "deg" else "°"
    for sheet, cells in texts.items():
        if sheet in ("_exact", "Settings"):  # Settings: the angle unit setting's value, "deg" or "rad"
            continue
        for text in cells:
            # The Solver sheet's Jacobian is a derivative per radian in both units (its
            # "rad per unit" row converts the variables): "J q1 [mm/rad]" is not an angle.
            text = text.replace("[mm/rad]", "(mm per radian)")
            for wrong in ("[deg", "deg]", "|deg", f"[{other}", f"{other}]"):
                assert wrong not in text, (sheet, text)
            assert text != "deg", (sheet, text)
    s = SYMBOL[unit]
    assert f"q1 [{s}|mm]" in texts["Results"]
    assert f"worst q2 [{s}|mm]" in texts["Results"]
    assert f"q1 [{s}]" in texts["Workspace"]
    assert f"rows: q3 [{s}]; columns: q2 [{s}]; cells: error [mm]" in texts["Accuracy map"]
    assert f"lower [{s}|mm]" in texts["Allocation"]
    assert any(f"[{s}|mm])" in t for t in texts["Combinations"])  # the note's pose
    if unit == "rad":
        assert "rad" in texts["Solver"]  # the unit row
    else:
        assert "°" in texts["Solver"]


def test_result_sheets_hold_the_documents_in_the_unit(full_book: tuple[Path, str],
                                                       results: dict[str, object]) -> None:
    path, unit = full_book
    project: Project = results["project"]
    robot = project.main.robot
    s = SYMBOL[unit]
    rows = sheet_rows(path, "Results")
    header = rows[0]
    doc = results["check"].to_dict()
    for k, pose in enumerate(doc["poses"]):
        row = dict(zip(header, rows[1 + k], strict=False))
        assert row[f"q1 [{s}|mm]"] == shown(pose["q"][0], True, unit)
        for pid, value in pose["worst"].items():
            assert row[f"worst {pid} [{s if is_angular(robot, pid) else 'mm'}"
                       + ("|mm]" if pid.startswith("q") else "]")] == shown(
                value, is_angular(robot, pid), unit)
    allocation = sheet_rows(path, "Allocation")
    table = {r[0]: r for r in allocation[2:] if r and r[0] in results["allocation"].tolerances}
    for pid, tol in results["allocation"].tolerances.items():
        angular = is_angular(robot, pid)
        assert table[pid][1] == shown(tol.lower, angular, unit)
        assert table[pid][2] == shown(tol.upper, angular, unit)
    steps = sheet_rows(path, "Autofix")
    last = results["autofix"].steps[-1]
    step_header = steps[1]
    body = steps[2:2 + len(results["autofix"].steps)]
    row = dict(zip(step_header, body[-1], strict=False))
    for pid, (lower, _) in last.to_dict()["tolerances"].items():
        unit_text = s if is_angular(robot, pid) else "mm"
        suffix = "|mm]" if pid.startswith("q") else "]"
        assert row[f"{pid} lower [{unit_text}{suffix}"] == shown(lower, is_angular(robot, pid), unit)
    combos = sheet_rows(path, "Combinations")
    head = combos[1]
    q2 = head.index(f"q2 [{s}]")
    pose = results["check"].worst_pose
    nominal_q2 = project.main.poses[pose][1]
    tol = robot.tolerance("q2")
    values = {row[q2] for row in combos[2:]}
    expected = {shown(nominal_q2 + tol.lower, True, unit), shown(nominal_q2 + tol.upper, True, unit)}
    assert all(min(abs(v - e) for e in expected) <= 1e-12 * max(1.0, abs(v)) for v in values)


def test_transfer_and_delta_sheets_in_radians(tmp_path: Path) -> None:
    sample = load_sample("robot-a")
    family = in_unit(load_sample("robot-family"), "rad")
    result = transfer(sample.main, family.studies[0], sample.allocation, levels=2)
    path = tmp_path / "t.xlsx"
    export_workbook(family, path, transfer=result, combinations=False, solver=False)
    rows = sheet_rows(path, "Transfer")
    assert rows[1][:3] == ["parameter", "lower [rad|mm]", "upper [rad|mm]"]
    table = {r[0]: r for r in rows[2:] if r and r[0] in result.to_dict()["tolerances"]}
    for pid, (lower, upper) in result.to_dict()["tolerances"].items():
        assert table[pid][1:3] == [lower, upper]
    assert read_workbook(path) == family

    delta = in_unit(load_sample("delta"), "rad")
    path = tmp_path / "d.xlsx"
    export_workbook(delta, path, delta_design=design_tolerances(delta.delta))
    assert read_workbook(path) == delta
    rows = {r[0]: r for r in sheet_rows(path, "Delta")[1:]}
    assert rows["theta_limits[0]"][2:] == [delta.delta.theta_limits[0], "rad"]
    geometry = {r[0]: r[1:] for r in sheet_rows(path, "Delta geometry")[2:]}
    assert geometry["motor angle theta max"] == [delta.delta.theta_limits[1], "rad"]


def _edit(path: Path, sheet: str, edit) -> None:  # type: ignore[no-untyped-def]
    wb = openpyxl.load_workbook(path)
    edit(wb[sheet])
    wb.save(path)


def test_a_sheet_edited_in_radians_imports_right(tmp_path: Path) -> None:
    """Exported in degrees, then the Robot sheet's alpha column and the Poses sheet rewritten in
    radians by hand (header and values): the import reads radians there and degrees elsewhere."""
    project = load_sample("robot-a")
    path = tmp_path / "a.xlsx"
    export_workbook(project, path, combinations=False, solver=False)

    def robot_in_rad(ws) -> None:  # type: ignore[no-untyped-def]
        headers = [c.value for c in ws[1]]
        col = headers.index("alpha [°]") + 1
        ws.cell(1, col).value = "alpha [rad]"
        for r in range(2, ws.max_row + 1):
            ws.cell(r, col).value = math.radians(ws.cell(r, col).value)
        ws.cell(3, col).value = 0.25  # joint 2: a new alpha, typed in rad

    def poses_in_rad(ws) -> None:  # type: ignore[no-untyped-def]
        for c in range(3, ws.max_column + 1):
            ws.cell(1, c).value = ws.cell(1, c).value.replace("[°|mm]", "[rad|mm]")
            for r in range(2, ws.max_row + 1):
                ws.cell(r, c).value = math.radians(ws.cell(r, c).value)

    _edit(path, "Robot", robot_in_rad)
    _edit(path, "Poses", poses_in_rad)
    back = read_workbook(path)
    for k, (j0, j1) in enumerate(zip(project.main.robot.joints, back.main.robot.joints, strict=True)):
        expected = 0.25 if k == 1 else j0.alpha
        assert abs(j1.alpha - expected) <= 1e-12
        assert j1.theta == j0.theta  # still [°], read through the exact log
        assert j1.tolerances == j0.tolerances
    assert np.allclose(back.main.poses, project.main.poses, rtol=0, atol=1e-12)


def test_a_header_changed_to_radians_reads_its_numbers_as_radians(tmp_path: Path) -> None:
    """The hidden exact copy of a degree cell is not used once its header says [rad]: the
    cell's number is then radians as the header says (90 stays 90 rad)."""
    project = load_sample("robot-a")
    path = tmp_path / "a.xlsx"
    export_workbook(project, path, combinations=False, solver=False)

    def relabel(ws) -> None:  # type: ignore[no-untyped-def]
        headers = [c.value for c in ws[1]]
        ws.cell(1, headers.index("alpha [°]") + 1).value = "alpha [rad]"

    _edit(path, "Robot", relabel)
    back = read_workbook(path)
    for j0, j1 in zip(project.main.robot.joints, back.main.robot.joints, strict=True):
        assert j1.alpha == pytest.approx(math.degrees(j0.alpha), rel=1e-14, abs=1e-14)


def test_a_radian_workbook_edited_in_degrees_imports_right(tmp_path: Path) -> None:
    """The other way: a rad workbook whose q tolerance columns the user rewrote in degrees."""
    project = in_unit(load_sample("robot-a"), "rad")
    path = tmp_path / "a.xlsx"
    export_workbook(project, path, combinations=False, solver=False)

    def in_degrees(ws) -> None:  # type: ignore[no-untyped-def]
        headers = [c.value for c in ws[1]]
        for label in ("q lower", "q upper"):
            col = headers.index(f"{label} [rad|mm]") + 1
            ws.cell(1, col).value = f"{label} [deg|mm]"  # the old spelling is read too
            for r in range(2, ws.max_row + 1):
                value = ws.cell(r, col).value
                if value is not None:
                    ws.cell(r, col).value = math.degrees(value)

    _edit(path, "Robot", in_degrees)
    back = read_workbook(path)
    assert back.display.angle_unit == "rad"
    for pid, tol in project.main.robot.tolerances().items():
        got = back.main.robot.tolerance(pid)
        assert abs(got.lower - tol.lower) <= 1e-12, pid
        assert abs(got.upper - tol.upper) <= 1e-12, pid


@pytest.mark.parametrize("unit", ["deg", "rad"])
def test_solver_sheet_imports_back_in_either_unit(tmp_path: Path, unit: str) -> None:
    """The Solver sheet's variables, written in the project's unit and edited there, import as
    half-widths in rad; its cached formula values are the same mm in both units."""
    project = in_unit(load_sample("robot-a"), unit)
    path = tmp_path / "s.xlsx"
    export_workbook(project, path, combinations=False)
    wb = openpyxl.load_workbook(path)
    ws = wb["Solver"]
    rows = {ws.cell(r, 1).value: r for r in range(1, ws.max_row + 1) if ws.cell(r, 1).value}
    pids = [ws.cell(rows["parameter"], c).value for c in range(3, ws.max_column + 1)]
    col = 3 + pids.index("q2")
    assert ws.cell(rows["unit"], col).value == SYMBOL[unit]
    ws.cell(rows["half-width h (variable)"], col).value = shown(1e-4, True, unit)
    wb.save(path)
    solved = read_workbook(path, solver=True).main.robot
    assert solved.tolerance("q2").half_width == pytest.approx(1e-4, rel=1e-14)
    for pid, tol in project.main.robot.tolerances().items():
        if pid != "q2":
            assert solved.tolerance(pid) == tol


def test_solver_sheet_cached_norms_do_not_depend_on_the_unit(tmp_path: Path) -> None:
    values = {}
    for unit in ("deg", "rad"):
        path = tmp_path / f"{unit}.xlsx"
        export_workbook(in_unit(load_sample("robot-a"), unit), path, combinations=False)
        ws = openpyxl.load_workbook(path, data_only=True)["Solver"]
        labels = [ws.cell(r, 1).value for r in range(1, ws.max_row + 1)]
        start = labels.index("cost (objective)") + 1
        values[unit] = [ws.cell(r, c).value for r in range(start, ws.max_row + 1)
                        for c in range(2, 7) if isinstance(ws.cell(r, c).value, float)]
    assert len(values["deg"]) > 20
    assert np.allclose(values["deg"], values["rad"], rtol=1e-12, atol=0)


def test_export_angle_unit_overrides_the_project(tmp_path: Path) -> None:
    path = tmp_path / "a.xlsx"
    export_workbook(load_sample("robot-a"), path, combinations=False, solver=False, angle_unit="rad")
    assert "alpha [rad]" in sheet_rows(path, "Robot")[0]
    assert read_workbook(path).display.angle_unit == "rad"
    with pytest.raises(ValueError, match="angle unit"):
        export_workbook(load_sample("robot-a"), tmp_path / "b.xlsx", angle_unit="grad")


def test_bad_angle_unit_setting_names_its_cell(tmp_path: Path) -> None:
    from robotol.core.io.excel import WorkbookError

    path = tmp_path / "a.xlsx"
    export_workbook(load_sample("robot-a"), path, combinations=False, solver=False)

    def bad(ws) -> None:  # type: ignore[no-untyped-def]
        for r in range(1, ws.max_row + 1):
            if ws.cell(r, 1).value == "angle unit":
                ws.cell(r, 2).value = "grad"

    _edit(path, "Settings", bad)
    with pytest.raises(WorkbookError, match=r"Settings!B\d+: angle unit must be deg \(or °\) or rad"):
        read_workbook(path)


@pytest.mark.parametrize(("unit", "decimals"), [("deg", 6), ("rad", 9)])
def test_angle_cells_show_their_digits_in_either_unit(tmp_path: Path, unit: str, decimals: int) -> None:
    """A joint tolerance of 2π/16000 shows about as many digits in rad (0.000392699) as in
    degrees (0.022500): radian cells get 3 more decimals; mm cells keep theirs."""
    path = tmp_path / "a.xlsx"
    export_workbook(in_unit(load_sample("robot-a"), unit), path, combinations=False)
    ws = openpyxl.load_workbook(path)["Robot"]
    headers = [c.value for c in ws[1]]
    q_upper = ws.cell(2, headers.index(f"q upper [{SYMBOL[unit]}|mm]") + 1)
    assert q_upper.number_format == "0." + "0" * decimals
    assert ws.cell(2, headers.index("d upper [mm]") + 1).number_format == "0.0000"
    solver = openpyxl.load_workbook(path)["Solver"]
    row = next(r for r in range(1, solver.max_row + 1)
               if solver.cell(r, 1).value == "half-width h (variable)")
    pids = [solver.cell(10, c).value for c in range(1, solver.max_column + 1)]
    assert solver.cell(row, pids.index("q1") + 1).number_format == "0." + "0" * decimals
    assert solver.cell(row, pids.index("d1") + 1).number_format == "0.000000"
