"""Excel round trip (issue 7): export, import by header name, errors naming the cell, safety."""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robotol.core import Cancelled
from robotol.core.io.excel import EXCEL_MAX_ROWS, WorkbookError, export_workbook, read_workbook
from robotol.core.io.excel.importer import check_workbook_file
from robotol.core.io.excel.solver_sheet import ROW_COST, ROW_JACOBIAN_HEADER, ROW_PARAMETER, ROW_VARIABLE
from robotol.core.io.project import load_sample
from robotol.core.limits import MAX_COMBINATION_BUDGET
from robotol.core.model import (
    AllocationSettings,
    CheckSettings,
    DHJoint,
    Project,
    RobotStudy,
    SerialRobot,
    Tolerance,
)
from robotol.core.serial.check import check_study, combination_points
from robotol.core.serial.kinematics import parameter_jacobian, tool_position
from robotol.core.serial.linear_bounds import linear_bounds

openpyxl = pytest.importorskip("openpyxl")  # a hard dependency; this never skips in practice


@pytest.fixture(scope="module")
def robot_a() -> Project:
    return load_sample("robot-a")


@pytest.fixture(scope="module")
def small() -> Project:
    """Robot A with tolerances on d1, a2, q3, q5 only (3^4 = 81 combinations per pose)."""
    project = load_sample("robot-a")
    robot = project.main.robot.with_tolerances(
        {"d1": (-0.15, 0.15), "a2": (-0.1, 0.2), "q3": (-0.000393, 0.000393), "q5": (-0.0003, 0.0003)},
        clear=True)
    return project.replace_study(0, project.main.with_robot(robot))


def cells(path: Path, sheet: str) -> list[list[object]]:
    wb = openpyxl.load_workbook(path, read_only=True)
    try:
        return [list(r) for r in wb[sheet].iter_rows(values_only=True)]
    finally:
        wb.close()


def edit(path: Path, out: Path, sheet: str, coordinate: str, value: object) -> Path:
    """A copy of the workbook with one cell changed (through openpyxl's normal mode)."""
    wb = openpyxl.load_workbook(path)
    wb[sheet][coordinate].value = value
    wb.save(out)
    return out


# ---- Round trip


def test_openpyxl_parses_with_defusedxml() -> None:
    assert openpyxl.DEFUSEDXML is True


def test_round_trip_of_the_samples_is_exact(tmp_path: Path, robot_a: Project) -> None:
    for name in ("robot-a", "puma560"):
        project = load_sample(name)
        path = tmp_path / f"{name}.xlsx"
        export_workbook(project, path, combinations=False)
        back = read_workbook(path)
        assert back == project
        assert back.main.robot.joints[0].alpha == project.main.robot.joints[0].alpha  # bit for bit


def test_export_shows_degrees_and_units_in_headers(tmp_path: Path, robot_a: Project) -> None:
    path = tmp_path / "a.xlsx"
    export_workbook(robot_a, path, combinations=False)
    rows = cells(path, "Robot")
    header = rows[0]
    for expected in ("theta [°]", "d [mm]", "a [mm]", "alpha [°]", "beta [°]", "qmin [°|mm]",
                     "d lower [mm]", "q upper [°|mm]"):
        assert expected in header
    alpha = header.index("alpha [°]")
    assert rows[1][alpha] == pytest.approx(90.0, abs=1e-12)  # Table 1: alpha1 = +90 deg
    q_upper = header.index("q upper [°|mm]")
    assert rows[1][q_upper] == pytest.approx(math.degrees(0.000393), rel=1e-15)
    assert "radius r [mm]" in cells(path, "Requirement")[0]


