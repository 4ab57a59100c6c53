"""Chain (URDF) robots in the workbook (issue 19 item 1, "Excel sheets work on it").

The Chain robot sheet holds each joint's type, axis, origin tx ty tz [mm] / roll pitch yaw
[angle unit], range, every number's deviations and the factor order when it is not URDF's.
Oracles: the project as imported from example-robot-data's URDFs (read back bit-exact, in
degrees and radians), robot A's D-H form (its chain form's Combinations sheet must list the
same tool points), and LibreOffice's recalculation of the chain robot's Solver sheet against
robotol.core.serial.linear_bounds.linear_bounds.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from pathlib import Path

import numpy as np
import openpyxl
import pytest

from robotol.core.io.excel import WorkbookError, export_workbook, read_workbook
from robotol.core.io.project import load_sample, project_to_dict
from robotol.core.io.urdf import default_poses, read_urdf
from robotol.core.model import DisplaySettings, Project, RobotStudy, Tolerance
from robotol.core.serial.chain import ChainRobot, dh_to_chain
from robotol.core.serial.check import check_study
from robotol.core.serial.linear_bounds import linear_bounds
from tests.core.test_libreoffice import CSV_FILTER, convert, recalculating_profile
from tests.core.test_urdf import robots_dir

#: One worker (pytest-xdist --dist loadgroup) runs the module: UR5's LibreOffice conversion runs once.
pytestmark = pytest.mark.xdist_group("excel-chain")

URDFS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", None, "tool0"),
    "panda": ("panda_description/urdf/panda.urdf", None, "panda_hand_tcp"),
    "panda-finger": ("panda_description/urdf/panda.urdf", None, "panda_leftfinger"),  # prismatic
    "kinova": ("kinova_description/robots/kinova.urdf", None, "j2s6s200_end_effector"),  # continuous
    "so100": ("so_arm_description/urdf/so100.urdf", None, "gripper"),
}


def urdf_robot(key: str) -> ChainRobot:
    file, base, tip = URDFS[key]
    return read_urdf(robots_dir() / file, base, tip)


def sheet_rows(path: Path, name: str) -> list[list[object]]:
    wb = openpyxl.load_workbook(path, read_only=True)
    try:
        return [list(r) for r in wb[name].iter_rows(values_only=True)]
    finally:
        wb.close()


def chain_project(keys: list[str], unit: str = "deg") -> Project:
    studies = []
    for key in keys:
        robot = urdf_robot(key)
        robot = dataclasses.replace(robot, name=key)
        studies.append(RobotStudy(robot, 1.0, default_poses(robot, 3, seed=2)))
    return Project(name="chains", studies=tuple(studies), display=DisplaySettings(unit))


@pytest.mark.parametrize("unit", ["deg", "rad"])
def test_urdf_robots_round_trip_to_equality(tmp_path: Path, unit: str) -> None:
    """Five example-robot-data chains (revolute, continuous and prismatic joints, folded
    flanges) with asymmetric tolerances on origin angles, beside a D-H robot: export, import,
    the same project bit for bit."""
    project = chain_project(list(URDFS), unit)
    ur5 = project.studies[0].robot
    ur5 = ur5.with_tolerances({"pitch2": Tolerance(-2e-4, 5e-5), "tx3": Tolerance(-0.01, 0.03),
                               "yaw4": Tolerance(-1e-5, 1e-5)})
    project = project.replace_study(0, project.studies[0].with_robot(ur5))
    project = dataclasses.replace(project, studies=(*project.studies, load_sample("robot-a").main))
    path = tmp_path / "chains.xlsx"
    export_workbook(project, path, combinations=False, solver=False)
    back = read_workbook(path)
    assert project_to_dict(back) == project_to_dict(project)
    assert back == project
    assert all(isinstance(s.robot, ChainRobot) for s in back.studies[:-1])
    assert not isinstance(back.studies[-1].robot, ChainRobot)
    for study in back.studies[:-1]:
        assert study.robot.flange == project.studies[[s.robot.name for s in project.studies].index(
            study.robot.name)].robot.flange


@pytest.mark.parametrize("unit", ["deg", "rad"])
def test_chain_robot_sheet_holds_each_joint(tmp_path: Path, unit: str) -> None:
    project = chain_project(["panda-finger"], unit)
    robot = project.main.robot
    path = tmp_path / "p.xlsx"
    export_workbook(project, path, combinations=False, solver=False)
    names = openpyxl.load_workbook(path, read_only=True).sheetnames
    assert "Chain robot" in names
    assert "Robot" not in names  # no D-H robot: no empty D-H sheet
    rows = sheet_rows(path, "Chain robot")
    s = "°" if unit == "deg" else "rad"
    header = rows[1]
    assert header[:15] == ["robot", "joint", "name", "type", "axis x", "axis y", "axis z", "tx [mm]",
                           "ty [mm]", "tz [mm]", f"roll [{s}]", f"pitch [{s}]", f"yaw [{s}]",
                           f"qmin [{s}|mm]", f"qmax [{s}|mm]"]
    assert header[-3:] == [f"q lower [{s}|mm]", f"q upper [{s}|mm]", "order"]
    column = {h: k for k, h in enumerate(header)}
    scale = 180 / math.pi if unit == "deg" else 1.0
    for joint, row in zip(robot.chain_joints, rows[2:], strict=True):
        row = row + [None] * (len(header) - len(row))  # a read-only sheet drops trailing blanks
        assert row[2] == joint.name
        assert row[3] == joint.joint_type
        assert tuple(row[4:7]) == joint.axis
        assert row[column["tz [mm]"]] == joint.tz
        assert row[column[f"roll [{s}]"]] == pytest.approx(joint.roll * scale, rel=1e-15, abs=1e-300)
        tol = joint.tolerance("q")
        q_scale = scale if joint.joint_type == "revolute" else 1.0
        assert row[column[f"q upper [{s}|mm]"]] == pytest.approx(tol.upper * q_scale, rel=1e-15)
        assert row[column["order"]] is None  # URDF's order
    assert rows[-1][3] == "prismatic"
    assert rows[-1][column[f"qmax [{s}|mm]"]] == 40.0  # the finger's range, mm
    requirement = sheet_rows(path, "Requirement")
    assert requirement[1][:3] == ["panda-finger", None, 1.0]  # a chain robot has no D-H convention


def test_dh_robot_in_chain_form_lists_the_same_combinations(tmp_path: Path) -> None:
    """Robot A converted to chain form (factor orders other than URDF's, written in the order
    column) gives the Combinations and Results sheets of its D-H form: the same tool points and
    distances, parameter ids renamed (theta→yaw, d→tz, a→tx, alpha→roll)."""
    dh = load_sample("robot-a")
    chain = dh.replace_study(0, dh.main.with_robot(dh_to_chain(dh.main.robot)))
    books = {}
    for key, project in (("dh", dh), ("chain", chain)):
        books[key] = tmp_path / f"{key}.xlsx"
        export_workbook(project, books[key], check=check_study(project.main, levels=2),
                        combination_selection="all", combination_levels=2, solver=False)
    assert read_workbook(books["chain"]) == chain
    order = {r[0]: r[-1] for r in sheet_rows(books["chain"], "Chain robot")[2:]}
    assert order["robot-a"] == "yaw q tz tx ty roll pitch"
    combos = {k: sheet_rows(p, "Combinations") for k, p in books.items()}
    assert len(combos["dh"]) == len(combos["chain"]) == 2 + 2 ** 12
    rename = {"d": "tz", "a": "tx", "q": "q", "theta": "yaw", "alpha": "roll"}
    head_dh, head_chain = combos["dh"][1], combos["chain"][1]
    for label in head_dh[1:-5]:
        name = label.split(" ")[0].rstrip("0123456789")
        assert label.replace(name, rename[name], 1) in head_chain
    body_dh = np.array([r[-5:-1] for r in combos["dh"][2:]], dtype=float)
    body_chain = np.array([r[-5:-1] for r in combos["chain"][2:]], dtype=float)
    assert np.allclose(body_chain, body_dh, rtol=0, atol=1e-9)  # Px Py Pz, distance in mm
    assert [r[-1] for r in combos["chain"][2:]] == [r[-1] for r in combos["dh"][2:]]
    results = {k: sheet_rows(p, "Results") for k, p in books.items()}
    at = results["dh"][0].index("max distance [mm]")
    assert results["chain"][0][at] == "max distance [mm]"
    for a, b in zip(results["dh"][1:], results["chain"][1:], strict=True):
        assert b[at] == pytest.approx(a[at], abs=1e-9)


def test_an_edited_chain_sheet_imports_its_edits(tmp_path: Path) -> None:
    """A roll tolerance typed in degrees and a joint axis edited in the sheet are read back."""
    project = chain_project(["ur5"])
    path = tmp_path / "u.xlsx"
    export_workbook(project, path, combinations=False, solver=False)
    wb = openpyxl.load_workbook(path)
    ws = wb["Chain robot"]
    header = [c.value for c in ws[2]]
    ws.cell(4, header.index("roll lower [°]") + 1).value = -0.01
    ws.cell(4, header.index("roll upper [°]") + 1).value = 0.02
    ws.cell(5, header.index("axis x") + 1).value = 3.0  # joint 3: axis (3, 0, 4) -> (0.6, 0, 0.8)
    ws.cell(5, header.index("axis y") + 1).value = 0.0
    ws.cell(5, header.index("axis z") + 1).value = 4.0
    wb.save(path)
    robot = read_workbook(path).main.robot
    assert robot.tolerance("roll2").lower == pytest.approx(math.radians(-0.01), rel=1e-15)
    assert robot.tolerance("roll2").upper == pytest.approx(math.radians(0.02), rel=1e-15)
    assert robot.joints[2].axis == pytest.approx((0.6, 0.0, 0.8), rel=1e-15)


@pytest.mark.parametrize(("edit", "message"), [
    (("order", 3, "tx ty tz q"), r"Chain robot!3:3: robot 'ur5': joint 1: order must name each of"),
    (("axis z", 3, 0.0), r"Chain robot!3:3: robot 'ur5': joint 1: axis must not be zero"),
    (("tz lower [°]", 3, None), None),
    (("type", 4, "spherical"), r"Chain robot!D4: joint type must be one of revolute, prismatic"),
])
def test_bad_chain_cells_are_named(tmp_path: Path, edit: tuple[str, int, object],
                                   message: str | None) -> None:
    project = chain_project(["ur5"])
    path = tmp_path / "u.xlsx"
    export_workbook(project, path, combinations=False, solver=False)
    wb = openpyxl.load_workbook(path)
    ws = wb["Chain robot"]
    header = [c.value for c in ws[2]]
    label, row, value = edit
    if message is None:  # a tolerance with only its upper deviation
        col = header.index("tz lower [mm]") + 1
        ws.cell(row, col).value = None
        message = r"Chain robot!T3:U3: robot 'ur5' joint 1: tz tolerance needs both"
    else:
        ws.cell(row, header.index(label) + 1).value = value
    wb.save(path)
    with pytest.raises(WorkbookError, match=message):
        read_workbook(path)


def test_a_robot_on_both_robot_sheets_is_refused(tmp_path: Path) -> None:
    project = chain_project(["so100"])
    project = dataclasses.replace(project, studies=(*project.studies, load_sample("robot-a").main))
    path = tmp_path / "b.xlsx"
    export_workbook(project, path, combinations=False, solver=False)
    wb = openpyxl.load_workbook(path)
    ws = wb["Chain robot"]
    for r in range(3, ws.max_row + 1):
        ws.cell(r, 1).value = "robot-a"
    wb.save(path)
    with pytest.raises(WorkbookError, match="robot 'robot-a' is on both the Robot and the Chain robot sheet"):
        read_workbook(path)


SOLVER_UNITS = ("deg", "rad")


@pytest.fixture(scope="module")
def ur5_solver_books(
        tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Project, object, Path, Path]]:
    """UR5's workbook with its first allocation in each angle unit, recalculated by LibreOffice
    and written as CSV (both books in one LibreOffice start): unit -> (project, allocation,
    book, the Solver sheet's CSV)."""
    from robotol.core.allocation.first_allocation import allocate

    folder = tmp_path_factory.mktemp("ur5-solver")
    made = {}
    for unit in SOLVER_UNITS:
        project = chain_project(["ur5"], unit)
        allocation = allocate(project.main, project.allocation, levels=2)
        book = folder / f"book-{unit}.xlsx"
        export_workbook(project, book, allocation=allocation, combinations=False)
        made[unit] = (project, allocation, book, folder / "csv" / f"book-{unit}-Solver.csv")
    convert([made[unit][2] for unit in SOLVER_UNITS], CSV_FILTER, folder / "csv",
            recalculating_profile(folder / "profile"))
    return made


@pytest.mark.parametrize("unit", SOLVER_UNITS)
def test_chain_solver_sheet_recalculated_by_libreoffice_equals_linear_bounds(
        ur5_solver_books: dict[str, tuple[Project, object, Path, Path]], unit: str) -> None:
    """The Solver sheet of a URDF robot (ids tz1, pitch2, q3 …): LibreOffice's recalculated
    per-axis errors equal core.check.linear_bounds at every pose; the variables import back."""
    project, allocation, book, solver_csv = ur5_solver_books[unit]
    study = project.main
    with solver_csv.open(encoding="utf-8", newline="") as handle:
        sheet = list(csv.reader(handle))
    labels = [row[0] if row else "" for row in sheet]
    pids = [p for p in sheet[labels.index("parameter")][2:] if p]
    assert set(pids) == set(allocation.tolerances)
    assert any(p.startswith("pitch") for p in pids)
    n, m = len(pids), len(study.poses)
    allocated = study.robot.with_tolerances(allocation.tolerances)
    header = labels.index("pose")
    for p, q in enumerate(study.poses):
        total = np.array(linear_bounds(allocated, q).per_axis)
        for axis in range(3):
            row = sheet[header + 1 + 3 * p + axis]
            assert float(row[2 + n + 2]) == pytest.approx(total[axis], rel=1e-12), (p, axis)
    assert m == 3
    solved = read_workbook(book, solver=True).main.robot
    for pid, tol in allocation.tolerances.items():
        assert solved.tolerance(pid).half_width == pytest.approx(tol.half_width, rel=1e-14)
