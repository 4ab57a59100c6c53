"""Issue 9 in the main window: start page, About, autosave and recovery, kept settings, shortcuts.

Driven as a user would (double clicks, menu actions, keys); the autosave timer
is fired directly instead of waiting its minute; modal boxes are answered by a
polling QTimer so that no test can block. Every test writes its recovery copies
to its own temporary folder (the ``recovery_folder`` setting).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

import pytest
import shiboken6
from PySide6.QtCore import QSettings, Qt, QTimer
from PySide6.QtGui import QKeySequence
from PySide6.QtWidgets import QAbstractItemView, QApplication, QLineEdit, QListWidget, QMessageBox

from robotol.app.gui import main_window
from robotol.app.gui.about import about_text
from robotol.app.gui.autosave import find_recovery_files
from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.settings import APPLICATION, ORGANIZATION, AppSettings
from robotol.core.io.project import load_project, load_sample, save_project

POLL_MS = 20
GIVE_UP_MS = 20_000


@pytest.fixture
def recovery(tmp_path) -> Path:
    """This test's recovery folder, set in the (per-test) settings every window reads."""
    folder = tmp_path / "recovery"
    AppSettings().recovery_folder = folder
    return folder


def _window(qtbot, project: str | None = "sample:robot-a", *, track: bool = True) -> MainWindow:
    win = MainWindow(project, AppSettings())
    if track:
        qtbot.addWidget(win)
    win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    win.show()
    qtbot.waitExposed(win)
    win.activateWindow()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is win, timeout=2000)  # shortcuts need it
    return win


def _poll(step: Callable[[], bool]) -> dict:
    """Call ``step()`` every 20 ms from the event loop until it returns True.

    After 20 s, or when ``step`` raises (``state["error"]``), it gives up and
    closes every modal box and window so that the test fails instead of
    hanging; ``state["done"]`` says whether ``step`` finished.
    """
    state = {"done": False}
    deadline = time.monotonic() + GIVE_UP_MS / 1000
    timer = QTimer()
    timer.setInterval(POLL_MS)

    def tick() -> None:
        if "gave_up" not in state:
            try:
                finished = step()
            except Exception as exc:  # noqa: BLE001 - reported by the test, after everything is closed
                state["error"] = exc
                finished = False
            if finished:
                state["done"] = True
                timer.stop()
                return
            if "error" not in state and time.monotonic() <= deadline:
                return
            state["gave_up"] = True
        # Giving up: keep closing until the test's event loop, whichever it is, has ended.
        while (box := QApplication.activeModalWidget()) is not None:
            box.close()
        for widget in QApplication.topLevelWidgets():
            if isinstance(widget, MainWindow):
                widget.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
                widget.close()
        QApplication.quit()

    timer.timeout.connect(tick)
    timer.start()
    state["timer"] = timer  # keep it alive
    return state


def _click_in_modal(title: str, button_text: str, seen: list) -> Callable[[], bool]:
    def step() -> bool:
        box = QApplication.activeModalWidget()
        if not isinstance(box, QMessageBox) or box.windowTitle() != title:
            return False
        seen.append((box.text(), box.informativeText()))
        for button in box.buttons():
            if button.text().replace("&", "") == button_text:
                button.click()
                return True
        raise AssertionError(f"no button {button_text!r} in {title!r}")
    return step


def _double_click_item(qtbot, view: QListWidget, row: int) -> None:
    """Both halves of a double click on a list row (QTest's mouseDClick is only the second)."""
    view.scrollToItem(view.item(row))
    centre = view.visualItemRect(view.item(row)).center()
    qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton, pos=centre)
    qtbot.mouseDClick(view.viewport(), Qt.MouseButton.LeftButton, pos=centre)


def _type_into_cell(qtbot, view, row: int, column: int, text: str) -> None:
    view.setFocus()
    view.setCurrentIndex(view.model().index(row, column))
    qtbot.keyClick(view, Qt.Key.Key_F2)
    editor = view.focusWidget()
    assert isinstance(editor, QLineEdit)
    editor.selectAll()
    qtbot.keyClicks(editor, text)
    qtbot.keyClick(editor, Qt.Key.Key_Return)
    qtbot.waitUntil(lambda: view.state() != QAbstractItemView.State.EditingState, timeout=2000)