def test_import_converts_by_the_header_unit(tmp_path: Path, robot_a: Project) -> None:
    """A column relabelled [rad] / [m] with values in that unit gives the same robot."""
    path = tmp_path / "a.xlsx"
    export_workbook(robot_a, path, combinations=False)
    wb = openpyxl.load_workbook(path)
    ws = wb["Robot"]
    header = [c.value for c in ws[1]]
    col_alpha = header.index("alpha [°]") + 1
    col_d = header.index("d [mm]") + 1
    ws.cell(1, col_alpha).value = "alpha [rad]"
    ws.cell(1, col_d).value = "d [m]"
    for r, joint in enumerate(robot_a.main.robot.joints, start=2):
        ws.cell(r, col_alpha).value = joint.alpha
        ws.cell(r, col_d).value = joint.d / 1000.0
    wb.save(tmp_path / "b.xlsx")
    back = read_workbook(tmp_path / "b.xlsx")
    # (openpyxl's normal mode, used here to edit, keeps 16 significant digits)
    for j0, j1 in zip(robot_a.main.robot.joints, back.main.robot.joints, strict=True):
        assert j1.alpha == pytest.approx(j0.alpha, rel=1e-15, abs=1e-300)
        assert j1.d == pytest.approx(j0.d, rel=1e-15, abs=1e-12)


_names = st.text(st.characters(codec="utf-8", exclude_categories=("Cc", "Cs", "Zl", "Zp")),
                 min_size=1, max_size=12).filter(lambda s: s.strip() == s and s.strip())
_angles = st.floats(-2 * math.pi, 2 * math.pi, allow_nan=False, allow_infinity=False)
_lengths = st.floats(-2000, 2000, allow_nan=False, allow_infinity=False)


@st.composite
def _tolerance(draw: st.DrawFn, scale: float) -> Tolerance:
    lo = draw(st.floats(-scale, 0, allow_nan=False))
    hi = draw(st.floats(0, scale, allow_nan=False))
    return Tolerance(lo, hi)


@st.composite
def _joint(draw: st.DrawFn) -> DHJoint:
    kind = draw(st.sampled_from(["revolute", "prismatic"]))
    tols = {}
    for name in draw(st.sets(st.sampled_from(["theta", "d", "a", "alpha", "beta", "q"]))):
        angular = name in ("theta", "alpha", "beta") or (name == "q" and kind == "revolute")
        tols[name] = draw(_tolerance(0.01 if angular else 0.5))
    qlim = None
    if kind == "prismatic" or draw(st.booleans()):
        lo = draw(_lengths if kind == "prismatic" else _angles)
        hi = draw(_lengths if kind == "prismatic" else _angles)
        qlim = (min(lo, hi), max(lo, hi))
    return DHJoint(theta=draw(_angles), d=draw(_lengths), a=draw(_lengths), alpha=draw(_angles),
                   beta=draw(_angles), joint_type=kind, qlim=qlim, tolerances=tols)


@st.composite
def _study(draw: st.DrawFn, name: str) -> RobotStudy:
    joints = draw(st.lists(_joint(), min_size=1, max_size=7))
    frames = {}
    for frame in ("base", "flange"):
        if draw(st.booleans()):
            frames[frame] = tuple(tuple(draw(_lengths) for _ in range(4)) for _ in range(4))
    robot = SerialRobot(name, tuple(joints), convention=draw(st.sampled_from(["standard", "modified"])),
                        tool=tuple(draw(_lengths) for _ in range(3)), **frames)
    poses = []
    for _ in range(draw(st.integers(0, 3))):
        poses.append(tuple(draw(_angles if j.joint_type == "revolute" else _lengths) for j in joints))
    return RobotStudy(robot, draw(st.floats(1e-3, 10, allow_nan=False)), tuple(poses))


