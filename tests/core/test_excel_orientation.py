"""The orientation limit in the workbook: the Requirement column and the Results sheet's angles."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from robotol.core.io.excel import WorkbookError, export_workbook, read_workbook
from robotol.core.io.project import load_sample
from robotol.core.model import DisplaySettings, Project
from robotol.core.serial.check import check_study

openpyxl = pytest.importorskip("openpyxl")  # a hard dependency; this never skips in practice

#: 0.08 degrees: robot A's worst pose turns the tool frame by about 0.086 degrees.
LIMIT = math.radians(0.08)


def limited(unit: str = "deg") -> Project:
    project = load_sample("robot-a")
    project = project.replace_study(0, dataclasses.replace(project.main, max_angle=LIMIT))
    return dataclasses.replace(project, display=DisplaySettings(unit))


def cells(path: Path, sheet: str) -> list[list[object]]:
    wb = openpyxl.load_workbook(path, read_only=True)
    try:
        return [list(r) for r in wb[sheet].iter_rows(values_only=True)]
    finally:
        wb.close()


@pytest.mark.parametrize("unit", ["deg", "rad"])
def test_requirement_sheet_holds_the_limit_in_the_angle_unit_and_reads_back(
        tmp_path: Path, unit: str) -> None:
    project = limited(unit)
    path = tmp_path / "a.xlsx"
    export_workbook(project, path, combinations=False)
    rows = cells(path, "Requirement")
    header = f"orientation limit [{'°' if unit == 'deg' else 'rad'}]"
    column = rows[0].index(header)
    assert rows[1][column] == pytest.approx(0.08 if unit == "deg" else LIMIT, rel=1e-14)
    back = read_workbook(path)
    assert back.main.max_angle == LIMIT  # bit for bit (the hidden exact copy)
    assert back == project


def test_no_limit_is_an_empty_cell_and_reads_back_as_none(tmp_path: Path) -> None:
    project = load_sample("robot-a")
    path = tmp_path / "a.xlsx"
    export_workbook(project, path, combinations=False)
    rows = cells(path, "Requirement")
    column = rows[0].index("orientation limit [°]")
    assert (rows[1] + [None] * len(rows[0]))[column] is None  # read-only rows drop empty tails
    assert read_workbook(path).main.max_angle is None


def test_a_workbook_without_the_column_still_loads(tmp_path: Path) -> None:
    path = tmp_path / "a.xlsx"
    export_workbook(limited(), path, combinations=False)
    wb = openpyxl.load_workbook(path)
    ws = wb["Requirement"]
    column = [c.value for c in ws[1]].index("orientation limit [°]") + 1
    ws.delete_cols(column)
    wb.save(tmp_path / "old.xlsx")
    assert read_workbook(tmp_path / "old.xlsx").main.max_angle is None


def test_an_edited_limit_is_read_in_the_header_unit_and_a_bad_one_names_its_cell(tmp_path: Path) -> None:
    path = tmp_path / "a.xlsx"
    export_workbook(limited(), path, combinations=False)
    wb = openpyxl.load_workbook(path)
    ws = wb["Requirement"]
    column = [c.value for c in ws[1]].index("orientation limit [°]") + 1
    letter = ws.cell(1, column).column_letter
    ws.cell(2, column).value = 0.5
    wb.save(tmp_path / "half.xlsx")
    assert read_workbook(tmp_path / "half.xlsx").main.max_angle == pytest.approx(math.radians(0.5),
                                                                               rel=1e-15)
    ws.cell(2, column).value = -1
    wb.save(tmp_path / "bad.xlsx")
    with pytest.raises(WorkbookError, match=rf"Requirement!{letter}2: .*orientation limit"):
        read_workbook(tmp_path / "bad.xlsx")
    ws.cell(2, column).value = "wide"
    wb.save(tmp_path / "text.xlsx")
    with pytest.raises(WorkbookError, match=rf"Requirement!{letter}2: orientation limit"):
        read_workbook(tmp_path / "text.xlsx")


@pytest.mark.parametrize("unit", ["deg", "rad"])
def test_results_sheet_has_the_angles_only_with_a_limit(tmp_path: Path, unit: str) -> None:
    project = limited(unit)
    check = check_study(project.main, levels=2)
    path = tmp_path / "r.xlsx"
    export_workbook(project, path, check=check, combinations=False)
    rows = cells(path, "Results")
    symbol = "°" if unit == "deg" else "rad"
    header = rows[0]
    largest, outside = header.index(f"max angle [{symbol}]"), header.index("outside angle")
    limit = header.index(f"orientation limit [{symbol}]")
    shown = math.degrees if unit == "deg" else float
    for row, pose in zip(rows[1:], check.poses, strict=True):
        assert row[largest] == pytest.approx(shown(pose.max_angle), rel=1e-14)
        assert row[outside] == pose.outside_angle
        assert row[limit] == pytest.approx(shown(LIMIT), rel=1e-14)
    assert sum(r[outside] for r in rows[1:]) > 0  # robot A turns past 0.08 deg somewhere
    plain = load_sample("robot-a")
    export_workbook(plain, tmp_path / "p.xlsx", check=check_study(plain.main, levels=2),
                    combinations=False)
    assert not any("angle" in str(h) for h in cells(tmp_path / "p.xlsx", "Results")[0])


def test_combinations_sheet_angles_equal_the_check_and_outside_counts_either_limit(tmp_path: Path) -> None:
    """Each row's angle (forward kinematics of the full transform) equals the exact check's
    per-combination angle (the meet-in-the-middle split); outside = beyond r or the limit."""
    project = load_sample("robot-a")
    robot = project.main.robot.with_tolerances(
        {"d1": (-0.15, 0.15), "alpha2": (-0.0004, 0.0002), "q3": (-0.000393, 0.000393),
         "q5": (-0.0003, 0.0003)}, clear=True)
    study = dataclasses.replace(project.main.with_robot(robot), max_angle=math.radians(0.03))
    first = check_study(study, levels=3, keep_distances=True)
    worst = first.worst_pose
    angles = first.poses[worst].angles
    # A limit between the smallest and the largest angle at the worst pose, so both flags occur.
    study = dataclasses.replace(study, max_angle=float(np.median(angles)))
    project = project.replace_study(0, study)
    check = check_study(study, levels=3, keep_distances=True)
    path = tmp_path / "c.xlsx"
    export_workbook(project, path, check=check, combination_selection="all")
    rows = cells(path, "Combinations")
    header = rows[1]
    body = rows[2:]
    assert len(body) == 81
    column = header.index("angle [°]")
    pose = check.poses[worst]
    np.testing.assert_allclose([math.radians(r[column]) for r in body], pose.angles, rtol=1e-9, atol=1e-15)
    flags = [r[header.index("outside")] for r in body]
    assert sum(flags) == pose.outside
    assert 0 < pose.outside_angle < 81
    # The worst-only table counts the same combinations outside (its note says how many).
    export_workbook(project, tmp_path / "w.xlsx", check=check, combination_selection="worst",
                    max_combination_rows=10)
    note = cells(tmp_path / "w.xlsx", "Combinations")[0][0]
    assert f"{pose.outside:,} of all 81 lie outside r or beyond the limit" in note