def _d_column(window: MainWindow) -> int:
    model = window.dh_model
    for column in range(model.columnCount()):
        if model.headerData(column, Qt.Orientation.Horizontal).split(" [")[0] == "d":
            return column
    raise AssertionError("no d column")


def _menu_action(window: MainWindow, menu: str, text: str):
    bar_menu = next(a.menu() for a in window.menuBar().actions() if a.text().replace("&", "") == menu)
    return next(a for a in bar_menu.actions() if a.text().replace("&", "") == text)


def _fire_autosave(window: MainWindow) -> None:
    """What the autosave timer does when its interval has passed."""
    timer = window.autosaver.findChild(QTimer)
    assert timer is not None
    assert timer.isActive()
    timer.timeout.emit()


# ---- Start page


def test_no_project_shows_the_welcome_page_and_a_double_clicked_sample_opens(qtbot, recovery):
    window = _window(qtbot, None)
    assert window.welcome_visible
    assert window.centralWidget().currentWidget() is window.welcome
    assert window.windowTitle().startswith("Welcome")
    # Nothing to check, save or edit until a project is picked.
    for act in (window.action_check, window.action_workspace, window.action_save, window.action_save_as):
        assert not act.isEnabled()
    assert window.current_sheet() is None
    assert window.welcome.back_button.isHidden()

    samples = window.welcome.samples_list
    row = window.welcome.sample_specs().index("sample:puma560")
    loaded = []
    window.document.sig_project_loaded.connect(loaded.append)
    _double_click_item(qtbot, samples, row)
    assert len(loaded) == 1  # one double click, one open
    assert not window.welcome_visible
    assert window.document.project == load_project("sample:puma560")
    assert window.document.source == "sample:puma560"
    assert window.windowTitle().startswith("sample:puma560")
    assert window.action_check.isEnabled()
    assert window.action_save.isEnabled()
    assert window.current_sheet() is window.dh_view


def test_help_welcome_shows_the_page_again_with_recent_files_and_back(qtbot, recovery, tmp_path):
    window = _window(qtbot)
    path = tmp_path / "mine.robotol.json"
    save_project(load_sample("puma560"), path)
    window.settings.add_recent_file(str(path))
    assert _menu_action(window, "File", "Welcome") is window.action_welcome
    _menu_action(window, "Help", "Welcome").trigger()
    assert window.welcome_visible
    assert window.welcome.recent_paths() == [str(path)]
    assert not window.action_check.isEnabled()
    # Back to the project, untouched.
    back = window.welcome.back_button
    assert back.isVisible()
    assert "sample:robot-a" in back.text()
    qtbot.mouseClick(back, Qt.MouseButton.LeftButton)
    assert not window.welcome_visible
    assert window.document.source == "sample:robot-a"
    assert window.action_check.isEnabled()
    # Again, and this time a recent file is opened from it.
    window.action_welcome.trigger()
    _double_click_item(qtbot, window.welcome.recent_list, 0)
    assert not window.welcome_visible
    assert window.document.path == str(path)
    assert window.document.project == load_project(str(path))


def test_welcome_new_project_button(qtbot, recovery):
    window = _window(qtbot, None)
    qtbot.mouseClick(window.welcome.new_button, Qt.MouseButton.LeftButton)
    assert not window.welcome_visible
    assert window.document.project.name == "untitled"
    assert window.document.path is None


def test_run_gui_without_a_project_shows_the_welcome_page(qtbot, recovery):
    seen = []

    def close_when_shown() -> bool:
        for widget in QApplication.topLevelWidgets():
            if isinstance(widget, MainWindow) and widget.isVisible():
                seen.append((widget.welcome_visible, widget.windowTitle()))
                widget.close()
                return True
        return False

    poll = _poll(close_when_shown)
    assert main_window.run_gui(None) == 0
    assert poll["done"], poll.get("error")
    assert seen == [(True, "Welcome[*] — RoboTol")]


def test_run_gui_with_the_readme_sample_opens_it_directly(qtbot, recovery):
    seen = []

    def close_when_shown() -> bool:
        for widget in QApplication.topLevelWidgets():
            if isinstance(widget, MainWindow) and widget.isVisible():
                seen.append((widget.welcome_visible, widget.document.source))
                widget.close()
                return True
        return False

    poll = _poll(close_when_shown)
    assert main_window.run_gui("sample:robot-a") == 0
    assert poll["done"], poll.get("error")
    assert seen == [(False, "sample:robot-a")]