@st.composite
def projects(draw: st.DrawFn) -> Project:
    names = draw(st.lists(_names, min_size=1, max_size=3, unique_by=str))
    studies = tuple(draw(_study(n)) for n in names)
    pids = draw(st.sets(st.sampled_from(["d1", "a1", "q1", "alpha1", "theta1"]), max_size=3))
    main = studies[0].robot
    allocation = AllocationSettings(
        link_share=draw(st.floats(0.01, 0.99)), cost_exponent=draw(st.floats(0, 2)),
        weights={p: draw(st.floats(0.1, 10)) for p in pids},
        bounds={p: (draw(st.floats(1e-6, 1e-3)), draw(st.floats(1e-3, 1))) for p in pids if main.dof >= 1},
        encoder_counts=tuple(draw(st.lists(st.integers(1, 10**7), max_size=3))),
        link_grid=draw(st.none() | st.floats(1e-4, 1)), iso_grades=draw(st.booleans()),
        divisions=draw(st.integers(3, 100)))
    return Project(name=draw(_names), studies=studies,
                   check=CheckSettings(levels=draw(st.integers(2, 5)),
                                       max_combinations=draw(st.integers(1, MAX_COMBINATION_BUDGET))),
                   allocation=allocation, notes=draw(st.just("") | _names))


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                 HealthCheck.too_slow])
@given(project=projects())
def test_round_trip_property_exact_floats(tmp_path: Path, project: Project) -> None:
    path = tmp_path / "p.xlsx"
    export_workbook(project, path, combinations=False, solver=False)
    assert read_workbook(path) == project


def test_formula_like_text_stays_text(tmp_path: Path, small: Project) -> None:
    names = ["=HYPERLINK(\"http://x\")", "+1+2", "-3", "@SUM(A1)"]
    studies = [RobotStudy(small.main.robot.__class__(n, small.main.robot.joints), 1.0,
                          small.main.poses[:1]) for n in names]
    project = Project(name="=1+1", studies=tuple(studies), notes="=cmd|' /C calc'!A0")
    path = tmp_path / "f.xlsx"
    export_workbook(project, path, combinations=False)
    with zipfile.ZipFile(path) as package:
        sheets = [n for n in package.namelist() if n.startswith("xl/worksheets/sheet")]
        xml = "".join(package.read(n).decode() for n in sheets if "sheet" in n)
    # The only formulas are the Solver sheet's own; none of them holds the text written.
    import re

    formulas = re.findall(r"<f>(.*?)</f>", xml)
    assert formulas
    assert not [f for f in formulas if "HYPERLINK" in f or "SUM(A1)" in f or "calc" in f]
    assert "<t>=HYPERLINK(\"http://x\")</t>" in xml  # an inline string instead
    wb = openpyxl.load_workbook(path)
    for ws in wb.worksheets:
        if ws.title == "Solver":
            continue
        for row in ws.iter_rows():
            for cell in row:
                assert cell.data_type != "f", f"{ws.title}!{cell.coordinate} is a formula"
    robot_sheet = wb["Requirement"]
    assert [robot_sheet.cell(r, 1).value for r in range(2, 6)] == names
    assert all(robot_sheet.cell(r, 1).quotePrefix for r in range(2, 6))
    back = read_workbook(path)
    assert back.name == "=1+1"
    assert back.notes == project.notes
    assert [s.robot.name for s in back.studies] == names


# ---- Import of other programs' workbooks


