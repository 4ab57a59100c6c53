"""The live workbench (issue 15): a verdict recomputed as the designer types."""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QMessageBox

from robotol.app.gui.live_check import CERTIFIED, CERTIFYING, CORNERS, FAIL, NOT_PROVEN, PASS
from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.settings import AppSettings
from robotol.core.model import Tolerance

LIVE_MS = 30_000
LONG_MS = 120_000
#: The survey poses pass: robot A's scope is the workspace (it has joint ranges), so the banner
#: then shows the certificate running or its end.
SURVEY_PASSES = (PASS, CERTIFYING, NOT_PROVEN, CERTIFIED)


@pytest.fixture
def window(qtbot):
    AppSettings().live_check = True
    win = MainWindow("sample:robot-a", AppSettings())
    win.live.certificate_budget = 3  # robot A's certificate needs 7 boxes: NOT PROVEN here
    qtbot.addWidget(win)
    win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    win.show()
    qtbot.waitExposed(win)
    yield win
    win.live.shutdown()
    win.runner.shutdown()


def _column(model, title):
    for column in range(model.columnCount()):
        if model.headerData(column, Qt.Orientation.Horizontal).split(" [")[0] == title:
            return column
    raise AssertionError(title)


def _set_cell(model, row, title, text):
    return model.setData(model.index(row, _column(model, title)), text, Qt.ItemDataRole.EditRole)


def _wait_verdict(qtbot, window, state):
    states = state if isinstance(state, tuple) else (state,)
    qtbot.waitUntil(lambda: not window.live.pending and window.live_banner.state in states,
                    timeout=LIVE_MS)


def test_an_edit_that_fails_turns_the_banner_to_fail_without_any_command(qtbot, window):
    _wait_verdict(qtbot, window, SURVEY_PASSES)
    assert window.live_banner.label.toolTip().startswith("PASS 0.869220 mm")
    assert _set_cell(window.dh_model, 1, "±a", "0.5")
    assert window.live_banner.state == "checking"
    _wait_verdict(qtbot, window, FAIL)
    assert window.live_banner.label.text().startswith("FAIL 1.17")
    study, check = window.jobs.results.check
    assert study == window.document.project.main
    assert not check.passed
    window.results_panel.build()
    panel = window.results_panel.panel
    assert panel.verdict.text().startswith("FAIL")
    window.show_tab("Robot")


def test_the_setting_turns_live_checking_off(qtbot, window):
    window.set_live_check(False)
    assert not AppSettings().live_check
    assert _set_cell(window.dh_model, 1, "±a", "0.5")
    qtbot.wait(400)
    assert window.jobs.results.check is None
    window.set_live_check(True)
    _wait_verdict(qtbot, window, FAIL)


def test_a_robot_without_tolerances_is_nothing_to_verify(qtbot, window):
    project = window.document.project
    robot = project.main.robot
    bare = robot.with_tolerances({pid: robot.tolerances()[pid].__class__.symmetric(0.0)
                                  for pid in robot.tolerances()})
    window.document.apply(project.replace_study(0, project.main.with_robot(bare)), "No tolerances")
    _wait_verdict(qtbot, window, "nothing to verify")
    assert "PASS" not in window.live_banner.label.text()


def test_over_budget_the_live_verdict_checks_the_corners_without_a_click(qtbot, window):
    model = window.settings_model
    model.setData(model.index(model.row_of("Combination budget"), 1), "1000000", Qt.ItemDataRole.EditRole)
    model.setData(model.index(model.row_of("Check levels"), 1), "4", Qt.ItemDataRole.EditRole)
    _wait_verdict(qtbot, window, CORNERS)
    assert "corners, 2 levels" in window.live_banner.label.toolTip()
    assert "over the budget of 1,000,000 (Settings: Combination budget)" in window.live_banner.label.toolTip()
    assert window.jobs.results.check[1].levels == 2


def test_over_budget_the_live_verdict_offers_monte_carlo_in_words(qtbot, window):
    model = window.settings_model
    model.setData(model.index(model.row_of("Combination budget"), 1), "1000", Qt.ItemDataRole.EditRole)
    _wait_verdict(qtbot, window, "over budget")  # not even the corners (4,096 per pose) fit
    assert window.live_banner.monte_carlo.isVisibleTo(window)
    assert "--" not in window.live_banner.label.toolTip()  # no command-line advice in the window
    assert "exceed the budget of 1,000 (Settings: Combination budget)" in window.live_banner.label.toolTip()
    assert window.live_banner.label.toolTip().endswith("run a Monte Carlo check")
    asked = []
    window.run_monte_carlo = lambda settings=None: asked.append(settings)  # the dialog is the user's
    window.live_banner.monte_carlo.click()
    assert asked == [None]


# ---- Nothing stale is shown as current; every result can be applied


def _widen_d1(window):
    project = window.document.project
    robot = project.main.robot
    window.document.apply(project.replace_study(0, project.main.with_robot(
        robot.with_tolerances({"d1": Tolerance.symmetric(0.4)}))), "widen d1")


