"""File → Import URDF… in the window, on real robot descriptions of ``example-robot-data``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from PySide6.QtWidgets import QMessageBox

from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.settings import AppSettings
from robotol.app.gui.urdf_import import URDFImportChoice, URDFImportDialog
from robotol.core.io.urdf import DEFAULT_TOLERANCES, import_urdf, urdf_links
from robotol.core.model import RobotStudy
from robotol.core.serial.chain import ChainRobot
from robotol.core.serial.kinematics import forward
from tests.core.test_urdf import independent_fk, robots_dir

UR5 = "ur_description/urdf/ur5_robot.urdf"
PANDA = "panda_description/urdf/panda.urdf"


@pytest.fixture
def window(qtbot):
    win = MainWindow("sample:robot-a", AppSettings())
    qtbot.addWidget(win)
    win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    win.shown_errors = []
    win.show_error = lambda title, text: win.shown_errors.append((title, text))
    yield win
    win.runner.shutdown()


def take_defaults(window, seen):
    """Replace the import dialog by the real dialog, accepted as it opens (what it offered in ``seen``)."""

    def ask(file_name, links):
        dialog = URDFImportDialog(file_name, links, window.angle_unit, window)
        seen.append((links, dialog))
        return dialog.choice()

    window.ask_urdf_choice = ask


@pytest.mark.parametrize(("file", "tip", "dof"), [(UR5, "tool0", 6), (PANDA, "panda_hand_tcp", 7)])
def test_import_offers_the_links_and_opens_an_unsaved_chain_project(window, file, tip, dof):
    path = robots_dir() / file
    seen: list = []
    take_defaults(window, seen)
    assert window.import_urdf(str(path))
    links, dialog = seen[0]
    assert dialog.base_combo.currentText() == links.base
    assert dialog.tip_combo.currentText() == tip  # the tool frame among several leaves
    assert [dialog.tip_combo.itemText(i) for i in range(dialog.tip_combo.count())] == list(links.tips)
    project = window.document.project
    robot = project.main.robot
    assert isinstance(robot, ChainRobot)
    assert robot.dof == dof
    assert window.document.dirty
    assert window.document.path is None
    assert window.sheet_view("Robot").model() is window.chain_model
    assert window.chain_model.rowCount() == dof
    # The same robot as the core import with the same defaults (the dialog's exact defaults).
    assert robot == import_urdf(path, links.base, tip, DEFAULT_TOLERANCES).robot
    # And its FK is the URDF's own, composed independently, at a pose.
    q = np.array(project.main.poses[1])
    assert np.allclose(forward(robot, q)[:3, 3], independent_fk(path, links.base, tip, q)[:3, 3],
                       atol=1e-9)


def test_the_dialog_turns_typed_angle_defaults_into_radians(qtbot):
    links = urdf_links(robots_dir() / UR5)
    dialog = URDFImportDialog("ur5_robot.urdf", links, "deg")
    qtbot.addWidget(dialog)
    assert dialog.choice().defaults == dict(DEFAULT_TOLERANCES)
    dialog.tolerances.boxes["length"].setValue(0.02)
    dialog.tolerances.boxes["angle"].setValue(0.01)
    dialog.tolerances.boxes["joint"].setValue(0.005)
    dialog.tip_combo.setCurrentText("ee_link")
    choice = dialog.choice()
    assert choice.tip == "ee_link"
    assert choice.length == 0.02
    assert choice.angle == pytest.approx(math.radians(0.01), rel=1e-12)
    assert choice.joint == pytest.approx(math.radians(0.005), rel=1e-12)
    assert "°" in dialog.tolerances.boxes["angle"].suffix()
    rad = URDFImportDialog("ur5_robot.urdf", links, "rad")
    qtbot.addWidget(rad)
    rad.tolerances.boxes["joint"].setValue(0.001)
    assert rad.choice().joint == pytest.approx(0.001)


def test_chosen_defaults_reach_the_tolerances(window):
    path = robots_dir() / UR5
    window.ask_urdf_choice = lambda name, links: URDFImportChoice(links.base, "tool0", 0.02, 0.0, 1e-3)
    assert window.import_urdf(str(path))
    robot = window.document.project.main.robot
    assert all(j.tolerance("q").upper == 1e-3 for j in robot.joints)
    assert not any(j.tolerance(n).upper for j in robot.joints for n in ("roll", "pitch", "yaw"))
    assert {j.tolerance(n).upper for j in robot.joints for n in ("tx", "ty", "tz")} <= {0.0, 0.02}


def test_cancelling_the_dialog_or_the_save_prompt_keeps_the_project(window):
    before = window.document.project
    window.ask_urdf_choice = lambda name, links: None
    assert not window.import_urdf(str(robots_dir() / UR5))
    window.ask_urdf_choice = lambda name, links: URDFImportChoice(links.base, "tool0")
    window.document.apply(before.replace_study(0, RobotStudy(before.main.robot, 2.0, before.main.poses)),
                          "edit")
    edited = window.document.project
    window.ask_save_changes = lambda: QMessageBox.StandardButton.Cancel
    assert not window.import_urdf(str(robots_dir() / UR5))
    assert window.document.project is edited
    assert not window.shown_errors


@pytest.mark.parametrize(("text", "message"), [
    ("<robot name='r'><link name='a'/", "not well-formed XML"),
    ("<robot name='r'><link name='a'/><link name='b'/><link name='c'/>"
     "<joint name='j' type='floating'><parent link='a'/><child link='b'/></joint>"
     "<joint name='k' type='revolute'><parent link='b'/><child link='c'/>"
     "<limit lower='-1' upper='1'/></joint></robot>", "floating joint cannot be imported"),
    # one fixed joint and nothing that moves: refused, never "PASS 0.000000 mm" (issue 27 item 9)
    ("<robot name='r'><link name='a'/><link name='c'/>"
     "<joint name='f' type='fixed'><parent link='a'/><child link='c'/>"
     "<origin xyz='0.1 0 0'/></joint></robot>", "no revolute, continuous or prismatic joint"),
])
def test_a_file_the_parser_refuses_shows_its_message_naming_the_file(window, tmp_path, text, message):
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    window.ask_urdf_choice = lambda name, links: URDFImportChoice(links.base or "a", links.tip or "c")
    before = window.document.project
    assert not window.import_urdf(str(path))
    title, shown = window.shown_errors[-1]
    assert title == "Cannot import URDF"
    assert str(path) in shown
    assert message in shown
    assert window.document.project is before


def test_a_mimic_joint_is_refused_naming_it(window):
    path = robots_dir() / PANDA
    window.ask_urdf_choice = lambda name, links: URDFImportChoice(links.base, "panda_rightfinger")
    assert not window.import_urdf(str(path))
    title, shown = window.shown_errors[-1]
    assert "mimic" in shown
    assert str(path) in shown


def test_the_file_menu_offers_the_import(window, monkeypatch):
    from PySide6.QtWidgets import QFileDialog

    asked = []
    monkeypatch.setattr(QFileDialog, "getOpenFileName",
                        staticmethod(lambda *a, **k: (asked.append(a) or "", "")))
    file_menu = window.menuBar().actions()[0].menu()
    assert window.action_import_urdf in file_menu.actions()
    window.action_import_urdf.trigger()
    assert asked
    assert "URDF" in asked[0][1]
