"""One unit system: the project's angle unit reaches every table, the report and the CLI (issue 17 item 2)."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import pytest
from PySide6.QtCore import Qt

from robotol.app.cli.check import format_report
from robotol.app.gui.panels.results_panel import SUMMARY_JOINTS
from robotol.core import units
from robotol.core.io.project import load_project, project_from_dict, project_to_dict, save_project
from robotol.core.model import DisplaySettings
from robotol.core.serial.check import check_study

H = Qt.Orientation.Horizontal


# ---- core/units.py


def test_one_spelling_and_one_precision():
    assert units.angle_symbol("deg") == "°"
    assert units.angle_symbol("rad") == "rad"
    assert units.header("±d", False, "deg") == "±d [mm]"
    assert units.header("θ", True, "deg") == "θ [°]"
    assert units.tolerance_text(-0.15, 0.15, False, "deg") == "±0.15"
    half = 2 * math.pi / 16000
    assert units.tolerance_text(-half, half, True, "deg", with_unit=True) == "±0.0225°"
    assert units.tolerance_text(-half, half, True, "rad", with_unit=True) == "±0.000392699 rad"
    assert units.tolerance_text(-0.1, 0.2, False, "deg") == "-0.1/+0.2"
    assert units.deviation_text(0.0, True, "deg") == "0"
    with pytest.raises(ValueError, match="'deg' or 'rad'"):
        units.angle_symbol("grad")


def test_rounding_shows_the_encoder_count_next_to_the_value():
    half = 2 * math.pi / 16000
    assert units.rounding_text("2pi/16000", half, True, "deg") == "±0.0225° (2π/16000)"
    assert units.rounding_text("2pi/16000", half, True, "rad") == "±0.000392699 rad (2π/16000)"
    assert units.rounding_text("IT8", 0.02, False, "deg") == "IT8"


# ---- The project setting


def test_the_angle_unit_is_saved_and_old_files_load_in_degrees(tmp_path):
    project = load_project("sample:robot-a")
    assert project.display.angle_unit == "deg"
    doc = project_to_dict(replace(project, display=DisplaySettings("rad")))
    assert doc["display"] == {"angle_unit": "rad"}
    save_project(project_from_dict(doc), tmp_path / "p.robotol.json")
    assert load_project(tmp_path / "p.robotol.json").display.angle_unit == "rad"
    del doc["display"]  # a file written before the setting existed
    assert project_from_dict(doc).display == DisplaySettings()
    doc["display"] = {"angle_unit": "grad"}
    (tmp_path / "bad.robotol.json").write_text(json.dumps(doc), encoding="utf-8")
    with pytest.raises(ValueError, match="'deg' or 'rad'"):
        load_project(tmp_path / "bad.robotol.json")


def _angle_headers(model):
    return [model.headerData(c, H) for c in range(model.columnCount())
            if "[°]" in str(model.headerData(c, H)) or "[rad]" in str(model.headerData(c, H))]


def test_the_unit_setting_reaches_every_table_and_is_undoable(qtbot, window):
    window.build_result_panels()
    study = window.document.project.main
    check = check_study(replace(study, poses=study.poses[:1]), levels=2, keep_distances=True)
    window.sig_check_result_ready.emit(replace(study, poses=study.poses[:1]), check)
    results = window.results_panel.panel
    # The window prepares a shown pose's combinations in its worker: show it, wait for the table.
    window.show_tab("Results")
    qtbot.waitUntil(lambda: results.model.columnCount() > 0, timeout=30_000)
    sheets = [m for m in window.sheet_models() if _angle_headers(m)]
    assert {m.sheet_name for m in sheets} >= {"D-H table"}
    window.action_radians.trigger()
    assert window.document.project.display.angle_unit == "rad"
    assert window.isWindowModified()
    for model in sheets:
        assert all("[rad" in h for h in _angle_headers(model)), model.sheet_name
        assert not any("°" in h for h in _angle_headers(model)), model.sheet_name
    for panel in (window.allocation_panel.panel, window.transfer_panel.panel, results):
        assert panel._angle_unit == "rad"
    assert results.summary.horizontalHeaderItem(SUMMARY_JOINTS).text() == "q1 [rad]"
    assert results.model.headerData(0, H).endswith("[rad]")
    window.action_undo.trigger()
    assert window.document.project.display.angle_unit == "deg"
    assert window.action_degrees.isChecked()
    assert results.summary.horizontalHeaderItem(SUMMARY_JOINTS).text() == "q1 [°]"
    assert all("[°" in h for h in _angle_headers(window.dh_model))


def test_a_project_saved_in_radians_opens_in_radians(qtbot, window, tmp_path):
    path = tmp_path / "rad.robotol.json"
    save_project(replace(load_project("sample:robot-a"), display=DisplaySettings("rad")), path)
    window.open_path(str(path))
    assert window.angle_unit == "rad"
    assert window.action_radians.isChecked()
    assert not window.isWindowModified()
    assert all("[rad" in h for h in _angle_headers(window.dh_model))


def test_the_cli_check_text_follows_the_unit():
    study = load_project("sample:robot-a").main
    result = check_study(replace(study, poses=study.poses[:1]), levels=2)
    q = study.poses[0]
    assert "q [°]" in format_report(result)
    assert f"{math.degrees(q[1]):7.2f}" in format_report(result, "deg")
    text = format_report(result, "rad")
    assert "q [rad]" in text
    assert f"{q[1]:7.4f}" in text
