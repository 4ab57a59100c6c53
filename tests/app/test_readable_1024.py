"""Readable at 1024×700 (issue 27 item 3): no toolbar overflow, no cut value, the answer columns
in view. Each test measures text against the space it has, as the chart-layout test does."""

from __future__ import annotations

import contextlib

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QMessageBox, QTableView, QToolButton

from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.settings import AppSettings
from robotol.core.model import Tolerance

#: Room a cell's text needs beyond its advance (the style's margins), px.
CELL_PADDING = 6


@pytest.fixture
def window(qtbot):
    win = MainWindow("sample:robot-a", AppSettings())
    qtbot.addWidget(win)
    win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    win.resize(1024, 700)
    win.show()
    qtbot.waitExposed(win)
    yield win
    win.live.shutdown()
    win.runner.shutdown()
    win.autosaver.stop()


def _cut_cells(view: QTableView) -> list[str]:
    model = view.model()
    metrics = view.fontMetrics()
    cut = []
    for row in range(model.rowCount()):
        for column in range(model.columnCount()):
            if view.isColumnHidden(column):
                continue
            text = model.index(row, column).data(Qt.ItemDataRole.DisplayRole)
            if text is None:
                continue
            if metrics.horizontalAdvance(str(text)) + CELL_PADDING > view.columnWidth(column):
                cut.append(f"row {row + 1}, column {column + 1}: {text!r} in {view.columnWidth(column)} px")
    return cut


def test_the_toolbar_fits_a_1024_pixel_window(window):
    extension = window.toolbar.findChild(QToolButton, "qt_toolbar_ext_button")
    assert extension is None or not extension.isVisible()  # no "»" hiding actions
    assert window.toolbar.sizeHint().width() <= window.width()
    for action in window.toolbar.actions():
        widget = window.toolbar.widgetForAction(action)
        if widget is not None and action.isVisible():
            assert widget.isVisible(), action.text()


def test_no_robot_value_is_cut_after_an_apply_of_long_values(qtbot, window):
    study = window.document.project.main
    wide = {pid: Tolerance.symmetric(0.199999 if not pid.startswith(("q", "alpha", "theta")) else 0.00012499)
            for pid in study.robot.tolerances()}
    window.document.apply(window.document.project.replace_study(
        0, study.with_robot(study.robot.with_tolerances(wide))), "Apply long tolerances")
    qtbot.wait(50)
    view = window.sheet_view("Robot")
    assert "±0.199999" in [view.model().index(r, c).data() for r in range(view.model().rowCount())
                           for c in range(view.model().columnCount())]
    assert _cut_cells(view) == []
    # The full value is in the tooltip and the editor.
    model = view.model()
    column = next(c for c in range(model.columnCount())
                  if model.headerData(c, Qt.Orientation.Horizontal).split(" [")[0] == "±d")
    assert model.index(0, column).data(Qt.ItemDataRole.ToolTipRole) == "0.199999"
    assert model.index(0, column).data(Qt.ItemDataRole.EditRole) == pytest.approx(0.199999)


def test_the_allocation_steps_show_their_answer_columns_at_1024(qtbot, window):
    from robotol.app.gui.panels.allocation_panel import sample_allocation

    study, result = sample_allocation()
    window.show_tab("Allocation")
    panel = window.allocation_panel.build()
    panel.set_allocation(result, study=study)
    qtbot.wait(50)
    steps = panel.steps
    headers = [steps.horizontalHeaderItem(c).text() for c in range(steps.columnCount())]
    viewport = steps.viewport().width()
    for answer in ("max distance [mm]", "pass"):
        column = headers.index(answer)
        right = steps.columnViewportPosition(column) + steps.columnWidth(column)
        assert right <= viewport, f"{answer!r} ends at {right} px of {viewport}"
    assert steps.item(0, headers.index("changed parameters")).toolTip()  # elided text, whole in its tooltip


def test_the_combinations_answer_columns_are_in_view_at_1024(qtbot, window):
    """Distance and the outside flag are shown first: in view without scrolling, whatever the
    number of toleranced parameters (robot A: 12 deviation columns), also after the filter."""
    from robotol.app.gui.panels.results_panel import sample_result

    window.show_tab("Results")
    panel = window.results_panel.build()
    panel.set_check_result(*sample_result("vi-iv"))
    table, model = panel.table, panel.model
    qtbot.waitUntil(lambda: model.rowCount() > 0, timeout=30_000)   # the pose view: a worker's
    qtbot.wait(50)
    assert len(model.parameters) == 12
    headers = [str(model.headerData(c, Qt.Orientation.Horizontal)) for c in range(model.columnCount())]

    def in_view() -> None:
        viewport = table.viewport().width()
        assert table.horizontalScrollBar().value() == 0
        for answer in ("distance", "outside"):
            column = next(c for c, h in enumerate(headers) if h.split(" [")[0] == answer)
            left = table.columnViewportPosition(column)
            right = left + table.columnWidth(column)
            assert 0 <= left, f"{answer!r} starts at {left} px"
            assert right <= viewport, f"{answer!r} ends at {right} px of {viewport}"

    in_view()
    panel.outside_only.setChecked(True)
    qtbot.wait(50)
    in_view()
    # The model keeps its column order (the sort and the workbook rely on it).
    assert headers.index(next(h for h in headers if h.startswith("distance"))) == model.distance_column


