"""Run → Auto-fix options…: narrow only, or narrow then loosen up to a margin of r."""

from __future__ import annotations

from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QApplication, QMessageBox

from robotol.app.gui.autofix_options import AutofixOptionsDialog
from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.settings import AppSettings

LONG_JOB_MS = 120_000


def _window(qtbot) -> MainWindow:
    window = MainWindow("sample:robot-a", AppSettings())
    qtbot.addWidget(window)
    window.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    return window


def test_the_dialog_sets_the_options_the_auto_fix_runs_with(qtbot):
    window = _window(qtbot)

    def answer() -> None:
        dialog = QApplication.activeModalWidget()
        assert isinstance(dialog, AutofixOptionsDialog)
        dialog.loosen.setChecked(True)
        dialog.margin.setValue(10.0)
        dialog.accept()

    QTimer.singleShot(0, answer)
    assert window.edit_autofix_options()
    assert window.settings.autofix_loosen
    assert window.settings.autofix_margin == 0.1
    with qtbot.waitSignal(window.sig_autofix_ready, timeout=LONG_JOB_MS) as blocker:
        window.action_autofix.trigger()
    result = blocker.args[0]
    radius = window.document.project.main.radius
    assert result.passed
    assert result.check.max_distance <= 0.9 * radius  # 10 % of r kept in reserve
    assert "kept 10 % of r in reserve" in result.message


def test_narrow_only_never_loosens(qtbot):
    window = _window(qtbot)
    window.settings.autofix_loosen = False
    with qtbot.waitSignal(window.sig_autofix_ready, timeout=LONG_JOB_MS) as blocker:
        window.action_autofix.trigger()
    result = blocker.args[0]
    assert not any(step.action == "loosen" for step in result.steps)
    assert result.check.max_distance == blocker.args[0].steps[0].max_distance  # Table 2 passes as is


def test_an_unticked_loosening_disables_the_margin(qtbot):
    dialog = AutofixOptionsDialog(True, 5.0)
    qtbot.addWidget(dialog)
    dialog.loosen.setChecked(False)
    assert not dialog.margin.isEnabled()
    assert dialog.options() == (False, 0.05)
