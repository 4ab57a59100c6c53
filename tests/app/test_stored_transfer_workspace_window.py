"""A transfer and a workspace search come back after save and reopen (issue 15 item 6)."""

from __future__ import annotations

from dataclasses import replace

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QMessageBox

from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.settings import AppSettings

LONG_MS = 120_000


def _cells(table):
    """Every cell's text of a result table, with its headers."""
    model = table.model()
    headers = [model.headerData(c, Qt.Orientation.Horizontal) for c in range(model.columnCount())]
    return headers, [[model.data(model.index(r, c)) for c in range(model.columnCount())]
                     for r in range(model.rowCount())]


def _shown(window):
    transfer, workspace = window.transfer_panel.panel, window.workspace_panel.panel
    return {
        "transfer summary": transfer.summary.text(),
        "family": _cells(transfer.family),
        "working": _cells(transfer.working),
        "tolerances": _cells(transfer.tolerances),
        "workspace verdict": workspace.verdict.text(),
        "workspace summary": _cells(workspace.summary),
        "candidates": _cells(workspace.candidates),
        "map caption": workspace.map_caption.text(),
    }


def _reopen(qtbot, path):
    win = MainWindow(str(path), AppSettings())
    qtbot.addWidget(win)
    win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    win.show()
    qtbot.waitExposed(win)
    return win


def _lengthen(window, name, joint, by):
    project = window.document.project
    index = [s.robot.name for s in project.studies].index(name)
    study = project.studies[index]
    joints = list(study.robot.joints)
    joints[joint] = replace(joints[joint], a=joints[joint].a + by)
    window.document.apply(project.replace_study(index, study.with_robot(
        replace(study.robot, joints=tuple(joints)))), f"lengthen a{joint + 1} of {name}")


def test_a_transfer_and_a_workspace_search_come_back_current_then_out_of_date(qtbot, window, tmp_path):
    assert window.add_robots_from("sample:robot-family")
    with qtbot.waitSignal(window.sig_transfer_ready, timeout=LONG_MS) as blocker:
        window.action_transfer.trigger()
    family = blocker.args[0]
    window.set_workspace_samples(300)
    with qtbot.waitSignal(window.sig_accuracy_map_ready, timeout=LONG_MS):
        window.action_workspace.trigger()
    amap = window.jobs.results.accuracy_map
    before = _shown(window)
    assert before["family"][1][0][0] == "robot-b"
    assert before["workspace summary"][1]  # something to compare
    path = tmp_path / "family.robotol.json"
    assert window.save_as(str(path))
    studies = window.document.project.studies

    again = _reopen(qtbot, path)
    try:
        assert _shown(again) == before  # the same numbers, cell by cell
        held = again.jobs.results
        assert [r.robot for r in held.transfer.results] == [r.robot for r in family.results]
        assert (held.accuracy_map.error_grid == amap.error_grid).all()
        transfer, workspace = again.transfer_panel.panel, again.workspace_panel.panel
        assert not transfer.banner.stale
        assert not workspace.banner.stale
        assert transfer.banner.apply.isEnabled()
        assert workspace.accuracy_map is held.accuracy_map

        # A target robot's length changes: the transfer is out of date, the workspace of robot A not.
        target = family.results[0].name
        _lengthen(again, target, 1, 5.0)
        assert transfer.banner.stale
        assert not workspace.banner.stale
        assert again.save()
    finally:
        again.runner.shutdown()

    third = _reopen(qtbot, path)
    try:
        transfer, workspace = third.transfer_panel.panel, third.workspace_panel.panel
        assert transfer.banner.stale
        assert "Out of date" in transfer.banner.label.text()
        assert not transfer.banner.apply.isEnabled()
        assert not workspace.banner.stale
        assert _shown(third)["family"] == before["family"]  # still shown, marked out of date
        project = third.document.project
        assert not third.jobs.apply_transfer(target)
        assert "re-run" in third.last_error
        assert third.document.project is project
        third.error_box.close()
        # Saved again while out of date, it keeps the hash of the inputs it came from.
        third.document.apply(replace(project, studies=studies), "back to the transfer's inputs")
        assert third.transfer_panel.panel.banner.stale  # only a re-run makes it current here
        assert third.save_as(str(tmp_path / "again.robotol.json"))
    finally:
        third.runner.shutdown()

    fourth = _reopen(qtbot, tmp_path / "again.robotol.json")
    try:
        assert not fourth.transfer_panel.panel.banner.stale  # its inputs are the project's again
        assert fourth.jobs.apply_transfer(target)
    finally:
        fourth.runner.shutdown()


def test_a_stale_workspace_search_is_saved_with_the_hash_it_was_computed_from(qtbot, window, tmp_path):
    window.set_workspace_samples(300)
    with qtbot.waitSignal(window.sig_accuracy_map_ready, timeout=LONG_MS):
        window.action_workspace.trigger()
    shown = _shown(window)["workspace summary"]
    studies = window.document.project.studies
    _lengthen(window, "robot-a", 1, 1.0)
    assert window.workspace_panel.panel.banner.stale
    path = tmp_path / "a.robotol.json"
    assert window.save_as(str(path))
    again = _reopen(qtbot, path)
    try:
        assert again.workspace_panel.panel.banner.stale
        assert _shown(again)["workspace summary"] == shown
        again.document.apply(replace(again.document.project, studies=studies), "back")
        assert again.save()
    finally:
        again.runner.shutdown()
    third = _reopen(qtbot, path)
    try:
        assert not third.workspace_panel.panel.banner.stale
    finally:
        third.runner.shutdown()


def test_a_project_without_a_transfer_reopens_with_empty_tabs(qtbot, window, tmp_path):
    path = tmp_path / "plain.robotol.json"
    assert window.save_as(str(path))
    again = _reopen(qtbot, path)
    try:
        assert again.jobs.results.transfer is None
        assert again.jobs.results.workspace is None
        assert again.jobs.stored_results() == []
    finally:
        again.runner.shutdown()
