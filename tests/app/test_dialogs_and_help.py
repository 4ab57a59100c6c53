"""Dialogs follow the palette, Help opens with the window's workflow, links are links (issue 27 item 10)."""

from __future__ import annotations

import re
from pathlib import Path

from PySide6.QtCore import Qt, QUrl
from PySide6.QtGui import QPalette
from PySide6.QtWidgets import QApplication, QMessageBox

from robotol.app.gui.about import about_text
from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.palette import dark_palette
from robotol.app.gui.settings import AppSettings
from robotol.app.gui.startup import configure_application


def test_the_application_uses_qt_dialogs_which_follow_the_dark_palette(qtbot):
    from robotol.app.gui.urdf_import import URDFImportDialog
    from robotol.core.io.urdf import URDFLinks

    app = QApplication.instance()
    before = app.palette()
    try:
        configure_application(app)
        assert QApplication.testAttribute(Qt.ApplicationAttribute.AA_DontUseNativeDialogs)
        app.setPalette(dark_palette())
        dialog = URDFImportDialog("r.urdf", URDFLinks(links=("a", "b"), base="a", tips=("b",), tip="b"))
        qtbot.addWidget(dialog)
        dark = dark_palette().color(QPalette.ColorRole.Window)
        assert dialog.palette().color(QPalette.ColorRole.Window) == dark
        assert dialog.base_combo.palette().color(QPalette.ColorRole.Base) == dark_palette().color(
            QPalette.ColorRole.Base)
    finally:
        app.setPalette(before)


def test_help_opens_with_the_windows_workflow_not_the_command_line(qtbot):
    window = MainWindow("sample:robot-a", AppSettings())
    qtbot.addWidget(window)
    window.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    try:
        window.action_user_guide.trigger()
        guide = window._user_guide
        qtbot.addWidget(guide)
        opening = guide.browser.toPlainText()[:1500]
        assert "In the window" in opening
        for step in ("Open", "Edit", "Run", "Apply", "Save"):
            assert step in opening
        assert "--headless" not in opening
        assert "robotol --" not in opening
    finally:
        window.live.shutdown()
        window.runner.shutdown()
        window.autosaver.stop()


def test_about_links_the_method_as_a_link_to_a_file_that_exists():
    text = about_text()
    assert "See docs/method.md" not in text  # no bare path
    (href,) = re.findall(r'<a href="([^"]+)">method\.md</a>', text)
    url = QUrl(href)
    assert url.isLocalFile()
    assert Path(url.toLocalFile()).is_file()
