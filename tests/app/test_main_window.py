"""The main window driven as a user would: keyboard edits, paste, undo, jobs, files."""

from __future__ import annotations

import math
from dataclasses import replace

from PySide6.QtCore import QMimeData, QPoint, Qt, QTimer, QUrl
from PySide6.QtGui import QDropEvent, QGuiApplication, QPalette
from PySide6.QtWidgets import QAbstractItemView, QApplication, QLineEdit, QMessageBox

from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.settings import AppSettings
from robotol.core.io.project import load_project, sample_names, save_project
from robotol.core.serial.check import check_study

ROLE = Qt.ItemDataRole


def _column(model, title):
    for column in range(model.columnCount()):
        if model.headerData(column, Qt.Orientation.Horizontal).split(" [")[0] == title:
            return column
    raise AssertionError(title)


def _type_into_cell(qtbot, view, row, column, text):
    """Select a cell, open its editor with F2, type ``text`` and press Enter."""
    view.setFocus()
    view.setCurrentIndex(view.model().index(row, column))
    qtbot.keyClick(view, Qt.Key.Key_F2)
    editor = view.focusWidget()
    assert isinstance(editor, QLineEdit)
    editor.selectAll()
    qtbot.keyClicks(editor, text)
    qtbot.keyClick(editor, Qt.Key.Key_Return)
    # The delegate commits on the next turn of the event loop, then closes the editor.
    qtbot.waitUntil(lambda: view.state() != QAbstractItemView.State.EditingState, timeout=2000)


def _set_levels(qtbot, window, levels):
    window.show_tab("Settings")
    model = window.settings_model
    _type_into_cell(qtbot, window.settings_view, model.row_of("Check levels"), 1, str(levels))
    assert window.document.project.check.levels == levels


def test_opens_with_the_sheets_as_tabs(window):
    names = window.tab_names()
    for name in ("Robot", "Poses", "Settings", "Family", "Results", "Allocation", "Transfer"):
        assert name in names
    assert window.dh_model.rowCount() == 6
    assert window.windowTitle().startswith("sample:robot-a")


