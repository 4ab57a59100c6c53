"""The delta robot's live verdict (issue 27 item 7): a check after every edit, as for serial robots."""

from __future__ import annotations

from dataclasses import replace

import pytest
from PySide6.QtWidgets import QMessageBox

from robotol.app.gui.delta_live import delta_state
from robotol.app.gui.live_check import FAIL, PASS
from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.settings import AppSettings
from robotol.core.delta import check_design

LIVE_MS = 20_000


@pytest.fixture
def delta_window(qtbot):
    AppSettings().live_check = True
    win = MainWindow("sample:delta", AppSettings())
    qtbot.addWidget(win)
    win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    yield win
    win.delta_live.shutdown()
    win.live.shutdown()
    win.runner.shutdown()
    win.autosaver.stop()


def _verdict(qtbot, window, state):
    qtbot.waitUntil(lambda: not window.delta_live.pending and window.delta_live.state is not None
                    and window.delta_live.state.state == state, timeout=LIVE_MS)


def test_a_delta_project_gets_a_verdict_without_a_click_and_after_every_edit(qtbot, delta_window):
    window = delta_window
    robot = window.document.project.delta
    expected = delta_state(check_design(robot))  # the oracle: the core check, run here
    _verdict(qtbot, window, expected.state)
    assert window.live_banner.label.toolTip() == expected.text
    assert window.live_banner.isVisibleTo(window)
    assert "f_max" in expected.text
    # An edit that makes the requirement impossible: FAIL, with the core's own figures.
    check = check_design(robot)
    tight = replace(robot, f_max=0.5 * check.max_f)
    window.document.apply(replace(window.document.project, delta=tight), "Tighter f_max")
    _verdict(qtbot, window, FAIL)
    assert window.delta_live.state == delta_state(check_design(tight))
    window.document.undo_stack.undo()
    _verdict(qtbot, window, expected.state)
    assert expected.state in (PASS, FAIL)
