"""The window's chain table shows and edits the joints' names (issue 19 item 2)."""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QMessageBox

from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.models.chain_table import ChainTableModel
from robotol.app.gui.project_document import ProjectDocument
from robotol.app.gui.settings import AppSettings
from robotol.core.io.project import save_project
from robotol.core.io.urdf import import_urdf, urdf_project
from tests.app.test_chain_window import column, type_into
from tests.core.test_urdf import robots_dir

ROLE = Qt.ItemDataRole
UR5_NAMES = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
             "wrist_2_joint", "wrist_3_joint"]


def ur5_project():
    imported = import_urdf(robots_dir() / "ur_description/urdf/ur5_robot.urdf", None, "tool0")
    return urdf_project(imported, "ur5_robot.urdf", poses=3)


@pytest.fixture
def ur5_window(qtbot, tmp_path):
    path = tmp_path / "ur5.robotol.json"
    save_project(ur5_project(), path)
    win = MainWindow(str(path), AppSettings())
    qtbot.addWidget(win)
    win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    win.show_error = lambda title, text: None
    win.show()
    qtbot.waitExposed(win)
    yield win
    win.runner.shutdown()


def test_the_chain_model_with_names_passes_the_qt_model_tester(qtmodeltester):
    model = ChainTableModel(ProjectDocument(ur5_project()))
    qtmodeltester.check(model)
    assert model.headerData(0, Qt.Orientation.Horizontal) == "Name"


def test_the_window_shows_the_urdf_joint_names(ur5_window):
    model = ur5_window.chain_model
    assert ur5_window.sheet_view("Robot").model() is model
    name = column(model, "Name")
    assert [model.data(model.index(r, name)) for r in range(model.rowCount())] == UR5_NAMES
    assert model.headerData(2, Qt.Orientation.Vertical) == "joint 3"


def test_a_name_typed_in_is_one_undo_step(qtbot, ur5_window):
    window, model = ur5_window, ur5_window.chain_model
    before = window.document.project
    steps = window.document.undo_stack.count()
    type_into(qtbot, window.dh_view, 2, column(model, "Name"), "  elbow  ")
    joints = window.document.project.main.robot.chain_joints
    assert joints[2].name == "elbow"
    assert [j.name for j in joints[:2]] == UR5_NAMES[:2]
    assert window.document.project.main.robot.tolerances() == before.main.robot.tolerances()
    assert window.document.undo_stack.count() == steps + 1
    window.action_undo.trigger()
    assert window.document.project == before
    assert model.setData(model.index(0, column(model, "Name")), "")  # emptied: no name
    assert window.document.project.main.robot.chain_joints[0].name == ""


@pytest.mark.parametrize(("text", "why"), [("x" * 10_000, "10,000 characters"),
                                           ("bell\x07ringer", "non-printable")])
def test_a_hostile_name_is_refused_naming_the_joint(ur5_window, text, why):
    window, model = ur5_window, ur5_window.chain_model
    before = window.document.project
    name = column(model, "Name")
    assert not model.setData(model.index(2, name), text)
    assert window.document.project == before
    pending = model.pending(2, name)
    assert pending is not None
    assert "Chain table, joint 3, Name" in pending[1]
    assert "joint 3: name" in pending[1]
    assert why in pending[1]
