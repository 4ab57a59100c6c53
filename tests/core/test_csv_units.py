"""The CSV export follows the project's angle unit, names it in every header, writes a BOM,
and gives chain (URDF) robots their own table.

The oracle is the project itself: every number read back with the csv module and converted
from the unit its header names (parsed here, not by the writer's schema) equals the project's
value in rad or mm to 1e-12.
"""

from __future__ import annotations

import csv
import math
from dataclasses import replace
from pathlib import Path

import pytest

from robotol.core.io.csv_export import export_csv
from robotol.core.io.project import load_sample
from robotol.core.model import DisplaySettings, Project
from robotol.core.serial.chain import dh_to_chain
from robotol.core.serial.check import check_study

BOM = b"\xef\xbb\xbf"


def in_unit(project: Project, unit: str) -> Project:
    return replace(project, display=DisplaySettings(angle_unit=unit))


def read(path: Path) -> tuple[list[str], list[list[str]]]:
    raw = path.read_bytes()
    assert raw.startswith(BOM)
    assert not raw[3:].startswith(BOM)
    with path.open(encoding="utf-8-sig", newline="") as handle:
        rows = list(csv.reader(handle))
    return rows[0], rows[1:]


def factor(header: str, joint_type: str = "revolute") -> float:
    """Core units (rad, mm) per written unit, from the header's brackets alone."""
    if "[" not in header:
        return 1.0
    unit = header[header.index("[") + 1:header.index("]")]
    if unit == "°|mm" or unit == "rad|mm":
        unit = unit.split("|")[0] if joint_type == "revolute" else "mm"
    return {"°": math.pi / 180.0, "rad": 1.0, "mm": 1.0}[unit]


def cell(row: list[str], header: list[str], label: str, joint_type: str = "revolute") -> float:
    column = next(k for k, h in enumerate(header) if h.split(" [")[0] == label)
    return float(row[column]) * factor(header[column], joint_type)


@pytest.mark.parametrize(("unit", "symbol"), [("deg", "°"), ("rad", "rad")])
def test_dh_robot_and_poses_in_the_project_unit(tmp_path: Path, unit: str, symbol: str) -> None:
    project = in_unit(load_sample("robot-a"), unit)
    robot = project.main.robot
    out = tmp_path / "robot.csv"
    assert export_csv(project, out, "robot") == robot.dof
    header, rows = read(out)
    assert header[0] == "robot"
    assert f"theta [{symbol}]" in header
    assert f"alpha [{symbol}]" in header
    assert "d [mm]" in header
    assert f"qmin [{symbol}|mm]" in header
    if unit == "rad":
        assert not any("°" in h or "deg" in h for h in header)
    for row, joint in zip(rows, robot.joints, strict=True):
        for name in ("theta", "d", "a", "alpha", "beta"):
            assert abs(cell(row, header, name) - getattr(joint, name)) <= 1e-12
        assert abs(cell(row, header, "qmin", joint.joint_type) - joint.qlim[0]) <= 1e-12
        assert joint.tolerances
        for name, tol in joint.tolerances.items():
            kind = "prismatic" if name == "q" and joint.joint_type == "prismatic" else "revolute"
            assert abs(cell(row, header, f"{name} lower", kind) - tol.lower) <= 1e-12
            assert abs(cell(row, header, f"{name} upper", kind) - tol.upper) <= 1e-12
    out = tmp_path / "poses.csv"
    export_csv(project, out, "poses")
    header, rows = read(out)
    assert all(f"[{symbol}|mm]" in h for h in header[2:2 + robot.dof])
    for row, q in zip(rows, project.main.poses, strict=True):
        for i, value in enumerate(q, start=1):
            assert abs(cell(row, header, f"q{i}", robot.joints[i - 1].joint_type) - value) <= 1e-12


@pytest.mark.parametrize("unit", ["deg", "rad"])
def test_results_and_combinations_in_the_project_unit(tmp_path: Path, unit: str) -> None:
    project = in_unit(load_sample("robot-a"), unit)
    study = project.main
    check = check_study(study, levels=2)
    out = tmp_path / "results.csv"
    export_csv(project, out, "results", check=check)
    header, rows = read(out)
    for row, q, pose in zip(rows, study.poses, check.poses, strict=True):
        assert [cell(row, header, f"q{i}") for i in range(1, 7)] == pytest.approx(list(q), abs=1e-12)
        assert float(row[header.index("max distance [mm]")]) == pose.max_distance
    out = tmp_path / "combinations.csv"
    export_csv(project, out, "combinations", check=check, combinations=1, combination_levels=2)
    header, rows = read(out)
    tolerances = study.robot.tolerances()
    first = rows[0]  # combination 1: every parameter at its lower limit
    assert first[0] == "1"
    for pid, tol in tolerances.items():
        nominal = study.poses[0][int(pid[1:]) - 1] if pid.startswith("q") else study.robot.nominal(pid)
        assert abs(cell(first, header, pid) - (nominal + tol.lower)) <= 1e-12


@pytest.mark.parametrize(("unit", "symbol"), [("deg", "°"), ("rad", "rad")])
def test_chain_robot_has_its_own_table(tmp_path: Path, unit: str, symbol: str) -> None:
    base = load_sample("robot-a")
    chain = dh_to_chain(base.main.robot)
    project = in_unit(base.replace_study(0, base.main.with_robot(chain)), unit)
    for table in ("robot", "chain-robot"):
        out = tmp_path / f"{table}.csv"
        assert export_csv(project, out, table) == chain.dof
        header, rows = read(out)
        assert f"yaw [{symbol}]" in header
        assert "tx [mm]" in header
        assert "theta" not in " ".join(header)
        for row, joint in zip(rows, chain.chain_joints, strict=True):
            for name in ("tx", "ty", "tz", "roll", "pitch", "yaw"):
                assert abs(cell(row, header, name) - getattr(joint, name)) <= 1e-12
    # the chain robot's poses, results and combinations work as a D-H robot's do
    check = check_study(project.main, levels=2)
    export_csv(project, tmp_path / "poses.csv", "poses")
    export_csv(project, tmp_path / "results.csv", "results", check=check)
    header, rows = read(tmp_path / "results.csv")
    distance = header.index("max distance [mm]")
    assert [float(r[distance]) for r in rows] == [p.max_distance for p in check.poses]
    assert export_csv(project, tmp_path / "c.csv", "combinations", check=check,
                      combination_levels=2) == 2 ** len(chain.tolerances())


def test_mixed_project_keeps_dh_and_chain_tables_apart(tmp_path: Path) -> None:
    base = load_sample("robot-a")
    chain = replace(dh_to_chain(base.main.robot), name="chain-a")
    project = replace(base, studies=(base.main, base.main.with_robot(chain)))
    export_csv(project, tmp_path / "dh.csv", "robot")
    assert {r[0] for r in read(tmp_path / "dh.csv")[1]} == {"robot-a"}
    export_csv(project, tmp_path / "chain.csv", "chain-robot")
    assert {r[0] for r in read(tmp_path / "chain.csv")[1]} == {"chain-a"}
    with pytest.raises(ValueError, match="chain-robot table needs a chain"):
        export_csv(base, tmp_path / "none.csv", "chain-robot")
    assert not (tmp_path / "none.csv").exists()
