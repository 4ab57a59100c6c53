"""Robots in chain (URDF) form in the window: the Robot tab's chain table and the jobs on them."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QAbstractItemView, QLineEdit, QMessageBox

from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.models.chain_table import ChainTableModel, parse_axis
from robotol.app.gui.project_document import ProjectDocument
from robotol.app.gui.settings import AppSettings
from robotol.core.io.project import load_sample, save_project
from robotol.core.model import RobotStudy
from robotol.core.serial.chain import ChainRobot, dh_to_chain
from robotol.core.serial.check import check_study

ROLE = Qt.ItemDataRole


def chain_of(project):
    """``project`` with every serial robot in chain form (exactly the same kinematics)."""
    return replace(project, studies=tuple(s.with_robot(dh_to_chain(s.robot)) for s in project.studies))


def column(model, title):
    for c in range(model.columnCount()):
        if model.headerData(c, Qt.Orientation.Horizontal).split(" [")[0] == title:
            return c
    raise AssertionError(title)


def type_into(qtbot, view, row, col, text):
    view.setFocus()
    view.setCurrentIndex(view.model().index(row, col))
    qtbot.keyClick(view, Qt.Key.Key_F2)
    editor = view.focusWidget()
    assert isinstance(editor, QLineEdit)
    editor.selectAll()
    qtbot.keyClicks(editor, text)
    qtbot.keyClick(editor, Qt.Key.Key_Return)
    qtbot.waitUntil(lambda: view.state() != QAbstractItemView.State.EditingState, timeout=2000)


@pytest.fixture
def chain_window(qtbot, tmp_path):
    path = tmp_path / "robot-a-chain.robotol.json"
    save_project(chain_of(load_sample("robot-a")), path)
    win = MainWindow(str(path), AppSettings())
    qtbot.addWidget(win)
    win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    shown = []
    win.show_error = lambda title, text: shown.append((title, text))
    win.shown_errors = shown
    win.show()
    qtbot.waitExposed(win)
    yield win
    win.runner.shutdown()


@pytest.mark.parametrize("split", [False, True])
def test_chain_model_passes_qt_model_tester(qtmodeltester, split):
    document = ProjectDocument(chain_of(load_sample("robot-a")))
    model = ChainTableModel(document)
    model.set_split_tolerances(split)
    qtmodeltester.check(model)
    assert model.rowCount() == 6


def test_each_sheet_shows_only_its_own_form():
    dh = ProjectDocument(load_sample("robot-a"))
    assert ChainTableModel(dh).rowCount() == 0
    from robotol.app.gui.models.robot_table import DHTableModel

    assert DHTableModel(ProjectDocument(chain_of(load_sample("robot-a")))).rowCount() == 0
    with pytest.raises(ValueError, match="not shown in the Chain table"):
        ChainTableModel(dh)._insert_rows(dh.project, 0, 1)


def test_headers_carry_units_in_the_angle_unit():
    model = ChainTableModel(ProjectDocument(chain_of(load_sample("robot-a"))))
    headers = [model.headerData(c, Qt.Orientation.Horizontal) for c in range(model.columnCount())]
    assert headers[:11] == ["Name", "Type", "Axis", "tx [mm]", "ty [mm]", "tz [mm]", "roll [°]", "pitch [°]",
                            "yaw [°]", "q min [°|mm]", "q max [°|mm]"]
    assert headers[11:] == ["±tx [mm]", "±ty [mm]", "±tz [mm]", "±roll [°]", "±pitch [°]", "±yaw [°]",
                            "±q [°|mm]", "Factors"]
    model.set_angle_unit("rad")
    assert model.headerData(6, Qt.Orientation.Horizontal) == "roll [rad]"


def test_cells_show_the_dh_numbers_under_their_chain_names():
    project = chain_of(load_sample("robot-a"))
    dh = load_sample("robot-a").main.robot
    model = ChainTableModel(ProjectDocument(project))
    for row, joint in enumerate(dh.joints):
        assert model.data(model.index(row, column(model, "tz")), ROLE.EditRole) == joint.d
        assert model.data(model.index(row, column(model, "tx")), ROLE.EditRole) == joint.a
        assert model.data(model.index(row, column(model, "roll")), ROLE.EditRole) == \
            pytest.approx(math.degrees(joint.alpha), abs=1e-12)
        tol = joint.tolerance("q")
        shown = model.data(model.index(row, column(model, "±q")), ROLE.EditRole)
        assert shown == pytest.approx(math.degrees(tol.upper), rel=1e-15)
        assert model.data(model.index(row, column(model, "Axis"))) == "0 0 1"
        assert model.data(model.index(row, column(model, "Factors"))) == \
            "yaw · q · tz · tx · ty · roll · pitch"
    factors = model.index(0, column(model, "Factors"))
    assert not model.flags(factors) & Qt.ItemFlag.ItemIsEditable


def test_parse_axis_takes_spaces_commas_and_semicolons():
    assert parse_axis("0 0 1") == (0.0, 0.0, 1.0)
    assert parse_axis("0, -1, 0") == (0.0, -1.0, 0.0)
    assert parse_axis("0; 0,6; 0,8") == (0.0, 0.6, 0.8)
    assert parse_axis("(1,0,0)") == (1.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="three numbers"):
        parse_axis("0 1")


def test_the_window_opens_a_chain_project_in_the_chain_table(chain_window):
    window = chain_window
    assert window.sheet_view("Robot").model() is window.chain_model
    assert window.chain_model.rowCount() == 6
    assert window.dh_model.rowCount() == 0
    window.open_path("sample:robot-a")  # a D-H project: the D-H table comes back
    assert window.sheet_view("Robot").model() is window.dh_model
    assert window.dh_model.rowCount() == 6


def test_keyboard_edits_validate_and_undo(qtbot, chain_window):
    window = chain_window
    view, model = window.dh_view, window.chain_model
    before = window.document.project
    type_into(qtbot, view, 1, column(model, "ty"), "2,5")  # a decimal comma
    assert window.document.project.main.robot.joints[1].ty == 2.5
    type_into(qtbot, view, 1, column(model, "±pitch"), "-0.01/0.02")
    tol = window.document.project.main.robot.joints[1].tolerance("pitch")
    assert tol.lower == pytest.approx(math.radians(-0.01))
    assert tol.upper == pytest.approx(math.radians(0.02))
    type_into(qtbot, view, 2, column(model, "Axis"), "0 3 4")
    assert window.document.project.main.robot.joints[2].axis == (0.0, 0.6, 0.8)
    window.action_undo.trigger()
    window.action_undo.trigger()
    window.action_undo.trigger()
    assert window.document.project == before

    # An invalid entry: red, with the reason; jobs refuse while it is there; undo clears it.
    type_into(qtbot, view, 0, column(model, "Axis"), "0 0 0")
    assert window.document.project == before
    pending = model.pending(0, column(model, "Axis"))
    assert pending is not None
    assert "axis must not be zero" in pending[1]
    assert "Chain table, joint 1, Axis" in pending[1]
    assert window.sheet_view("Robot") is window.tabs.currentWidget()
    assert window.tabs.tabText(window.tabs.indexOf(window.dh_view)) == "Robot (1 invalid)"
    window.action_check.trigger()
    assert window.shown_errors[-1][0] == "Invalid cells"
    assert not window.runner.busy
    window.action_undo.trigger()
    assert model.pending(0, column(model, "Axis")) is None


def test_insert_and_delete_rows_keep_the_poses_in_step(qtbot, chain_window):
    window = chain_window
    view = window.dh_view
    view.setCurrentIndex(window.chain_model.index(2, 0))
    window.action_insert_rows.trigger()
    study = window.document.project.main
    assert isinstance(study.robot, ChainRobot)
    assert study.robot.dof == 7
    assert all(len(q) == 7 for q in study.poses)
    window.action_undo.trigger()
    assert window.document.project.main.robot.dof == 6


def test_check_allocate_autofix_and_monte_carlo_run_on_a_chain_robot(qtbot, chain_window):
    window = chain_window
    study = window.document.project.main
    with qtbot.waitSignal(window.sig_check_result_ready, timeout=60_000) as blocker:
        window.action_check.trigger()
    oracle = check_study(load_sample("robot-a").main, levels=3)  # the D-H form, directly
    assert blocker.args[1].max_distance == pytest.approx(oracle.max_distance, abs=1e-9)
    with qtbot.waitSignal(window.sig_allocation_ready, timeout=60_000) as blocker:
        window.action_allocate.trigger()
    allocated = blocker.args[0]
    assert isinstance(allocated.robot, ChainRobot)
    window.action_apply.trigger()
    assert window.document.project.main.robot.tolerances() == allocated.robot.tolerances()
    assert window.sheet_view("Robot").model() is window.chain_model
    with qtbot.waitSignal(window.sig_autofix_ready, timeout=120_000) as blocker:
        window.action_autofix.trigger()
    assert blocker.args[0].check.passed
    from robotol.core.serial.monte_carlo_study import MonteCarloSettings

    with qtbot.waitSignal(window.jobs.sig_monte_carlo_ready, timeout=60_000) as blocker:
        window.run_monte_carlo(MonteCarloSettings(samples=2000, seed=1))
    assert blocker.args[0] is not None
    assert study.robot.name == window.document.project.main.robot.name
    assert not [e for e in window.shown_errors if e[0] != "Invalid cells"]


def test_a_family_with_a_chain_member_loads_and_each_robot_shows_in_its_form(qtbot, tmp_path):
    family = load_sample("robot-family")
    mixed = family.replace_study(1, family.studies[1].with_robot(dh_to_chain(family.studies[1].robot)))
    path = tmp_path / "mixed.robotol.json"
    save_project(mixed, path)
    window = MainWindow(str(path), AppSettings())
    qtbot.addWidget(window)
    assert window.sheet_view("Robot").model() is window.dh_model
    window.select_robot(1)
    assert window.sheet_view("Robot").model() is window.chain_model
    assert window.chain_model.rowCount() == mixed.studies[1].robot.dof
    family_model = window.family_model
    conventions = [family_model.data(family_model.index(r, family_model.columnCount() - 1))
                   for r in range(family_model.rowCount())]
    assert conventions[1] == "chain (URDF)"
    assert conventions[0] == mixed.studies[0].robot.convention
    settings = window.settings_model
    row = settings.row_of("D-H convention")
    assert settings.data(settings.index(row, 1)) == "chain (URDF)"
    assert not settings.flags(settings.index(row, 1)) & Qt.ItemFlag.ItemIsEditable
    window.select_robot(0)
    assert window.sheet_view("Robot").model() is window.dh_model
    window.runner.shutdown()


def test_workbook_export_of_a_chain_project_writes_it_or_says_why(qtbot, chain_window, tmp_path):
    window = chain_window
    target = tmp_path / "a.xlsx"
    started = window.export_excel(str(target))
    qtbot.waitUntil(lambda: not window.runner.busy, timeout=120_000)
    refused = [text for title, text in window.shown_errors if "chain" in text]
    assert started
    assert target.exists() != bool(refused)  # either the workbook, or the reason, never neither


def test_transfer_of_a_chain_family_is_refused_with_the_reason(qtbot, tmp_path):
    family = chain_of(load_sample("robot-family"))
    window = MainWindow(family, AppSettings())
    qtbot.addWidget(window)
    shown = []
    window.show_error = lambda title, text: shown.append((title, text))
    window.action_transfer.trigger()
    assert shown[0][0] == "Cannot transfer"
    assert "chain (URDF) form" in shown[0][1]
    assert not window.runner.busy
    window.runner.shutdown()


def test_workspace_verification_runs_on_a_chain_robot(qtbot, chain_window):
    window = chain_window
    window.set_workspace_samples(200)
    with qtbot.waitSignal(window.sig_workspace_ready, timeout=120_000) as blocker:
        window.action_workspace.trigger()
    study, result = blocker.args
    assert isinstance(study.robot, ChainRobot)
    # Oracle: the exact check of the D-H form at the worst pose the search found.
    dh = load_sample("robot-a").main
    at_worst = check_study(RobotStudy(dh.robot, dh.radius, (tuple(result.worst_q),)),
                           levels=window.document.project.check.levels)
    assert result.worst.max_distance == pytest.approx(at_worst.max_distance, abs=1e-9)


def test_an_invalid_chain_cell_survives_autosave_and_recovery(qtbot, chain_window, tmp_path):
    from robotol.app.gui.autosave import find_recovery_files

    window = chain_window
    model = window.chain_model
    ty = column(model, "ty")
    assert not model.setData(model.index(3, ty), "abc")
    assert window.tabs.tabText(window.tabs.indexOf(window.dh_view)) == "Robot (1 invalid)"
    path = window.autosaver.save_now()
    assert path is not None
    (tmp_path / "copy.robotol.json").write_bytes(path.read_bytes())
    (entry,) = [f for f in find_recovery_files(tmp_path) if f.path.name == "copy.robotol.json"]
    other = MainWindow("sample:robot-a", AppSettings())
    qtbot.addWidget(other)
    other.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    try:
        assert other.restore_recovery(entry)
        assert other.sheet_view("Robot").model() is other.chain_model
        assert other.chain_model.data(other.chain_model.index(3, ty)) == "abc"
        assert other.dh_model.pending_cells() == {}
        assert other.invalid_label.text() == "1 invalid cell"
    finally:
        other.live.shutdown()
        other.runner.shutdown()
        other.autosaver.stop()