def _xlsxwriter_book(path: Path, decimal_comma: bool = False) -> None:
    """Robot A's table written by xlsxwriter: other column order, text numbers, extra sheets."""
    import xlsxwriter

    project = load_sample("robot-a")
    robot = project.main.robot
    book = xlsxwriter.Workbook(str(path))
    book.add_worksheet("Notes").write(0, 0, "an extra sheet RoboTol ignores")
    ws = book.add_worksheet("robot")  # sheet names match case-insensitively
    ws.write_row(0, 0, ["RoboTol import test"])  # a title above the header
    header = ["comment", "alpha [rad]", "a [m]", "d [mm]", "joint", "robot", "type",
              "d lower [mm]", "d upper [mm]", "a lower [mm]", "a upper [mm]", "q lower [rad|mm]",
              "q upper [rad|mm]"]
    ws.write_row(1, 0, header)
    for r, joint in enumerate(robot.joints, start=2):
        def txt(v: float) -> str:
            return repr(v).replace(".", ",") if decimal_comma else repr(v)
        tol = {n: joint.tolerances.get(n) for n in ("d", "a", "q")}
        row = ["x", joint.alpha, txt(joint.a / 1000.0), txt(joint.d), r - 1, "robot-a", "revolute"]
        for n in ("d", "a", "q"):
            row += [txt(tol[n].lower), txt(tol[n].upper)] if tol[n] else [None, None]
        ws.write_row(r, 0, row, None)
        for c, v in enumerate(row):
            if isinstance(v, str):
                ws.write_string(r, c, v)
    req = book.add_worksheet("Requirement")
    req.write_row(0, 0, ["radius r [mm]", "robot"])
    req.write_row(1, 0, [1.0, "robot-a"])
    poses = book.add_worksheet("Poses")
    poses.write_row(0, 0, ["robot", "pose"] + [f"q{i} [rad]" for i in range(1, 7)])
    for k, q in enumerate(project.main.poses, start=1):
        poses.write_row(k, 0, ["robot-a", k, *q])
    settings_ws = book.add_worksheet("Settings")
    settings_ws.write_row(0, 0, ["setting", "value"])
    settings_ws.write_row(1, 0, ["project name", "from xlsxwriter"])
    book.close()


@pytest.mark.parametrize("decimal_comma", [False, True])
def test_import_of_an_xlsxwriter_workbook(tmp_path: Path, decimal_comma: bool) -> None:
    path = tmp_path / "x.xlsx"
    _xlsxwriter_book(path, decimal_comma)
    project = read_workbook(path)
    sample = load_sample("robot-a")
    assert project.name == "from xlsxwriter"
    # xlsxwriter keeps 16 significant digits for numbers; text numbers are exact.
    assert np.allclose(project.main.poses, sample.main.poses, rtol=1e-15, atol=0)
    for j0, j1 in zip(sample.main.robot.joints, project.main.robot.joints, strict=True):
        assert j1.alpha == pytest.approx(j0.alpha, rel=1e-15, abs=1e-300)
        assert j1.d == j0.d
        assert j1.a == pytest.approx(j0.a, rel=1e-15)
        assert dict(j1.tolerances) == dict(j0.tolerances)


# ---- Errors name the sheet, the cell and the problem; nothing is returned


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory, robot_a: Project) -> Path:
    path = tmp_path_factory.mktemp("wb") / "a.xlsx"
    export_workbook(robot_a, path, combinations=False)
    return path


def _column(path: Path, sheet: str, header: str) -> str:
    from openpyxl.utils import get_column_letter

    return get_column_letter(cells(path, sheet)[0].index(header) + 1)


@pytest.mark.parametrize(("sheet", "header", "row", "value", "message"), [
    ("Robot", "d [mm]", 5, "abc", r"Robot!{c}5: d must be a number, got 'abc'"),
    ("Robot", "d [mm]", 5, "=1+2", r"Robot!{c}5: holds a formula \(=1\+2\)"),
    ("Robot", "type", 3, "rotary", r"Robot!{c}3: joint type must be one of revolute, prismatic"),
    ("Robot", "d lower [mm]", 2, 0.5, r"Robot!{c}2:\w+2: robot 'robot-a' joint 1: d tolerance lower "
                                      r"deviation 0.5 exceeds upper"),
    ("Robot", "alpha [°]", 1, "alpha [grad]", r"Robot!{c}1: header 'alpha \[grad\]' unknown"),
    ("Requirement", "radius r [mm]", 2, -1, r"Requirement!{c}2: .*radius must be > 0"),
    ("Poses", "q3 [°|mm]", 4, "1.2.3", r"Poses!{c}4: q3 must be a number, got '1.2.3'"),
    ("Settings", "value", 5, "many", r"Settings!{c}5: check levels must be a number, got 'many'"),
])
def test_errors_name_sheet_cell_and_problem(tmp_path: Path, exported: Path, sheet: str, header: str,
                                            row: int, value: object, message: str) -> None:
    column = _column(exported, sheet, header)
    bad = edit(exported, tmp_path / "bad.xlsx", sheet, f"{column}{row}", value)
    with pytest.raises(WorkbookError, match=message.format(c=column)):
        read_workbook(bad)