def test_keyboard_edit_valid_then_undo(qtbot, window):
    view, model = window.dh_view, window.dh_model
    d = _column(model, "d")
    _type_into_cell(qtbot, view, 0, d, "336,25")
    assert window.document.project.main.robot.joints[0].d == 336.25
    assert window.isWindowModified()
    qtbot.keyClick(view, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert window.document.project.main.robot.joints[0].d == 335.0
    assert not window.isWindowModified()
    window.action_redo.trigger()
    assert window.document.project.main.robot.joints[0].d == 336.25


def test_keyboard_edit_invalid_shows_red_reason_and_keeps_the_project(qtbot, window):
    view, model = window.dh_view, window.dh_model
    qmax = _column(model, "q max")
    before = window.document.project
    _type_into_cell(qtbot, view, 1, qmax, "-100")
    assert window.document.project is before
    index = model.index(1, qmax)
    assert model.data(index, ROLE.DisplayRole) == "-100"
    assert "q min -90 ° exceeds q max -100 °" in model.data(index, ROLE.ToolTipRole)
    assert "exceeds q max" in window.statusBar().currentMessage()
    # Letters never reach a numeric cell: the editor refuses them.
    _type_into_cell(qtbot, view, 1, _column(model, "d"), "abc")
    assert window.document.project is before
    qtbot.keyClick(view, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert model.pending(1, qmax) is None
    assert model.data(index, ROLE.DisplayRole) == "150"


def test_paste_a_block_from_the_clipboard_and_undo_it(qtbot, window):
    view, model = window.dh_view, window.dh_model
    tol_d, tol_a = _column(model, "±d"), _column(model, "±a")
    assert tol_a == tol_d + 1
    QGuiApplication.clipboard().setText("0,2\t0,05\r\n0,12\t0,3\r\n")
    view.setFocus()
    view.setCurrentIndex(model.index(0, tol_d))
    qtbot.keyClick(view, Qt.Key.Key_V, Qt.KeyboardModifier.ControlModifier)
    robot = window.document.project.main.robot
    assert robot.tolerance("d1").upper == 0.2
    assert robot.tolerance("a1").upper == 0.05
    assert robot.tolerance("d2").upper == 0.12
    assert robot.tolerance("a2").upper == 0.3
    # The pasted block is selected; copying it gives the same block back, as Excel would paste it.
    assert view.copy_selection().startswith("0.2\t0.05\r\n0.12\t0.3\r\n")
    window.action_undo.trigger()  # one step undoes the whole paste
    assert window.document.project.main == load_project("sample:robot-a").main


def test_run_check_and_wait_for_the_result(qtbot, window):
    study = window.document.project.main
    window.jobs.certificate_budget = 3  # robot A's certificate needs 7 boxes to decide: NOT PROVEN in 3
    with qtbot.waitSignal(window.sig_check_result_ready, timeout=20_000) as blocker:
        window.action_check.trigger()
    shown_study, result = blocker.args
    assert shown_study is study
    oracle = check_study(study, levels=3)  # the same core call, run here directly
    assert result.max_distance == oracle.max_distance
    assert result.passed == oracle.passed
    assert result.poses[0].distances is not None  # kept for the result plots
    assert window.tabs.currentWidget() is window.sheet_view("Results")
    assert "largest distance" in window.statusBar().currentMessage()
    qtbot.waitUntil(lambda: not window.runner.busy, timeout=60_000)  # then the certificate's verdict
    assert "NOT PROVEN" in window.statusBar().currentMessage()
    assert not window.progress_bar.isVisible()


def test_cancel_a_long_check_aborts_and_never_returns(qtbot, window):
    _set_levels(qtbot, window, 4)  # 16.7 million combinations per pose, 10 poses: seconds
    results = []
    window.sig_check_result_ready.connect(lambda *args: results.append(args))
    window.action_check.trigger()
    worker = window.runner.worker
    returned, percents = [], []
    worker.returned.connect(returned.append)
    worker.yielded.connect(percents.append)
    qtbot.waitUntil(lambda: window.progress_bar.value() >= 2, timeout=10_000)
    assert window.cancel_button.isVisible()
    # aborted comes only from the job stopping at a progress call, never after it ran to its end.
    with qtbot.waitSignal(worker.aborted, timeout=5000):
        qtbot.mouseClick(window.cancel_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: worker.done, timeout=5000)
    qtbot.wait(50)
    assert percents[-1] < 100
    assert returned == []
    assert results == []
    assert not window.cancel_button.isVisible()
    assert window.statusBar().currentMessage() == "Cancelled"


def test_event_loop_stays_responsive_during_a_long_check(qtbot, window):
    _set_levels(qtbot, window, 4)
    # 10 poses × 4^12 combinations take under a second here now; 8 × as many poses
    # keep the check busy for several seconds (it is cancelled after one).
    project = window.document.project
    window.document.apply(project.replace_study(0, replace(project.main, poses=project.main.poses * 8)),
                          "Repeat the survey poses")
    window.action_check.trigger()
    worker = window.runner.worker
    qtbot.waitUntil(lambda: worker.is_running, timeout=5000)
    # Events posted now are handled while the check runs: the GUI thread is never blocked.
    handled: list[bool] = []
    for _ in range(20):
        QTimer.singleShot(0, lambda: handled.append(window.runner.busy))
    qtbot.waitUntil(lambda: len(handled) == 20, timeout=5000)
    window.cancel_job()
    qtbot.waitUntil(lambda: worker.done, timeout=5000)
    assert all(handled)  # every one ran before the check ended


def test_new_job_cancels_the_running_one(qtbot, window):
    _set_levels(qtbot, window, 4)
    window.action_check.trigger()
    first = window.runner.worker
    qtbot.waitUntil(lambda: first.is_running, timeout=5000)
    _set_levels(qtbot, window, 2)
    with qtbot.waitSignal(window.sig_check_result_ready, timeout=20_000) as blocker:
        window.action_check.trigger()
    qtbot.waitUntil(lambda: first.done, timeout=5000)
    assert first.abort_requested
    assert blocker.args[1].levels == 2


def test_job_error_is_shown_in_a_dialog_and_nothing_is_lost(qtbot, window):
    window.show_tab("Poses")
    view = window.poses_view
    view.selectAll()
    assert view.delete_rows()
    project = window.document.project
    assert project.main.poses == ()
    window.action_check.trigger()
    qtbot.waitUntil(lambda: window.error_box is not None and window.error_box.isVisible(), timeout=10_000)
    assert "no survey poses" in window.error_box.text()
    assert window.document.project is project
    window.error_box.close()
    window.action_undo.trigger()
    assert len(window.document.project.main.poses) == 10


def test_save_and_reopen(qtbot, window, tmp_path):
    _type_into_cell(qtbot, window.dh_view, 2, _column(window.dh_model, "a"), "91.5")
    path = tmp_path / "robot-c.robotol.json"
    assert window.save_as(str(path))
    assert not window.isWindowModified()
    assert window.windowTitle().startswith("robot-c.robotol.json")
    assert AppSettings().recent_files[0] == str(path)
    window.recent_menu.aboutToShow.emit()
    assert "robot-c.robotol.json" in [a.text() for a in window.recent_menu.actions()]
    saved = window.document.project
    other = MainWindow(str(path), AppSettings())
    qtbot.addWidget(other)
    assert other.document.project == saved
    assert other.document.project.main.robot.joints[2].a == 91.5
    assert other.document.path == str(path)
    # Save again after another edit goes to the same file.
    _type_into_cell(qtbot, window.dh_view, 2, _column(window.dh_model, "a"), "92")
    window.action_save.trigger()
    assert load_project(str(path)).main.robot.joints[2].a == 92.0


def test_close_prompts_for_unsaved_changes(qtbot, window):
    _type_into_cell(qtbot, window.dh_view, 0, _column(window.dh_model, "a"), "76")
    asked = []
    window.ask_save_changes = lambda: asked.append(1) or QMessageBox.StandardButton.Cancel
    assert not window.close()
    assert window.isVisible()
    window.ask_save_changes = lambda: asked.append(2) or QMessageBox.StandardButton.Discard
    assert window.close()
    assert asked == [1, 2]


def test_samples_menu_opens_each_sample(window):
    actions = {a.text(): a for a in window.samples_menu.actions()}
    assert set(actions) == set(sample_names())
    actions["puma560"].trigger()
    assert window.document.project == load_project("sample:puma560")
    assert window.document.path is None
    assert window.robot_combo.currentText() == window.document.project.main.robot.name


def _drop(window, path):
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(path))])
    event = QDropEvent(QPoint(10, 10), Qt.DropAction.CopyAction, mime, Qt.MouseButton.LeftButton,
                       Qt.KeyboardModifier.NoModifier)
    window.dropEvent(event)
    return event