# ---- About


def test_help_about_opens_the_about_box(qtbot, recovery):
    window = _window(qtbot)
    texts: list[tuple[str, str]] = []
    poll = _poll(_click_in_modal("About RoboTol", "OK", texts))
    _menu_action(window, "Help", "About RoboTol").trigger()  # modal: returns once OK is clicked
    assert poll["done"], poll.get("error")
    assert texts == [(about_text(), "")]


# ---- Autosave and recovery


def test_autosave_after_an_edit_then_save_removes_the_copy(qtbot, recovery, tmp_path):
    window = _window(qtbot)
    saver = window.autosaver
    assert saver.folder == recovery
    assert saver.interval == 60.0
    _fire_autosave(window)
    assert not saver.path.exists()  # clean: nothing to recover
    _type_into_cell(qtbot, window.dh_view, 0, _d_column(window), "336.25")
    _fire_autosave(window)
    assert saver.path.exists()
    assert load_project(saver.path) == window.document.project
    assert load_project(saver.path).main.robot.joints[0].d == 336.25
    target = tmp_path / "robot-c.robotol.json"
    assert window.save_as(str(target))
    assert not saver.path.exists()
    # Edited again: the copy now records the project's own file.
    _type_into_cell(qtbot, window.dh_view, 0, _d_column(window), "337")
    _fire_autosave(window)
    assert json.loads(saver.path.read_text())["recovery"]["source"] == str(target)
    window.action_undo.trigger()  # back to what is saved: nothing to recover
    assert not window.document.dirty
    assert not saver.path.exists()


def test_discarding_changes_and_closing_remove_the_copy(qtbot, recovery):
    window = _window(qtbot)
    _type_into_cell(qtbot, window.dh_view, 0, _d_column(window), "336.25")
    _fire_autosave(window)
    assert window.autosaver.path.exists()
    assert window.open_path("sample:puma560")  # the save prompt answers Discard
    assert not window.autosaver.path.exists()
    _type_into_cell(qtbot, window.dh_view, 0, _d_column(window), "1")
    _fire_autosave(window)
    assert window.autosaver.path.exists()
    assert window.close()
    assert find_recovery_files(recovery) == []


def test_autosave_interval_comes_from_the_settings(qtbot, recovery):
    settings = AppSettings()
    settings.autosave_interval = 5
    assert _window(qtbot).autosaver.interval == 5.0
    with pytest.raises(ValueError, match="positive number of seconds"):
        settings.autosave_interval = 0


def _crash_after_editing(qtbot, spec: str) -> Path:
    """A session edits d1 to 336.25, is autosaved, and dies without closing."""
    window = _window(qtbot, spec, track=False)
    _type_into_cell(qtbot, window.dh_view, 0, _d_column(window), "336.25")
    _fire_autosave(window)
    left = window.autosaver.path
    window.runner.shutdown()
    window.autosaver._lock.unlock()  # a crash ends the process, and the OS drops its lock
    shiboken6.delete(window)  # no closeEvent: the copy stays, as after a crash
    assert left.exists()
    return left