def test_several_errors_are_listed_together(tmp_path: Path, exported: Path) -> None:
    wb = openpyxl.load_workbook(exported)
    ws = wb["Robot"]
    ws["E3"] = "x"
    ws["F4"] = "=A1"
    wb.save(tmp_path / "two.xlsx")
    with pytest.raises(WorkbookError, match=r"2 problems(.|\n)*Robot!E3(.|\n)*Robot!F4"):
        read_workbook(tmp_path / "two.xlsx")


def test_missing_sheet_and_missing_column(tmp_path: Path, exported: Path) -> None:
    wb = openpyxl.load_workbook(exported)
    del wb["Requirement"]
    wb.save(tmp_path / "nosheet.xlsx")
    with pytest.raises(WorkbookError, match="no sheet 'Requirement'"):
        read_workbook(tmp_path / "nosheet.xlsx")
    edit(exported, tmp_path / "nocol.xlsx", "Robot", "E1", "length")
    with pytest.raises(WorkbookError, match=r"Robot: found no header row with the columns .*'d'"):
        read_workbook(tmp_path / "nocol.xlsx")


def test_an_edited_degree_cell_is_converted_from_what_it_shows(tmp_path: Path, exported: Path) -> None:
    column = _column(exported, "Robot", "alpha [°]")
    changed = edit(exported, tmp_path / "e.xlsx", "Robot", f"{column}4", 45.0)
    assert read_workbook(changed).main.robot.joints[2].alpha == 45.0 * math.pi / 180.0


def test_safety_size_macros_and_not_a_workbook(tmp_path: Path, exported: Path) -> None:
    with pytest.raises(WorkbookError, match="larger than"):
        read_workbook(exported, max_bytes=1000)
    fake = tmp_path / "x.xlsx"
    fake.write_text("name,d\n")
    with pytest.raises(WorkbookError, match="not an Excel .xlsx workbook"):
        read_workbook(fake)
    macro = tmp_path / "m.xlsm"
    with zipfile.ZipFile(exported) as src, zipfile.ZipFile(macro, "w") as dst:
        for item in src.infolist():
            dst.writestr(item, src.read(item))
        dst.writestr("xl/vbaProject.bin", b"\x00attack")
    with pytest.raises(WorkbookError, match="contains macros"):
        read_workbook(macro)
    with pytest.raises(WorkbookError, match="no such file"):
        check_workbook_file(tmp_path / "missing.xlsx")


# ---- Results sheets


def test_results_sheet_holds_the_check(tmp_path: Path, small: Project) -> None:
    check = check_study(small.main, levels=3)
    path = tmp_path / "r.xlsx"
    export_workbook(small, path, check=check)
    rows = cells(path, "Results")
    header = rows[0]
    dist = header.index("max distance [mm]")
    outside = header.index("outside")
    assert [r[dist] for r in rows[1:]] == [p.max_distance for p in check.poses]
    assert [r[outside] for r in rows[1:]] == [p.outside for p in check.poses]
    q2 = header.index("q2 [°|mm]")
    assert rows[1][q2] == pytest.approx(math.degrees(check.poses[0].q[1]), abs=1e-12)


