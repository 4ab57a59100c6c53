"""Help → User guide (F1) shows the Markdown guide that installs with the package."""

from __future__ import annotations

from importlib.resources import files

from PySide6.QtWidgets import QMessageBox

from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.settings import AppSettings


def test_the_guide_installs_with_the_package():
    guide = files("robotol.docs") / "user-guide.md"
    assert guide.is_file()
    assert guide.read_text(encoding="utf-8").startswith("# RoboTol user guide")


def test_help_user_guide_opens_it_in_the_window(qtbot):
    window = MainWindow("sample:robot-a", AppSettings())
    qtbot.addWidget(window)
    window.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    assert window.action_user_guide.shortcut().toString() == "F1"
    help_menu = next(a.menu() for a in window.menuBar().actions() if a.text() == "&Help")
    assert window.action_user_guide in help_menu.actions()
    window.action_user_guide.trigger()
    guide = window._user_guide
    qtbot.addWidget(guide)
    assert guide.isVisible()
    text = guide.browser.toPlainText()
    assert text.startswith("RoboTol user guide")
    assert "survey pose" in text
