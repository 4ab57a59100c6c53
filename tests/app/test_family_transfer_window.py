"""Family transfer in one obvious step from the bundled samples (issue 27 item 6)."""

from __future__ import annotations

from dataclasses import replace

import pytest
from PySide6.QtWidgets import QMessageBox

from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.panels import header_texts
from robotol.app.gui.settings import AppSettings
from robotol.core.model import CheckSettings

JOB_MS = 120_000


@pytest.fixture
def family_window(qtbot):
    win = MainWindow("sample:robot-family", AppSettings())
    qtbot.addWidget(win)
    win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    win.shown_errors = []
    win.show_error = lambda title, text: win.shown_errors.append((title, text))
    project = win.document.project
    win.document.apply(replace(project, check=CheckSettings(levels=2,
                                                            max_combinations=project.check.max_combinations)),
                       "corners")  # a quick transfer
    yield win
    win.live.shutdown()
    win.runner.shutdown()
    win.autosaver.stop()


def test_the_family_sample_transfers_in_one_step_and_applies_to_all_targets(qtbot, family_window):
    window = family_window
    targets = [s.robot.name for s in window.document.project.studies]
    assert not window.document.project.studies[0].robot.tolerances()  # the sample as opened: targets only
    asked = []
    window.ask_transfer_sample = lambda first, offered: asked.append((first, offered)) or True
    with qtbot.waitSignal(window.sig_transfer_ready, timeout=JOB_MS) as blocker:
        window.action_transfer.trigger()
    assert asked == [("robot-b", "robot-a")]
    assert [s.robot.name for s in window.document.project.studies] == ["robot-a", *targets]
    family = blocker.args[0]
    assert [r.name for r in family.results] == targets
    panel = window.transfer_panel.panel
    headers = header_texts(panel.family)
    assert headers.count("verdict") == 1
    assert "pass" not in headers  # one verdict column
    # Apply to all targets: one undo step puts every target's tolerances in, one undo takes them out.
    depth = window.document.undo_stack.count()
    assert window.apply_transfer_to_all()
    assert window.document.undo_stack.count() == depth + 1
    project = window.document.project
    for result in family.results:
        assert project.study(result.name).robot.tolerances() == result.robot.tolerances()
    window.document.undo_stack.undo()
    assert all(not window.document.project.study(name).robot.tolerances() for name in targets)


def test_declining_the_sample_says_what_the_transfer_needs(family_window):
    window = family_window
    window.ask_transfer_sample = lambda first, offered: False
    window.action_transfer.trigger()
    assert not window.runner.busy
    (title, text), = window.shown_errors
    assert title == "Cannot transfer"
    assert "robot-b has none" in text