def test_combinations_sheet_fig10_against_forward_kinematics(tmp_path: Path, small: Project) -> None:
    check = check_study(small.main, levels=3)
    path = tmp_path / "c.xlsx"
    export_workbook(small, path, check=check)
    rows = cells(path, "Combinations")
    assert "pose" in rows[0][0]
    assert "81" in rows[0][0]
    header = rows[1]
    assert header == ["#", "d1 [mm]", "a2 [mm]", "q3 [°]", "q5 [°]", "Px [mm]", "Py [mm]",
                      "Pz [mm]", "distance [mm]", "outside"]
    body = rows[2:]
    assert len(body) == 81
    worst = check.worst_pose
    q = small.main.poses[worst]
    points = combination_points(small.main.robot, q, np.arange(81), levels=3)
    assert np.allclose([r[5:8] for r in body], points, atol=1e-12, rtol=0)
    distances = [r[8] for r in body]
    assert max(distances) == pytest.approx(check.poses[worst].max_distance, rel=1e-12)
    assert sum(r[9] for r in body) == check.poses[worst].outside
    # Parameter values are nominal + deviation: d1 = 335 ∓ 0.15, q3 = pose ± 0.000393 rad.
    assert {r[1] for r in body} == {335 - 0.15, 335.0, 335 + 0.15}
    assert min(r[3] for r in body) == pytest.approx(math.degrees(q[2] - 0.000393), abs=1e-10)
    wb = openpyxl.load_workbook(path)
    rules = list(wb["Combinations"].conditional_formatting)
    assert str(rules[0].sqref) == "A3:J83"
    assert rules[0].rules[0].formula[0] == "$J3=TRUE"


def test_long_combination_tables_are_split_or_limited_never_cut(tmp_path: Path, small: Project) -> None:
    path = tmp_path / "s.xlsx"
    export_workbook(small, path, sheet_row_limit=32)  # 30 rows per sheet -> 3 sheets for 81
    wb = openpyxl.load_workbook(path, read_only=True)
    names = [n for n in wb.sheetnames if n.startswith("Combinations")]
    assert names == ["Combinations", "Combinations 2", "Combinations 3"]
    numbers = [r[0] for n in names for r in wb[n].iter_rows(min_row=3, values_only=True)]
    notes = [wb[n]["A1"].value for n in names]
    wb.close()
    assert numbers == list(range(1, 82))
    assert "sheet 2 of 3" in notes[1]
    assert "1,048,576" in notes[1]
    export_workbook(small, tmp_path / "l.xlsx", max_combination_rows=10, combination_selection="all")
    rows = cells(tmp_path / "l.xlsx", "Combinations")
    assert len(rows) == 12
    assert "LIMITED to the first 10 of 81" in rows[0][0]
    assert EXCEL_MAX_ROWS == 1_048_576


def test_default_combinations_are_the_worst_rows_worst_first(tmp_path: Path, small: Project) -> None:
    """The default keeps a long table small: the N combinations farthest from the nominal point."""
    check = check_study(small.main, levels=3)
    worst = check.worst_pose
    export_workbook(small, tmp_path / "w.xlsx", check=check, max_combination_rows=10)
    rows = cells(tmp_path / "w.xlsx", "Combinations")
    body = rows[2:]
    assert len(body) == 10
    assert "The 10 WORST of 81 combinations" in rows[0][0]
    assert f"{check.poses[worst].outside:,} of all 81 lie outside r" in rows[0][0]
    q = small.main.poses[worst]
    p0 = tool_position(small.main.robot, np.asarray(q))
    every = np.linalg.norm(combination_points(small.main.robot, q, np.arange(81), levels=3) - p0, axis=1)
    expected = sorted(range(81), key=lambda k: (-every[k], k))[:10]
    assert [r[0] - 1 for r in body] == expected
    assert [r[8] for r in body] == pytest.approx(every[expected], rel=1e-12)
    assert body[0][8] == pytest.approx(check.poses[worst].max_distance, rel=1e-12)
    # A table no longer than the cap is written whole, in order; "none" writes no sheet.
    export_workbook(small, tmp_path / "s.xlsx", check=check)
    assert [r[0] for r in cells(tmp_path / "s.xlsx", "Combinations")[2:]] == list(range(1, 82))
    export_workbook(small, tmp_path / "n.xlsx", check=check, combination_selection="none")
    assert "Combinations" not in openpyxl.load_workbook(tmp_path / "n.xlsx", read_only=True).sheetnames