def test_drop_a_project_file_opens_it(qtbot, window, tmp_path):
    path = tmp_path / "dropped.robotol.json"
    save_project(load_project("sample:puma560"), path)
    _drop(window, path)
    qtbot.waitUntil(lambda: window.document.path == str(path), timeout=5000)
    assert window.document.project == load_project(str(path))


def test_drop_a_broken_workbook_shows_the_readers_message(qtbot, window, tmp_path):
    path = tmp_path / "broken.xlsx"
    path.write_bytes(b"this is not a zip file")
    before = window.document.project
    _drop(window, path)
    qtbot.waitUntil(lambda: window.error_box is not None and window.error_box.isVisible(), timeout=5000)
    assert "broken.xlsx" in window.error_box.text()
    assert "not an Excel .xlsx workbook" in window.error_box.text()
    assert window.document.project is before


def test_drop_a_workbook_imports_it_as_an_unsaved_project(qtbot, window, tmp_path):
    from robotol.core.io.excel import export_workbook

    project = load_project("sample:puma560")
    path = tmp_path / "puma.xlsx"
    export_workbook(project, path, combinations=False)
    _drop(window, path)
    qtbot.waitUntil(lambda: window.document.source == "puma.xlsx", timeout=10_000)
    assert window.document.project == project
    assert window.document.path is None  # Save asks for a project file
    assert window.isWindowModified()


def test_angle_unit_and_dark_palette_persist(qtbot, window):
    window.action_radians.trigger()
    alpha = _column(window.dh_model, "α")
    assert window.dh_model.headerData(alpha, Qt.Orientation.Horizontal) == "α [rad]"
    assert window.dh_model.data(window.dh_model.index(0, alpha), ROLE.EditRole) == math.pi / 2
    assert AppSettings().angle_unit == "rad"
    window.action_dark.trigger()
    assert QApplication.palette().color(QPalette.ColorRole.Window).lightness() < 80
    assert AppSettings().dark_palette
    window.action_dark.trigger()
    assert QApplication.palette().color(QPalette.ColorRole.Window).lightness() > 150
    window.action_degrees.trigger()
    assert AppSettings().angle_unit == "deg"


def test_closing_the_window_stops_a_running_job(qtbot, window):
    _set_levels(qtbot, window, 4)
    window.action_check.trigger()
    worker = window.runner.worker
    aborted, percents = [], []
    worker.aborted.connect(lambda: aborted.append(True))
    worker.yielded.connect(percents.append)
    qtbot.waitUntil(lambda: worker.is_running, timeout=5000)
    assert window.close()
    assert worker.done  # close() returned with the thread ended...
    qtbot.waitUntil(lambda: bool(aborted), timeout=5000)  # ...because the job was stopped, not finished
    assert not percents or percents[-1] < 100


