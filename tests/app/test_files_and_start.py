"""Files and the start page (issue 17 item 8): Save As adds the extension, Open buttons, no hidden undo."""

from __future__ import annotations

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QFileDialog, QMessageBox

from robotol.app.gui import about
from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.project_files import with_project_suffix
from robotol.app.gui.settings import AppSettings
from robotol.app.gui.welcome import WelcomeWidget, sample_entries
from robotol.core.io.project import load_project


def _window(qtbot, project="sample:robot-a"):
    win = MainWindow(project, AppSettings())
    qtbot.addWidget(win)
    win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    win.show()
    qtbot.waitExposed(win)
    return win


@pytest.mark.parametrize(("typed", "written"), [
    ("robot-a-family", "robot-a-family.robotol.json"),
    ("cell.robotol.json", "cell.robotol.json"),
    ("plain.json", "plain.json"),
    ("v1.2", "v1.2.robotol.json"),
])
def test_save_as_adds_the_project_extension(qtbot, tmp_path, monkeypatch, typed, written):
    window = _window(qtbot)
    monkeypatch.setattr(QFileDialog, "getSaveFileName",
                        staticmethod(lambda *args, **kwargs: (str(tmp_path / typed), "")))
    assert window.save_as()
    assert sorted(p.name for p in tmp_path.iterdir()) == [written]
    assert load_project(tmp_path / written) == window.document.project
    assert window.document.path == str(tmp_path / written)
    assert with_project_suffix(str(tmp_path / typed)) == str(tmp_path / written)
    window.runner.shutdown()


def test_undo_and_redo_are_off_on_the_start_page(qtbot):
    window = _window(qtbot)
    window.set_angle_unit("rad")
    window.set_angle_unit("deg")
    window.action_undo.trigger()  # one step to undo, one to redo
    assert window.action_undo.isEnabled()
    assert window.action_redo.isEnabled()
    window.show_welcome()
    assert not window.action_undo.isEnabled()
    assert not window.action_redo.isEnabled()
    assert not window.action_check.isEnabled()
    window.show_sheets()
    assert window.action_undo.isEnabled()
    assert window.action_redo.isEnabled()
    window.runner.shutdown()


def test_sample_entries_are_read_once_and_a_broken_sample_is_listed_with_why(monkeypatch):
    from robotol.app.gui import welcome
    from robotol.core.io.project import ProjectFileError

    first = sample_entries()
    assert sample_entries() is first  # kept for the next window
    assert [spec for spec, _title, _summary in first] == [f"sample:{n}" for n in welcome.sample_names()]

    def broken(name):
        raise ProjectFileError(f"sample:{name}: cannot read: bad JSON")

    monkeypatch.setattr(welcome, "load_sample", broken)
    fresh = welcome.sample_entries.__wrapped__()
    assert all("cannot be read: sample:" in summary for _spec, _title, summary in fresh)


def test_start_page_open_buttons_and_sample_descriptions(qtbot):
    widget = WelcomeWidget()
    qtbot.addWidget(widget)
    assert all(summary and " — " in summary for _spec, _title, summary in sample_entries())
    assert not widget.open_sample_button.isEnabled()
    widget.samples_list.setCurrentRow(widget.sample_specs().index("sample:delta"))
    assert widget.open_sample_button.isEnabled()
    with qtbot.waitSignal(widget.sig_sample_requested) as blocker:
        qtbot.mouseClick(widget.open_sample_button, Qt.MouseButton.LeftButton)
    assert blocker.args == ["sample:delta"]


def test_help_lists_the_keyboard_shortcuts(qtbot):
    window = _window(qtbot)
    text = about.shortcuts_text(window._actions.values())
    for key in ("Ctrl+Y", "Ctrl+Shift+Z", "Ctrl+Z", "F5", "Delete", "F2", "Ctrl+C"):
        assert key in text, key
    window.action_shortcuts.trigger()
    box = window.findChild(QMessageBox, "shortcuts")
    assert box is not None
    assert "Redo" in box.text()
    box.close()
    window.runner.shutdown()


def test_run_monte_carlo_from_the_window(qtbot):
    from robotol.core.serial.monte_carlo_study import MonteCarloSettings

    window = _window(qtbot)
    assert window.action_monte_carlo.isEnabled()
    with qtbot.waitSignal(window.jobs.sig_monte_carlo_ready, timeout=60_000) as blocker:
        window.run_monte_carlo(MonteCarloSettings(samples=500, seed=1))
    result = blocker.args[0]
    assert len(result.poses) == len(window.document.project.main.poses)
    panel = window.monte_carlo_panel.panel  # a tab like the other results, no modal box
    assert panel is not None
    assert window.tabs.currentWidget() is window.monte_carlo_panel
    assert "95 %" in panel.summary.text()
    assert "--" not in panel.summary.text() + panel.note.text()  # no command-line advice in the window
    qtbot.waitUntil(lambda: not window.runner.busy, timeout=10_000)
    window.runner.shutdown()