def test_a_crashed_session_is_offered_at_the_next_run_gui_and_restored(qtbot, recovery, tmp_path):
    original = tmp_path / "robot-c.robotol.json"
    save_project(load_sample("robot-a"), original)
    on_disk = original.read_bytes()
    left = _crash_after_editing(qtbot, str(original))

    offered: list[tuple[str, str]] = []
    answer = _poll(_click_in_modal("Recover unsaved work", "Restore", offered))
    seen = []

    def inspect_and_close() -> bool:
        windows = [w for w in QApplication.topLevelWidgets() if isinstance(w, MainWindow) and w.isVisible()
                   and w.document.dirty]
        if not answer["done"] or not windows or QApplication.activeModalWidget() is not None:
            return False  # not before run_gui has restored the copy and left the box
        win = windows[0]
        seen.append({"d1": win.document.project.main.robot.joints[0].d, "path": win.document.path,
                     "dirty": win.document.dirty, "modified": win.isWindowModified(),
                     "welcome": win.welcome_visible, "left": left.exists(),
                     "copies": sorted(recovery.glob("*.robotol.json")),
                     "offered_now": find_recovery_files(recovery)})
        win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
        win.close()
        return True

    closer = _poll(inspect_and_close)
    assert main_window.run_gui(None) == 0
    assert answer["done"], answer.get("error")
    assert closer["done"], closer.get("error")
    assert "did not close normally" in offered[0][0]
    assert "robot-c.robotol.json" in offered[0][1]  # the box names the file the copy belongs to
    state = seen[0]
    assert state["d1"] == 336.25  # the edit is back
    assert state["path"] == str(original)  # the copy recorded its file: Save goes there
    assert state["dirty"]
    assert state["modified"]
    assert not state["welcome"]
    assert not state["left"]  # the old copy went once this session's copy held the project
    assert len(state["copies"]) == 1
    assert state["copies"][0] != left
    assert state["offered_now"] == []  # a live window's own copy is never offered to another
    assert original.read_bytes() == on_disk  # nothing overwritten without a Save
    assert find_recovery_files(recovery) == []  # closed with Discard


def test_a_recovered_sample_comes_back_untitled_and_dirty(qtbot, recovery):
    _crash_after_editing(qtbot, "sample:robot-a")
    window = _window(qtbot, None)
    offered: list[tuple[str, str]] = []
    poll = _poll(_click_in_modal("Recover unsaved work", "Restore", offered))
    assert window.recover_unsaved_work() == [window]
    assert poll["done"], poll.get("error")
    assert "sample:robot-a" in offered[0][1]  # the box names where the copy came from
    assert window.document.project.main.robot.joints[0].d == 336.25
    assert window.document.path is None  # a sample has no file to save back to
    assert window.document.dirty
    assert "(recovered)" in window.windowTitle()
    assert not window.welcome_visible


def test_nothing_to_recover_asks_nothing(qtbot, recovery):
    window = _window(qtbot, None)
    assert window.recover_unsaved_work() == []
    assert window.welcome_visible


# ---- Settings kept between sessions, shortcuts


def test_workspace_sample_count_survives_a_restart(qtbot, recovery):
    window = _window(qtbot)
    window.tabs.setCurrentIndex(window.tabs.indexOf(window.sheet_view("Workspace")))
    panel = window.workspace_panel.panel
    editor = panel.samples.lineEdit()
    panel.samples.setFocus()
    editor.selectAll()
    qtbot.keyClicks(editor, "3000")
    qtbot.keyClick(editor, Qt.Key.Key_Return)
    assert window.workspace_samples == 3000
    assert window.close()

    again = _window(qtbot)
    assert again.workspace_samples == 3000
    again.tabs.setCurrentIndex(again.tabs.indexOf(again.sheet_view("Workspace")))
    assert again.workspace_panel.panel.samples.value() == 3000


def test_a_broken_stored_sample_count_reads_as_the_default(recovery):
    QSettings(QSettings.Format.IniFormat, QSettings.Scope.UserScope, ORGANIZATION,
              APPLICATION).setValue("workspace/samples", "lots")
    assert AppSettings().workspace_samples == main_window.WORKSPACE_SAMPLES
    with pytest.raises(ValueError, match="positive number of poses"):
        AppSettings().workspace_samples = 0


def test_verify_workspace_shortcut_is_ctrl_shift_w_and_collides_with_nothing(qtbot, recovery):
    window = _window(qtbot)
    assert window.action_workspace.shortcut() == QKeySequence("Ctrl+Shift+W")
    keys = [key.toString() for act in window.findChildren(type(window.action_workspace))
            for key in act.shortcuts() if not key.isEmpty()]
    assert "F10" not in keys
    assert len(keys) == len(set(keys)), sorted(k for k in keys if keys.count(k) > 1)
    window.set_workspace_samples(100)  # keep the job short; it is cancelled anyway
    with qtbot.waitSignal(window.action_workspace.triggered, timeout=2000):
        qtbot.keyClick(window.dh_view, Qt.Key.Key_W,
                       Qt.KeyboardModifier.ControlModifier | Qt.KeyboardModifier.ShiftModifier)
    window.cancel_job()
    qtbot.waitUntil(lambda: not window.runner.busy, timeout=10_000)