def test_allocate_then_apply_the_tolerances_undoably(qtbot, window):
    with qtbot.waitSignal(window.sig_allocation_ready, timeout=30_000) as blocker:
        window.action_allocate.trigger()
    result = blocker.args[0]
    assert window.tabs.currentWidget() is window.sheet_view("Allocation")
    window.action_apply.trigger()
    assert window.document.project.main.robot.tolerances() == result.robot.tolerances()
    window.action_undo.trigger()
    assert window.document.project.main == load_project("sample:robot-a").main


def test_autofix_result_reaches_the_allocation_panel(qtbot, window):
    with qtbot.waitSignal(window.sig_autofix_ready, timeout=60_000) as blocker:
        window.action_autofix.trigger()
    assert blocker.args[0].check.passed


def test_transfer_to_family_robots_added_from_a_sample(qtbot, window):
    window.action_transfer.trigger()  # one robot only: explained, nothing runs
    assert "Add family robots" in window.last_error
    assert not window.runner.busy
    window.error_box.close()
    assert window.add_robots_from("sample:robot-family")
    names = [s.robot.name for s in window.document.project.studies]
    assert names == ["robot-a", "robot-b", "robot-b-tight", "robot-b-loose", "robot-d"]
    assert window.robot_combo.count() == 5
    with qtbot.waitSignal(window.sig_transfer_ready, timeout=60_000) as blocker:
        window.action_transfer.trigger()
    assert len(blocker.args[0].results) == 4
    assert window.tabs.currentWidget() is window.sheet_view("Transfer")


def test_delta_sample_shows_its_sheets_and_designs(qtbot, window):
    window.open_path("sample:delta")
    visible = [window.tabs.tabText(i) for i in range(window.tabs.count()) if window.tabs.isTabVisible(i)]
    assert "Delta geometry" in visible
    assert "Delta features" in visible
    assert "Robot" not in visible
    assert not window.action_check.isEnabled()
    with qtbot.waitSignal(window.sig_delta_design_ready, timeout=30_000):
        window.action_delta.trigger()
    assert window.tabs.currentWidget() is window.sheet_view("Delta design")


def test_selecting_a_family_robot_shows_it_in_the_sheets(qtbot, window):
    window.add_robots_from("sample:robot-family")
    window.robot_combo.setCurrentIndex(1)
    assert window.dh_model.robot.name == "robot-b"
    row = window.settings_model.row_of("Sphere radius r")
    assert window.settings_model.data(window.settings_model.index(row, 1)) == "0.5"


def test_result_tabs_hold_the_real_panels(window):
    expected = {"Results": "ResultsPanel", "Allocation": "AllocationPanel", "Transfer": "TransferPanel",
                "Delta design": "DeltaResultsPanel"}
    for tab, class_name in expected.items():
        window.show_tab(tab)
        assert type(window.sheet_view(tab).panel).__name__ == class_name


def test_run_gui_shows_the_window_and_returns_when_it_closes(qtbot, tmp_path):
    from robotol.app.gui import main_window

    AppSettings().recovery_folder = tmp_path / "recovery"  # no recovery offer from a real folder
    shown = []

    def close_soon():
        for widget in QApplication.topLevelWidgets():
            if isinstance(widget, MainWindow) and widget.isVisible():
                shown.append(widget.document.source)
                widget.close()

    QTimer.singleShot(300, close_soon)
    assert main_window.run_gui("sample:robot-a") == 0  # the README's run command
    assert shown == ["sample:robot-a"]
    assert QApplication.style().name().lower() == "fusion"


def test_window_geometry_is_restored_from_the_settings(qtbot, window):
    window.resize(760, 540)  # within the offscreen screen (800 × 600)
    assert window.close()
    again = MainWindow("sample:robot-a", AppSettings())
    qtbot.addWidget(again)
    assert (again.width(), again.height()) == (760, 540)


def test_nearly_parallel_axes_show_a_warning_in_the_status_bar(window):
    project = window.document.project
    skewed = project.replace_study(0, project.main.with_robot(
        project.main.robot.with_nominal({"alpha2": 0.005})))
    window.document.apply(skewed, "twist joint 2")
    message = window.statusBar().currentMessage()
    assert "nearly parallel" in message
    assert "beta2" in message