def test_cancel_writes_nothing(tmp_path: Path, small: Project) -> None:
    path = tmp_path / "cancel.xlsx"
    calls = []

    def cancel_midway(done: int, total: int) -> bool:
        calls.append(done)
        return len(calls) < 3

    with pytest.raises(Cancelled):
        export_workbook(small, path, progress=cancel_midway)
    assert not path.exists()
    assert list(tmp_path.iterdir()) == []
    seen = []
    export_workbook(small, path, progress=lambda d, t: seen.append((d, t)) is None)
    assert seen[-1] == (1000, 1000)
    assert seen == sorted(seen)


# ---- Solver sheet


def test_solver_sheet_jacobian_and_round_trip(tmp_path: Path, robot_a: Project) -> None:
    path = tmp_path / "solver.xlsx"
    export_workbook(robot_a, path, combinations=False)
    wb = openpyxl.load_workbook(path)
    ws = wb["Solver"]
    pids = [c.value for c in ws[ROW_PARAMETER][2:] if c.value]
    assert pids == list(robot_a.main.robot.tolerances())
    steps = [ws.cell(r, 1).value for r in range(2, 8)]
    assert f"Set Objective: $B${ROW_COST}" in steps[1]
    assert f"By Changing Variable Cells: $C${ROW_VARIABLE}" in steps[2]
    assert max(len(step) for step in steps) < 140  # readable lines, not one long note
    assert ws[f"A{ROW_COST}"].value == "cost (objective)"
    assert ws[f"B{ROW_COST}"].value.startswith("=SUM(")
    assert [ws.cell(ROW_JACOBIAN_HEADER, c).value for c in (1, 2)] == ["pose", "direction"]
    jac = parameter_jacobian(robot_a.main.robot, np.array(robot_a.main.poses), pids)
    for p in range(len(robot_a.main.poses)):
        for axis in range(3):
            row = ROW_JACOBIAN_HEADER + 1 + 3 * p + axis
            assert [ws.cell(row, 3 + k).value for k in range(len(pids))] == jac[p, axis].tolist()
    # Solver's answer: change two variables, import with solver=True.
    ws[f"C{ROW_VARIABLE}"] = 0.05       # d1 half-width, mm
    ws[f"E{ROW_VARIABLE}"] = 0.01       # q1 half-width, deg
    wb.save(tmp_path / "solved.xlsx")
    solved = read_workbook(tmp_path / "solved.xlsx", solver=True).main.robot
    assert solved.tolerance("d1") == Tolerance(-0.05, 0.05)
    assert solved.tolerance("q1").upper == pytest.approx(math.radians(0.01), rel=1e-15)
    assert solved.tolerance("a2") == robot_a.main.robot.tolerance("a2")  # unchanged
    assert solved.tolerance("q6").upper == pytest.approx(robot_a.main.robot.tolerance("q6").upper,
                                                         rel=1e-15)


def _evaluate(ws: object, coordinate: str) -> float:
    """A tiny evaluator of the Solver sheet's per-axis formulas: + * ABS and cell references."""
    import re

    value = ws[coordinate].value  # type: ignore[index]
    if not (isinstance(value, str) and value.startswith("=")):
        return float(value)
    text = value[1:].replace("$", "")
    assert re.fullmatch(r"[A-Z0-9+*()]+", text), text
    expression = re.sub(r"[A-Z]+[0-9]+", lambda m: repr(_evaluate(ws, m.group(0))),
                        text.replace("ABS(", "abs("))
    return float(eval(expression, {"__builtins__": {}}, {"abs": abs}))  # noqa: S307 - digits and + * abs


