"""The delta workbook (issue 18 item 5): readable geometry, features, poses and design, in degrees
where Read me says so, and no empty serial sheets for a delta-only project."""

from __future__ import annotations

import math
from pathlib import Path

import openpyxl
import pytest

from robotol.core.delta.design import design_tolerances
from robotol.core.io.excel import export_workbook, read_workbook
from robotol.core.io.project import load_sample


@pytest.fixture(scope="module")
def book(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    project = load_sample("delta")
    design = design_tolerances(project.delta)
    path = tmp_path_factory.mktemp("delta") / "d.xlsx"
    export_workbook(project, path, delta_design=design)
    return path, design.to_dict()


def _rows(path: Path, sheet: str) -> list[list[object]]:
    wb = openpyxl.load_workbook(path, read_only=True)
    rows = [list(r) for r in wb[sheet].iter_rows(values_only=True)]
    wb.close()
    return rows


def test_no_empty_serial_sheets_and_the_round_trip_holds(book: tuple[Path, dict]) -> None:
    path, _ = book
    names = openpyxl.load_workbook(path, read_only=True).sheetnames
    assert not {"Robot", "Requirement", "Poses", "Results", "Solver"} & set(names)
    assert {"Delta", "Delta geometry", "Delta features", "Delta poses", "Delta design"} <= set(names)
    assert read_workbook(path) == load_sample("delta")


def test_theta_limits_are_in_degrees(book: tuple[Path, dict]) -> None:
    path, _ = book
    delta = load_sample("delta").delta
    rows = {r[0]: r for r in _rows(path, "Delta")[1:]}
    assert rows["theta_limits[0]"][3] == "°"
    assert rows["theta_limits[0]"][2] == pytest.approx(math.degrees(delta.theta_limits[0]))
    assert rows["geometry.L1"][3] == "mm"
    geometry = {r[0]: (r[1], r[2]) for r in _rows(path, "Delta geometry")[2:]}
    assert geometry["motor angle theta max"] == (pytest.approx(math.degrees(delta.theta_limits[1])), "°")
    assert geometry["base radius L1"] == (delta.L1, "mm")


def test_features_with_kind_tolerance_and_cpd(book: tuple[Path, dict]) -> None:
    path, _ = book
    delta = load_sample("delta").delta
    rows = _rows(path, "Delta features")
    assert rows[1][:7] == ["feature", "kind", "size [mm]", "lower [mm]", "upper [mm]", "width t [mm]", "C_Pd"]
    by_item = {r[0]: r for r in rows[2:]}
    cpd = delta.c_pd()
    for feature in delta.features:
        row = by_item[feature.item]
        assert row[1] == feature.kind
        assert (row[3], row[4]) == feature.tolerance
        assert row[6] == cpd[feature.item]


def test_design_verdict_and_f_per_pose(book: tuple[Path, dict]) -> None:
    path, doc = book
    design = _rows(path, "Delta design")
    assert "Verdict: PASS" in str(design[0][0])
    items = {r[0]: r for r in design[2:] if r and r[0] in doc["tolerances"]}
    for item, (lower, upper) in doc["tolerances"].items():
        assert (items[item][2], items[item][3]) == (lower, upper)
    poses = _rows(path, "Delta poses")
    assert poses[1][:5] == ["pose", "x [mm]", "y [mm]", "z [mm]", "f (governs) [mm]"]
    for row, checked in zip(poses[2:], doc["check"]["poses"], strict=True):
        assert row[4] == checked["f_governing"]
        assert row[-1] == ("PASS" if checked["passed"] else "FAIL")   # the verdict in words (issue 26)


def test_a_delta_sheet_in_radians_still_reads(tmp_path: Path) -> None:
    """Workbooks written before the unit column hold θ limits in radians: read as such."""
    project = load_sample("delta")
    path = tmp_path / "d.xlsx"
    export_workbook(project, path)
    wb = openpyxl.load_workbook(path)
    ws = wb["Delta"]
    for row in ws.iter_rows(min_row=2):
        if row[0].value and str(row[0].value).startswith("theta_limits["):
            k = int(str(row[0].value)[-2])
            row[2].value, row[3].value = project.delta.theta_limits[k], None
    del wb["_exact"]
    wb.save(path)
    assert read_workbook(path).delta == project.delta
