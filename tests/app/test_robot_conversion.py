"""Robot → Convert to D-H table… / Convert to chain form in the window (one undo step each).

Oracles: the URDF's own kinematics composed with scipy (tests.core.test_urdf.independent_fk),
the tool point of the robot before the conversion, and the parallel joint axes found by finite
differences of the tool frame's orientation (not by the converter's geometry).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from PySide6.QtWidgets import QMessageBox

from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.robot_conversion import ConvertToDHDialog, DHConversionChoice, typical_tolerances
from robotol.app.gui.settings import AppSettings
from robotol.app.gui.urdf_import import URDFImportDialog
from robotol.core.io.project import load_sample
from robotol.core.io.urdf import DEFAULT_TOLERANCES
from robotol.core.serial.chain import ChainRobot, dh_to_chain
from robotol.core.serial.kinematics import forward, tool_position
from tests.core.test_urdf import independent_fk, robots_dir

UR5 = "ur_description/urdf/ur5_robot.urdf"


@pytest.fixture
def window(qtbot):
    win = MainWindow("sample:robot-a", AppSettings())
    qtbot.addWidget(win)
    win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    win.shown_errors = []
    win.show_error = lambda title, text: win.shown_errors.append((title, text))
    yield win
    win.runner.shutdown()


def import_ur5(window):
    window.ask_urdf_choice = lambda name, links: URDFImportDialog(name, links, window.angle_unit,
                                                                  window).choice()
    assert window.import_urdf(str(robots_dir() / UR5))
    assert isinstance(window.document.project.main.robot, ChainRobot)


def accept_dialog(window, seen, edit=None):
    """Replace the conversion dialog by the real dialog, accepted as it opens (after ``edit``)."""

    def ask(robot):
        dialog = ConvertToDHDialog(robot.name, typical_tolerances(robot), window.angle_unit, window)
        if edit is not None:
            edit(dialog)
        seen.append(dialog)
        return dialog.choice()

    window.ask_dh_conversion = ask


def tool_points(robot, poses):
    return np.array([tool_position(robot, np.asarray(q, dtype=float)) for q in poses])


def parallel_pairs(robot, q, h=1e-6):
    """Pairs (i, i+1) (from 1) of consecutive joints whose world axes are parallel at ``q``.

    Each axis is the angular velocity of the tool frame when joint i alone moves (central
    differences of the rotation), independent of any D-H construction.
    """
    axes = []
    for i in range(robot.dof):
        dq = np.zeros(robot.dof)
        dq[i] = h
        r1, r0 = forward(robot, q + dq)[:3, :3], forward(robot, q - dq)[:3, :3]
        w = r1 @ r0.T
        axis = np.array([w[2, 1] - w[1, 2], w[0, 2] - w[2, 0], w[1, 0] - w[0, 1]])
        axes.append(axis / np.linalg.norm(axis))
    return [(i + 1, i + 2) for i in range(robot.dof - 1)
            if np.linalg.norm(np.cross(axes[i], axes[i + 1])) < 1e-6]


def test_ur5_to_dh_keeps_the_tool_point_and_undo_restores_the_chain(window, qtbot):
    import_ur5(window)
    study = window.document.project.main
    chain = study.robot
    assert window.action_convert_dh.isEnabled()
    assert not window.action_convert_chain.isEnabled()
    seen: list = []
    accept_dialog(window, seen)
    steps = window.document.undo_stack.count()
    window.action_convert_dh.trigger()
    assert window.shown_errors == []
    # the dialog offered the import's defaults (they are the UR5's typical tolerances)
    dialog = seen[0]
    assert dialog.convention_combo.currentText() == "standard"
    assert dialog.choice() == DHConversionChoice("standard", **DEFAULT_TOLERANCES)
    assert dialog.tolerances.boxes["angle"].suffix() == " °"
    angle_box = dialog.tolerances.boxes["angle"]
    assert angle_box.value() == pytest.approx(math.degrees(DEFAULT_TOLERANCES["angle"]), abs=1e-6)

    assert window.document.undo_stack.count() == steps + 1
    converted = window.document.project.main
    robot = converted.robot
    assert not isinstance(robot, ChainRobot)
    assert robot.convention == "standard"
    assert robot.name == chain.name
    assert converted.poses == study.poses
    assert window.sheet_view("Robot").model() is window.dh_model
    assert window.dh_model.rowCount() == 6
    assert not window.action_convert_dh.isEnabled()
    assert window.action_convert_chain.isEnabled()
    # the tool point at every survey pose: as before, and as the URDF's own kinematics
    before, after = tool_points(chain, study.poses), tool_points(robot, study.poses)
    assert np.abs(after - before).max() < 1e-9
    for q, point in zip(study.poses, after, strict=True):
        urdf = independent_fk(robots_dir() / UR5, None, "tool0", np.asarray(q))
        assert np.abs(point - urdf[:3, 3]).max() < 1e-9
    # the status bar names the rows with Hayati's beta: exactly UR5's parallel consecutive axes
    message = window.statusBar().currentMessage()
    pairs = parallel_pairs(chain, np.array(study.poses[0], dtype=float))
    assert pairs == [(2, 3), (3, 4)]  # shoulder lift, elbow and wrist 1
    assert message.count("beta") == len(pairs) + 1  # "Hayati's beta" and one per row
    for i, j in pairs:
        assert f"beta{i} (joints {i} and {j})" in message
    # the defaults sit on the D-H table: every revolute q, the beta rows' alpha and beta
    assert all(j.tolerances["q"].upper == DEFAULT_TOLERANCES["joint"] for j in robot.joints)
    for i, _ in pairs:
        assert robot.joints[i - 1].tolerances["beta"].upper == DEFAULT_TOLERANCES["angle"]

    window.document.undo_stack.undo()
    assert window.document.project.main.robot == chain
    assert window.sheet_view("Robot").model() is window.chain_model
    assert window.action_convert_dh.isEnabled()
    window.document.undo_stack.redo()
    assert window.document.project.main.robot == robot


def test_modified_convention_and_typed_defaults(window, qtbot):
    import_ur5(window)
    window.set_angle_unit("rad")
    chain = window.document.project.main.robot

    def edit(dialog):
        dialog.convention_combo.setCurrentText("modified")
        dialog.tolerances.boxes["length"].setValue(0.02)
        dialog.tolerances.boxes["angle"].setValue(0.0005)
        dialog.tolerances.boxes["joint"].setValue(0.0002)

    seen: list = []
    accept_dialog(window, seen, edit)
    assert window.convert_to_dh()
    assert seen[0].tolerances.boxes["angle"].suffix() == " rad"
    robot = window.document.project.main.robot
    assert robot.convention == "modified"
    assert all(j.tolerances["q"].upper == pytest.approx(0.0002, abs=1e-15) for j in robot.joints)
    assert {t.upper for j in robot.joints for n, t in j.tolerances.items() if n in ("d", "a")} == {0.02}
    assert {t.upper for j in robot.joints for n, t in j.tolerances.items() if n == "beta"} == {0.0005}
    poses = window.document.project.main.poses
    assert np.abs(tool_points(robot, poses) - tool_points(chain, poses)).max() < 1e-9
    assert "beta" in window.statusBar().currentMessage()


def test_cancelled_dialog_changes_nothing(window):
    import_ur5(window)
    project, steps = window.document.project, window.document.undo_stack.count()
    window.ask_dh_conversion = lambda robot: None
    assert not window.convert_to_dh()
    assert window.document.project is project
    assert window.document.undo_stack.count() == steps


def test_typical_tolerances_are_the_medians_by_kind():
    robot = load_sample("robot-a").main.robot
    # robot A: d ±0.15, ±0.1, ±0.1 and a ±0.1, ±0.15, ±0.1 -> 0.1; q ±0.000393 ×3, ±0.000314 ×3
    typical = typical_tolerances(dh_to_chain(robot))
    assert typical == {"length": 0.1, "angle": DEFAULT_TOLERANCES["angle"],
                       "joint": pytest.approx((0.000393 + 0.000314) / 2, abs=1e-15)}
    assert typical_tolerances(robot) == typical


def test_robot_a_to_chain_and_back(window):
    project = window.document.project
    original = project.main.robot
    assert window.action_convert_chain.isEnabled()
    assert not window.action_convert_dh.isEnabled()
    steps = window.document.undo_stack.count()
    window.action_convert_chain.trigger()
    assert window.document.undo_stack.count() == steps + 1
    chain = window.document.project.main.robot
    assert isinstance(chain, ChainRobot)
    assert chain == dh_to_chain(original)
    assert chain.tolerances() == {  # every tolerance kept, renamed d->tz, a->tx
        {"d": "tz", "a": "tx"}.get(pid.rstrip("0123456789"), pid.rstrip("0123456789"))
        + pid[len(pid.rstrip("0123456789")):]: tol for pid, tol in original.tolerances().items()}
    assert window.sheet_view("Robot").model() is window.chain_model
    assert window.chain_model.rowCount() == 6
    poses = project.main.poses
    rng = np.random.default_rng(7)
    random_poses = [rng.uniform(-math.pi, math.pi, 6) for _ in range(5)]
    for qs in (poses, random_poses):
        assert np.abs(tool_points(chain, qs) - tool_points(original, qs)).max() < 1e-9
    assert "every tolerance kept" in window.statusBar().currentMessage()

    window.ask_dh_conversion = lambda robot: DHConversionChoice("standard", **typical_tolerances(robot))
    window.action_convert_dh.trigger()
    back = window.document.project.main.robot
    assert not isinstance(back, ChainRobot)
    for qs in (poses, random_poses):
        assert np.abs(tool_points(back, qs) - tool_points(original, qs)).max() < 1e-9
    # robot A's axes 2 and 3 are parallel: the way back uses Hayati's beta there
    assert parallel_pairs(original, np.array(poses[0], dtype=float)) == [(2, 3)]
    assert "beta2 (joints 2 and 3)" in window.statusBar().currentMessage()
    window.document.undo_stack.undo()
    window.document.undo_stack.undo()
    assert window.document.project.main.robot == original
    assert window.sheet_view("Robot").model() is window.dh_model


def test_conversions_are_disabled_on_the_start_page(qtbot):
    win = MainWindow(None, AppSettings())
    qtbot.addWidget(win)
    assert win.welcome_visible
    assert not win.action_convert_dh.isEnabled()
    assert not win.action_convert_chain.isEnabled()
    win.runner.shutdown()
