"""Input semantics a spreadsheet user expects (issue 27 item 8): a negative ± is noted, Save always
works and keeps invalid cells' text, Open reads the file before it asks about unsaved work."""

from __future__ import annotations

import json

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QMessageBox

from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.settings import AppSettings
from robotol.core.io.project import sample_document
from robotol.core.model import Tolerance


@pytest.fixture
def win(qtbot):
    window = MainWindow("sample:robot-a", AppSettings())
    qtbot.addWidget(window)
    window.asked = []

    def ask():
        window.asked.append(True)
        return QMessageBox.StandardButton.Discard

    window.ask_save_changes = ask
    window.shown_errors = []
    window.show_error = lambda title, text: window.shown_errors.append((title, text))
    yield window
    window.live.shutdown()
    window.runner.shutdown()
    window.autosaver.stop()


def _column(model, title):
    return next(c for c in range(model.columnCount())
                if model.headerData(c, Qt.Orientation.Horizontal).split(" [")[0] == title)


def test_a_negative_half_width_is_taken_as_its_magnitude_with_a_status_bar_note(win):
    model = win.dh_model
    column = _column(model, "±d")
    assert model.setData(model.index(1, column), "-1", Qt.ItemDataRole.EditRole)
    assert win.document.project.main.robot.joints[1].tolerance("d") == Tolerance(-1.0, 1.0)
    message = win.statusBar().currentMessage()
    assert "joint 2" in message
    assert "-1 taken as ±1" in message
    assert "half-width" in message
    # A positive value is taken without a note.
    win.statusBar().clearMessage()
    assert model.setData(model.index(1, column), "0.2", Qt.ItemDataRole.EditRole)
    assert win.statusBar().currentMessage() == ""


def test_save_with_an_invalid_cell_keeps_its_text_and_reopening_shows_it_pink(qtbot, win, tmp_path):
    model = win.dh_model
    column = _column(model, "d")
    assert not model.setData(model.index(1, column), "33x", Qt.ItemDataRole.EditRole)
    path = tmp_path / "half-done.robotol.json"
    assert win.save_as(str(path))
    assert "1 invalid cell kept as typed" in win.statusBar().currentMessage()
    doc = json.loads(path.read_text(encoding="utf-8"))
    (entry,) = doc["invalid_cells"]
    assert (entry["sheet"], entry["robot"], entry["row"], entry["column"], entry["text"]) == (
        "Robot", 0, 1, column, "33x")
    assert doc["robots"][0]["joints"][1]["d"] == win.document.project.main.robot.joints[1].d  # valid value

    other = MainWindow(None, AppSettings())
    qtbot.addWidget(other)
    try:
        assert other.open_path(str(path))
        index = other.dh_model.index(1, column)
        assert other.dh_model.data(index) == "33x"
        assert other.dh_model.pending(1, column) is not None
        foreground = other.dh_model.data(index, Qt.ItemDataRole.ForegroundRole)
        background = other.dh_model.data(index, Qt.ItemDataRole.BackgroundRole)
        assert (foreground, background) != (None, None)  # marked, not plain
        assert other.invalid_label.text() == "1 invalid cell"
    finally:
        other.live.shutdown()
        other.runner.shutdown()
        other.autosaver.stop()


def test_open_reads_the_file_first_and_asks_only_when_it_can_be_opened(win, tmp_path):
    model = win.dh_model
    assert model.setData(model.index(0, _column(model, "d")), "300", Qt.ItemDataRole.EditRole)
    assert win.document.dirty
    bad = tmp_path / "bad.robotol.json"
    bad.write_text('{"format": "something-else"}', encoding="utf-8")
    assert not win.open_path(str(bad))
    assert win.asked == []  # never asked about a file it cannot open
    assert win.shown_errors
    assert "not a RoboTol project" in win.shown_errors[0][1]
    assert win.document.dirty  # the open project is untouched
    good = tmp_path / "good.robotol.json"
    good.write_text(json.dumps(sample_document("robot-b")), encoding="utf-8")
    assert win.open_path(str(good))
    assert win.asked == [True]
