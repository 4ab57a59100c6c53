"""The orientation limit (RobotStudy.max_angle) in the sheets: every edit keeps it, and the
Settings and Family sheets show and edit it in the project's angle unit (issue 19 item 3)."""

from __future__ import annotations

import dataclasses
import math

import pytest
from PySide6.QtCore import Qt

from robotol.app.gui.models.family import FamilyModel
from robotol.app.gui.models.poses import PosesModel
from robotol.app.gui.models.robot_table import DHTableModel
from robotol.app.gui.models.settings_model import ORIENTATION_LIMIT, SettingsModel
from robotol.app.gui.project_document import ProjectDocument
from robotol.core.io.project import load_project, save_project

ROLE = Qt.ItemDataRole
LIMIT = math.radians(0.08)


def limited():
    project = load_project("sample:robot-a")
    return project.replace_study(0, dataclasses.replace(project.main, max_angle=LIMIT))


@pytest.fixture
def document(qapp):
    return ProjectDocument(limited(), None, source="sample:robot-a")


def _column(model, title):
    for column in range(model.columnCount()):
        if model.headerData(column, Qt.Orientation.Horizontal).split(" [")[0] == title:
            return column
    raise AssertionError(f"no column {title!r} in {model.sheet_name}")


@pytest.mark.parametrize("edit", [
    "pose", "insert pose", "remove pose", "radius", "tool", "convention", "dh cell", "insert joint",
    "remove joint", "rename", "family rename", "family radius", "family insert",
])
def test_every_edit_keeps_the_orientation_limit(document, edit):
    before = document.project
    if edit.startswith("family"):
        model = FamilyModel(document)
        if edit == "family rename":
            assert model.setData(model.index(0, _column(model, "Robot")), "robot-z")
        elif edit == "family radius":
            assert model.setData(model.index(0, _column(model, "r")), "0.4")
        else:
            assert model.insertRows(1, 1)
            assert document.project.studies[1].max_angle == LIMIT
    elif edit in ("pose", "insert pose", "remove pose"):
        model = PosesModel(document)
        if edit == "pose":
            assert model.setData(model.index(0, 1), "12")
        elif edit == "insert pose":
            assert model.insertRows(0, 1)
        else:
            assert model.removeRows(0, 1)
    elif edit in ("dh cell", "insert joint", "remove joint"):
        model = DHTableModel(document)
        if edit == "dh cell":
            assert model.setData(model.index(1, _column(model, "a")), "400")
        elif edit == "insert joint":
            assert model.insertRows(2, 1)
        else:
            assert model.removeRows(5, 1)
    else:
        model = SettingsModel(document)
        row, text = {"radius": ("Sphere radius r", "0.4"), "tool": ("Tool z", "12"),
                     "convention": ("D-H convention", "modified"), "rename": ("Robot name", "robot-z")}[edit]
        assert model.setData(model.index(model.row_of(row), 1), text)
    assert document.project != before  # the edit happened
    assert document.project.main.max_angle == LIMIT


def test_settings_shows_and_edits_the_limit_in_the_angle_unit(document):
    model = SettingsModel(document)
    row = model.row_of(ORIENTATION_LIMIT)
    value, unit = model.index(row, 1), model.index(row, 2)
    assert model.data(value) == "0.08"
    assert model.data(unit) == "°"
    assert model.setData(value, "0,1")
    assert document.project.main.max_angle == pytest.approx(math.radians(0.1), rel=1e-15)
    model.set_angle_unit("rad")
    assert model.data(unit) == "rad"
    assert float(model.data(value)) == pytest.approx(math.radians(0.1), rel=1e-5)
    assert model.setData(value, "0.002")
    assert document.project.main.max_angle == 0.002
    assert model.setData(value, "")  # empty: no limit, the position only
    assert document.project.main.max_angle is None
    assert model.data(value) == ""
    document.undo_stack.undo()
    assert document.project.main.max_angle == 0.002
    document.undo_stack.undo()
    model.set_angle_unit("deg")
    assert document.project.main.max_angle == pytest.approx(math.radians(0.1), rel=1e-15)


@pytest.mark.parametrize(("text", "reason"), [
    ("-0.5", "must be > 0 and at most 180 °"), ("0", "must be > 0"), ("181", "at most 180 °"),
    ("1,2,3", "not a number"),
])
def test_an_invalid_limit_is_a_pink_cell_with_its_text_and_one_undo_step(qtbot, document, text, reason):
    model = SettingsModel(document)
    row = model.row_of(ORIENTATION_LIMIT)
    index = model.index(row, 1)
    before = document.project
    with qtbot.waitSignal(model.sig_edit_rejected, timeout=1000) as blocker:
        assert not model.setData(index, text)
    assert document.project is before
    assert blocker.args[0].startswith(f"Settings, {ORIENTATION_LIMIT}")
    assert reason in blocker.args[0]
    assert model.data(index, ROLE.DisplayRole) == text  # the typed text is kept
    assert model.data(index, ROLE.BackgroundRole) is not None  # pink
    assert model.invalid_cells()
    document.undo_stack.undo()
    assert model.pending(row, 1) is None
    assert model.data(index, ROLE.DisplayRole) == "0.08"


def test_family_shows_and_edits_each_robots_limit(document):
    model = FamilyModel(document)
    column = _column(model, "Orientation limit")
    assert model.headerData(column, Qt.Orientation.Horizontal) == "Orientation limit [°]"
    assert model.insertRows(1, 1)
    assert model.setData(model.index(1, column), "0.2")
    assert model.setData(model.index(0, column), "")
    studies = document.project.studies
    assert studies[0].max_angle is None
    assert studies[1].max_angle == pytest.approx(math.radians(0.2), rel=1e-15)
    assert model.data(model.index(0, column)) == ""
    assert model.data(model.index(1, column)) == "0.2"
    assert not model.setData(model.index(1, column), "-1")
    assert "orientation limit must be > 0" in model.pending(1, column)[1]


def test_robots_added_from_another_project_keep_their_limit(window, tmp_path):
    path = tmp_path / "other.robotol.json"
    save_project(limited(), path)
    assert window.add_robots_from(str(path))
    added = window.document.project.studies[1]
    assert added.robot.name == "robot-a-2"  # renamed: the window's robot is robot-a
    assert added.max_angle == LIMIT
