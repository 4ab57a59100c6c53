"""File → Import runs in the worker: the window opens the project when it arrives, errors are shown."""

from __future__ import annotations

from PySide6.QtWidgets import QMessageBox

from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.settings import AppSettings
from robotol.core.io.excel import export_workbook
from robotol.core.io.project import load_sample

LONG_JOB_MS = 60_000


def _window(qtbot) -> MainWindow:
    window = MainWindow("sample:robot-b", AppSettings())
    qtbot.addWidget(window)
    window.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    window.show_error = lambda title, text: setattr(window, "last_error", f"{title}: {text}")
    return window


def test_a_workbook_is_imported_in_the_worker(qtbot, tmp_path):
    path = tmp_path / "a.xlsx"
    export_workbook(load_sample("robot-a"), path, combinations=False)
    window = _window(qtbot)
    with qtbot.waitSignal(window.jobs.sig_workbook_imported, timeout=LONG_JOB_MS):
        assert window.import_excel(str(path))
        assert window.runner.busy  # started, not finished inside the call
    assert window.document.project.main.robot == load_sample("robot-a").main.robot
    assert window.document.dirty
    assert window.document.path is None


def test_a_bad_workbook_is_reported_and_the_project_kept(qtbot, tmp_path):
    path = tmp_path / "bad.xlsx"
    path.write_bytes(b"PK\x03\x04 truncated")
    window = _window(qtbot)
    before = window.document.project
    with qtbot.waitSignal(window.runner.sig_job_failed, timeout=LONG_JOB_MS):
        window.import_excel(str(path))
    assert window.last_error.startswith("Cannot import workbook: ")
    assert "bad.xlsx: damaged or truncated" in window.last_error
    assert window.document.project is before