def test_a_status_message_is_never_under_the_verdict_chip_at_1024(qtbot, window):
    """While a message shows, the chip's text is elided so the message fits in the space QStatusBar
    paints it in (x = 6 up to 2 px left of the first visible permanent widget); the chip still
    leads with its verdict, and gets its whole text back when the message goes."""
    from robotol.app.gui.live_check import LiveState

    long_verdict = ("FAIL 2.573060 mm > r = 1 mm at survey pose 10 of the 10 survey poses "
                    "(corners, 2 levels)")
    assert len(long_verdict) <= 100                                        # shown whole without a message
    window.live_banner.set_state(LiveState("fail", long_verdict))
    qtbot.wait(50)
    status = window.statusBar()
    message = ("Applied the transferred tolerances to robot-b; re-run the check to see the verdict "
               "of every survey pose")
    status.showMessage(message, 10_000)
    width = status.fontMetrics().horizontalAdvance(message)

    def room() -> int:
        return min(w.x() for w in (window.invalid_label, window.live_banner) if w.isVisible()) - 8

    # The status bar lays its widgets out when the event loop turns (late on a loaded machine).
    with contextlib.suppress(qtbot.TimeoutError):
        qtbot.waitUntil(lambda: width <= room(), timeout=5000)
    assert width <= room(), f"message needs {width} px, has {room()}"
    chip = window.live_banner.label.text()
    assert chip.startswith("FAIL 2.5")
    assert chip != long_verdict                                            # elided for the message
    assert status.toolTip() == message
    status.clearMessage()
    with contextlib.suppress(qtbot.TimeoutError):
        qtbot.waitUntil(lambda: window.live_banner.label.text() == long_verdict, timeout=5000)
    assert window.live_banner.label.text() == long_verdict                # its whole text again


@pytest.mark.parametrize("angle_limit", [False, True], ids=["distance", "with an orientation limit"])
def test_the_results_pose_table_shows_its_columns_at_1024(qtbot, window, angle_limit):
    """Robot A's per-pose summary shows every column — the answers and the pose's joints q1…q6 —
    whole, without a horizontal scrollbar; with an orientation limit (two answer columns more)
    the answers are in view and only the joints scroll. The combinations per pose (the same at
    every pose) are in the "outside" header's tooltip."""
    import dataclasses
    import math

    from robotol.app.gui.panels.results_panel import SUMMARY_JOINTS, sample_result
    from robotol.core.serial.check import check_study

    study, check = sample_result("vi-iv")
    if angle_limit:
        study = dataclasses.replace(study, max_angle=math.radians(0.08))
        check = check_study(study, levels=2, keep_distances=True)
    window.show_tab("Results")
    panel = window.results_panel.build()
    panel.set_check_result(study, check)
    qtbot.wait(100)
    summary = panel.summary
    headers = [summary.horizontalHeaderItem(c).text() for c in range(summary.columnCount())]
    assert headers[-1].startswith("q6")
    assert "combinations" not in headers
    assert ("max angle [°]" in headers) == angle_limit
    answers = SUMMARY_JOINTS + (2 if angle_limit else 0)   # the columns before the joints
    assert headers[answers - 1] == "verdict"
    shown = len(headers) if not angle_limit else answers
    viewport = summary.viewport().width()
    assert summary.horizontalScrollBar().value() == 0
    if not angle_limit:
        assert summary.horizontalScrollBar().maximum() == 0
    header_metrics = summary.horizontalHeader().fontMetrics()
    for column, header in enumerate(headers[:shown]):
        left = summary.columnViewportPosition(column)
        right = left + summary.columnWidth(column)
        assert left >= 0, f"{header!r} starts at {left} px"
        assert right <= viewport, f"{header!r} ends at {right} px of {viewport}"
    for column, header in enumerate(headers):
        assert header_metrics.horizontalAdvance(header) + CELL_PADDING <= summary.columnWidth(column), header
    assert _cut_cells(summary) == []
    outside = summary.horizontalHeaderItem(headers.index("outside")).toolTip()
    assert f"{check.poses[0].combinations:,} combinations of each pose" in outside


def _luminance(colour) -> float:
    """WCAG relative luminance of a QColor."""
    def channel(c: float) -> float:
        return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4
    red, green, blue = colour.redF(), colour.greenF(), colour.blueF()
    return 0.2126 * channel(red) + 0.7152 * channel(green) + 0.0722 * channel(blue)


@pytest.mark.parametrize("dark", [False, True], ids=["light", "dark"])
def test_every_verdict_chip_is_readable_in_both_palettes(qtbot, window, dark):
    """The chip's text against its own background, grabbed as drawn: a contrast of at least 4.5
    (WCAG AA) for every state, "checking…" too (its fixed grey was 1.8 on the dark status bar)."""
    from PySide6.QtGui import QColor

    from robotol.app.gui.live_check import (
        CERTIFIED,
        CERTIFYING,
        CHECKING,
        CORNERS,
        FAIL,
        NOT_PROVEN,
        NOTHING,
        OVER_BUDGET,
        PASS,
        LiveState,
    )

    window.set_dark_palette(dark)
    try:
        low = {}
        for state in (PASS, FAIL, CHECKING, CERTIFYING, CORNERS, NOT_PROVEN, CERTIFIED, NOTHING,
                      OVER_BUDGET):
            window.live_banner.set_state(LiveState(state, f"{state.upper()} 0.869220 mm at pose 9"))
            qtbot.wait(20)
            image = window.live_banner.label.grab().toImage()
            levels = sorted({_luminance(QColor(image.pixel(x, y)))
                             for x in range(0, image.width(), 2) for y in range(image.height())})
            ratio = (levels[-1] + 0.05) / (levels[0] + 0.05)
            if ratio < 4.5:
                low[state] = round(ratio, 2)
        assert low == {}
    finally:
        window.set_dark_palette(False)  # the application's palette outlives the window
