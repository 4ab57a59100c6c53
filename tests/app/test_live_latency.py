"""Edit to verdict (issue 27 item 1): what stood between an edit and the live check's worker.

Measured in ``benchmarks/bench_gui_responsiveness.py``; here the causes, each as a check that
fails on the code before the fix: the check waited behind the sheets' column widening (a timer
that ran first and asked every cell for every role), and a cancelled certificate kept a core
(and its pool thread) for up to 0.8 s, because its polish never asks its progress.
"""

from __future__ import annotations

import threading

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QMessageBox

from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.settings import AppSettings
from robotol.app.gui.table_view import SheetView

LIVE_MS = 30_000


@pytest.fixture
def window(qtbot):
    AppSettings().live_check = True
    win = MainWindow("sample:robot-a", AppSettings())
    win.live.certificate_budget = 20
    qtbot.addWidget(win)
    win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    win.show()
    qtbot.waitExposed(win)
    qtbot.waitUntil(lambda: not win.live.pending, timeout=LIVE_MS)   # the survey verdict is in
    win.live.cancel()                                                  # its certificate: not here
    yield win
    win.live.shutdown()
    win.runner.shutdown()


def _edit(window, text: str = "0.5") -> None:
    model = window.dh_model
    column = next(c for c in range(model.columnCount())
                  if model.headerData(c, Qt.Orientation.Horizontal).startswith("±a"))
    assert model.setData(model.index(1, column), text, Qt.ItemDataRole.EditRole)


def test_an_edit_starts_the_check_before_the_sheets_widen_their_columns(qtbot, window):
    """The edits of one turn give one check, started at the next turn ahead of the column timer."""
    started: list[str] = []
    window.live.runner.sig_job_started.connect(lambda kind, label: started.append(kind))
    at_widening: list[list[str]] = []
    window._grow_timer.timeout.connect(lambda: at_widening.append(list(started)))
    _edit(window, "0.4")
    window.document.undo_stack.undo()
    _edit(window, "0.5")                                # three project changes in one turn
    assert started == []                                # not yet: the edits of the turn first
    qtbot.waitUntil(lambda: bool(at_widening), timeout=5000)
    assert at_widening[0] == ["live_check"]            # one check, already running
    qtbot.waitUntil(lambda: not window.live.pending, timeout=LIVE_MS)
    assert window.live_banner.state == "fail"


def test_an_edit_stops_a_certificate_that_does_not_ask_its_progress(qtbot, window, monkeypatch):
    """The live certificate stage is interrupted by an edit, even between two progress calls."""
    import robotol.core.verification as verification

    entered, release, completed = threading.Event(), threading.Event(), threading.Event()
    real = verification.verify_study

    def silent_certificate(study, **kwargs):
        if kwargs.get("scope") != "workspace":
            return real(study, **kwargs)
        entered.set()
        while not release.is_set():                        # as a long polish: no progress call
            pass
        completed.set()                                    # reached only if never interrupted
        return real(study, **kwargs)

    monkeypatch.setattr(verification, "verify_study", silent_certificate)
    try:
        window.live.check_now()
        qtbot.waitUntil(entered.is_set, timeout=LIVE_MS)   # the survey passed; the certificate runs
        worker = window.live.runner.worker
        assert window.live.runner.kind == "live_verify"
        _edit(window, "0.5")
        assert worker.wait_done(30.0)                      # the loop never ends by itself
        assert not completed.is_set()
        qtbot.waitUntil(lambda: not window.live.pending and window.live_banner.state == "fail",
                        timeout=LIVE_MS)
    finally:
        release.set()


def test_widening_measures_only_the_columns_whose_texts_changed(qtbot, window, monkeypatch):
    """An edit of one cell measures its column again, not the sheet (the cut-value tests in
    test_readable_1024.py check that a changed column still grows to its text)."""
    view = window.sheet_view("Robot")
    assert isinstance(view, SheetView)
    view.grow_columns()
    measured: list[int] = []
    original = SheetView.sizeHintForColumn
    monkeypatch.setattr(SheetView, "sizeHintForColumn",
                        lambda self, column: measured.append(column) or original(self, column))
    view.grow_columns()
    assert measured == []                                   # nothing changed: nothing measured
    _edit(window, "0.123456")
    view.grow_columns()
    model = view.model()
    column = next(c for c in range(model.columnCount())
                  if model.headerData(c, Qt.Orientation.Horizontal).startswith("±a"))
    assert measured == [column]


def test_an_edit_tells_the_views_only_the_cell_that_changed(qtbot, window):
    """A sheet repaints what ``dataChanged`` names: an edit names its cell, not every cell of every
    sheet (a whole visible sheet asked every cell for every role while the check's worker ran)."""
    changed: list[tuple[str, tuple[int, int, int, int]]] = []
    for model in window.sheet_models():
        model.dataChanged.connect(lambda a, b, roles=(), name=model.sheet_name:
                                  changed.append((name, (a.row(), a.column(), b.row(), b.column()))))
    headers: list[object] = []
    window.dh_model.headerDataChanged.connect(lambda *args: headers.append(args))
    model = window.dh_model
    column = next(c for c in range(model.columnCount())
                  if model.headerData(c, Qt.Orientation.Horizontal).startswith("±a"))
    _edit(window, "0.5")
    assert changed == [(model.sheet_name, (1, column, 1, column))]   # the other sheets: nothing
    assert headers == []                                              # the row titles stay
    changed.clear()
    window.document.undo_stack.undo()
    assert changed == [(model.sheet_name, (1, column, 1, column))]
    assert model.data(model.index(1, column)) != "0.5"