def test_an_edit_marks_the_allocation_out_of_date_and_apply_refuses_it(qtbot, window):
    with qtbot.waitSignal(window.sig_allocation_ready, timeout=LONG_MS):
        window.action_allocate.trigger()
    panel = window.allocation_panel.panel
    assert not panel.banner.stale
    assert panel.banner.apply.isEnabled()
    assert window.action_apply.isEnabled()
    _widen_d1(window)
    assert panel.banner.stale
    assert panel.banner.label.isVisibleTo(panel)
    assert "Out of date" in panel.banner.label.text()
    assert not panel.banner.apply.isEnabled()
    assert not window.action_apply.isEnabled()
    before = window.document.project
    assert not window.apply_last_tolerances()
    assert "re-run" in window.last_error
    assert window.document.project is before
    window.error_box.close()
    window.show_tab("Allocation")
    window.action_undo.trigger()  # back to the inputs of the result: current again
    assert not panel.banner.stale
    assert window.apply_last_tolerances()
    assert not panel.banner.stale  # the applied result stays current


def test_the_transfer_and_workspace_go_out_of_date_and_transfer_applies_in_one_step(qtbot, window):
    assert window.add_robots_from("sample:robot-family")
    with qtbot.waitSignal(window.sig_transfer_ready, timeout=LONG_MS) as blocker:
        window.action_transfer.trigger()
    family = blocker.args[0]
    window.set_workspace_samples(300)
    with qtbot.waitSignal(window.sig_workspace_ready, timeout=LONG_MS):
        window.action_workspace.trigger()
    transfer, workspace = window.transfer_panel.panel, window.workspace_panel.panel
    assert not transfer.banner.stale
    assert not workspace.banner.stale
    assert not window.action_apply.isEnabled()  # a transfer is no allocation to apply
    target = transfer.shown_target
    assert target is not None
    undo_before = window.document.undo_stack.count()
    transfer.banner.apply.click()
    assert window.document.undo_stack.count() == undo_before + 1
    index = [s.robot.name for s in window.document.project.studies].index(target.name)
    assert window.document.project.studies[index].robot.tolerances() == target.robot.tolerances()
    assert not transfer.banner.stale
    # A second target of the same family still applies (the transfer stays current after applying).
    other = family.results[-1]
    assert window.jobs.apply_transfer(other.name)
    window.action_undo.trigger()
    window.action_undo.trigger()
    _widen_d1(window)
    assert transfer.banner.stale
    assert workspace.banner.stale
    assert not transfer.banner.apply.isEnabled()
    assert not window.jobs.apply_transfer(target.name)
    assert "re-run" in window.last_error


def test_a_delta_design_applies_as_one_undo_step_and_goes_out_of_date(qtbot, window):
    window.open_path("sample:delta")
    with qtbot.waitSignal(window.sig_delta_design_ready, timeout=LONG_MS) as blocker:
        window.action_delta.trigger()
    design = blocker.args[0]
    panel = window.delta_panel.panel
    assert panel.banner.apply.isEnabled()
    assert not window.action_apply.isEnabled()
    original = window.document.project.delta
    panel.banner.apply.click()
    assert window.document.project.delta == design.robot
    window.action_undo.trigger()
    assert window.document.project.delta == original
    assert not panel.banner.stale  # undone back to the design's inputs


# ---- Typed values are never lost


def test_an_invalid_cell_blocks_check_save_and_export_and_survives_autosave(qtbot, window, tmp_path):
    model = window.dh_model
    d = _column(model, "d")
    assert not _set_cell(model, 1, "d", "abc")
    assert model.data(model.index(1, d)) == "abc"  # the text stays, visible
    assert window.invalid_label.isVisibleTo(window)
    assert window.invalid_label.text() == "1 invalid cell"
    robot_tab = window.tabs.indexOf(window.sheet_view("Robot"))
    assert window.tabs.tabText(robot_tab) == "Robot (1 invalid)"
    _wait_verdict(qtbot, window, "invalid")  # never a verdict of the old value as current
    window.show_tab("Results")

    window.action_check.trigger()
    assert not window.runner.busy
    assert "Cannot check" in window.last_error
    assert "joint 2, d" in window.last_error
    assert "'abc' is not a number" in window.last_error
    assert window.tabs.currentWidget() is window.sheet_view("Robot")  # taken to the cell
    assert window.dh_view.currentIndex().row() == 1
    assert window.dh_view.currentIndex().column() == d
    window.error_box.close()
    assert window.save_as(str(tmp_path / "half-done.json"))  # Save always works (issue 27 item 8)
    assert "invalid_cells" in (tmp_path / "half-done.json").read_text(encoding="utf-8")
    assert not window.export_excel(str(tmp_path / "p.xlsx"))
    assert "Cannot export" in window.last_error
    window.error_box.close()

    # The autosave keeps the entry, and recovering the copy brings it back into its cell.
    path = window.autosaver.save_now()
    assert path is not None
    from robotol.app.gui.autosave import find_recovery_files

    recovered = [f for f in find_recovery_files(window.autosaver.folder) if f.path == path]
    assert recovered == []  # this window's own copy is not offered while it lives
    copy = tmp_path / "autosave-copy.robotol.json"
    copy.write_bytes(path.read_bytes())
    (entry,) = find_recovery_files(tmp_path)
    assert entry.pending[0].text == "abc"
    other = MainWindow("sample:robot-a", AppSettings())
    qtbot.addWidget(other)
    other.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    try:
        assert other.restore_recovery(entry)
        assert other.dh_model.data(other.dh_model.index(1, d)) == "abc"
        assert other.invalid_label.text() == "1 invalid cell"
    finally:
        other.live.shutdown()
        other.runner.shutdown()
        other.autosaver.stop()

    # Fixing the cell lifts the refusal.
    assert _set_cell(model, 1, "d", "0")
    assert window.invalid_cells() == []
    assert window.tabs.tabText(robot_tab) == "Robot"
    assert window.save_as(str(tmp_path / "p.robotol.json"))