def test_solver_sheet_formulas_match_linear_bounds(tmp_path: Path, robot_a: Project) -> None:
    """The per-axis error formulas, evaluated as written (LibreOffice recalculates them for real
    in test_libreoffice.py), equal linear_bounds.linear_bounds' per-axis bound, group by group."""
    from openpyxl.utils import get_column_letter

    path = tmp_path / "solver.xlsx"
    export_workbook(robot_a, path, combinations=False)
    ws = openpyxl.load_workbook(path)["Solver"]
    pids = [c.value for c in ws[ROW_PARAMETER][2:] if c.value]
    n = len(pids)
    link, joint, total = (get_column_letter(3 + n + i) for i in range(3))
    robot = robot_a.main.robot
    links = robot.with_tolerances({p: (0, 0) for p in pids if p.startswith("q")})
    joints = robot.with_tolerances({p: (0, 0) for p in pids if not p.startswith("q")})
    for p, q in enumerate(robot_a.main.poses):
        bounds = [linear_bounds(r, q).per_axis for r in (links, joints, robot)]
        for axis in range(3):
            row = ROW_JACOBIAN_HEADER + 1 + 3 * p + axis
            for column, bound in zip((link, joint, total), bounds, strict=True):
                assert _evaluate(ws, f"{column}{row}") == pytest.approx(bound[axis], rel=1e-12)


def test_constant_boolean_formulas_are_literals_others_refused(tmp_path: Path, exported: Path) -> None:
    """LibreOffice saves TRUE as the formula =TRUE(); that literal is read, nothing else is."""
    wb = openpyxl.load_workbook(exported)
    ws = wb["Settings"]
    row = next(r for r in range(1, ws.max_row + 1) if ws.cell(r, 1).value == "ISO grades")
    ws.cell(row, 2).value = "=TRUE()"
    wb.save(tmp_path / "t.xlsx")
    assert read_workbook(tmp_path / "t.xlsx").allocation.iso_grades is True
    ws.cell(row, 2).value = "=NOT(FALSE())"
    wb.save(tmp_path / "n.xlsx")
    with pytest.raises(WorkbookError, match=rf"Settings!B{row}: holds a formula \(=NOT\(FALSE\(\)\)\)"):
        read_workbook(tmp_path / "n.xlsx")


def test_every_sheet_has_a_page_setup(tmp_path: Path, robot_a: Project) -> None:
    """Printable (issue 18): A4 fit to width, header with project and sheet, footer with the page,
    print titles, named fonts; long tables get an AutoFilter and print their first rows."""
    path = tmp_path / "p.xlsx"
    export_workbook(robot_a, path, check=check_study(robot_a.main, levels=2), max_combination_rows=100)
    wb = openpyxl.load_workbook(path)
    for ws in wb.worksheets:
        if ws.sheet_state == "hidden":
            continue
        assert ws.sheet_properties.pageSetUpPr.fitToPage, ws.title
        assert ws.page_setup.paperSize == 9, ws.title
        assert ws.page_setup.orientation in ("landscape", "portrait")
        assert robot_a.name in ws.oddHeader.left.text
        assert ws.oddHeader.right.text == "&A"
        assert "&P" in ws.oddFooter.center.text
    assert wb["Robot"].print_title_rows == "$1:$1"
    assert wb["Robot"]["A1"].font.name == "Calibri"
    combinations = wb["Combinations"]
    assert combinations.auto_filter.ref == "A2:R102"
    assert combinations.print_area.endswith("$A$1:$R$62")
    # Results: 388 width units, key A:B 20 -> 4 pages of at most 125 units (>= 85 % scale, issue 26)
    assert wb["Results"].page_setup.fitToWidth == 4
    assert wb["Results"].print_title_cols == "$A:$B"
    assert wb["Robot"].print_area.endswith("$A$1:$V$7")      # the table's columns, not a long note