# ---- Edits never change the robot's shape silently


@pytest.mark.parametrize(("answer", "joints", "pasted"), [("cancel", 6, False), ("clip", 6, True),
                                                          ("add", 7, True)])
def test_a_paste_past_the_last_joint_asks_first(qtbot, window, answer, joints, pasted):
    asked = []
    window.ask_paste_rows = lambda sheet, count: asked.append((sheet, count)) or answer
    model = window.dh_model
    before = window.document.project
    model.paste_block(4, _column(model, "±d"), [["0.2", "0.3"], ["0.2", "0.3"], ["0.2", "0.3"]])
    assert asked == [(model.sheet_name, 1)]
    robot = window.document.project.main.robot
    assert robot.dof == joints
    assert len(window.document.project.main.poses[0]) == joints
    assert (robot.tolerance("d5").upper == 0.2) is pasted
    if not pasted:
        assert window.document.project is before
    if answer == "add":
        window.action_undo.trigger()  # one step takes the joint and the paste away
        assert window.document.project.main == before.main


# ---- Results persist


def test_results_come_back_after_save_and_reopen(qtbot, window, tmp_path):
    _wait_verdict(qtbot, window, SURVEY_PASSES)
    with qtbot.waitSignal(window.sig_allocation_ready, timeout=LONG_MS) as blocker:
        window.action_allocate.trigger()
    allocation = blocker.args[0]
    path = tmp_path / "p.robotol.json"
    assert window.save_as(str(path))

    window.set_live_check(False)  # what comes back is the stored check, not a new one
    window.open_path("sample:robot-b")
    assert window.jobs.results.check is None
    window.open_path(str(path))
    study, check = window.jobs.results.check
    assert check.max_distance == pytest.approx(0.869220, abs=1e-6)
    assert window.results_panel.panel.verdict.text().startswith("PASS")
    kind, held = window.jobs.results.tolerances
    assert kind == "allocation"
    assert held.robot.tolerances() == allocation.robot.tolerances()
    panel = window.allocation_panel.panel
    assert panel.summary.text().startswith("PASS")
    assert not panel.banner.stale
    assert window.action_apply.isEnabled()

    # Saved after an edit, the allocation comes back marked out of date and is not applied.
    _widen_d1(window)
    assert window.save()
    window.open_path("sample:robot-b")
    window.open_path(str(path))
    panel = window.allocation_panel.panel
    assert panel.banner.stale
    assert window.jobs.results.check is None  # the stored check was of the robot before the edit
    assert not window.action_apply.isEnabled()
    assert not window.apply_last_tolerances()


def test_a_malformed_results_section_is_refused_and_old_files_still_load(tmp_path):
    import json

    from robotol.core.io.project import ProjectFileError, load_project, project_to_dict
    from robotol.core.io.stored_results import load_project_and_results

    doc = project_to_dict(load_project("sample:robot-a"))
    old = tmp_path / "old.robotol.json"
    old.write_text(json.dumps(doc))
    assert load_project_and_results(old)[1] == ()
    for bad in ({"version": 1, "items": [{"kind": "check", "robot": "robot-a", "inputs": "x",
                                          "result": {"poses": "no"}}]},
                {"version": 1, "items": [{"kind": 7}]}, {"version": "1"}, [],
                {"version": 1, "items": [{"kind": "allocation", "robot": "robot-a", "inputs": "x",
                                          "result": {"tolerances": {"d1": [0.1]}}}]}):
        path = tmp_path / "bad.robotol.json"
        path.write_text(json.dumps({**doc, "results": bad}))
        with pytest.raises(ProjectFileError):
            load_project_and_results(path)
        assert load_project(path).name == doc["name"]  # the project reader ignores the section
