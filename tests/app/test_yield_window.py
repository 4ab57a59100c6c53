"""Run → Allocate for a yield target…: the dialog's settings and the result box with its chart."""

from __future__ import annotations

from matplotlib.figure import Figure

from robotol.app.figures.yield_chart import draw_yield_per_pose
from robotol.app.gui.yield_allocation import YieldDialog, YieldResultDialog
from robotol.core.allocation.yield_allocation import allocate_for_yield
from robotol.core.distributions import StatisticalSettings, ToleranceDistribution
from robotol.core.io.project import load_project

PROJECT = load_project("sample:robot-a")


def test_dialog_edits_the_laws_and_the_goal(qtbot):
    stats = StatisticalSettings(joint=ToleranceDistribution("uniform"), target=0.99)
    dialog = YieldDialog(stats)
    qtbot.addWidget(dialog)
    assert dialog.statistics() == stats
    dialog.links.sigmas.setValue(4.0)
    dialog.links.cpk.setValue(1.0)
    law = dialog.statistics().link
    assert law.cp == 4.0 / 3.0
    assert abs(law.cpk - 1.0) < 1e-12
    assert not dialog.joints.sigmas.isEnabled()  # uniform: no k
    dialog.worst_case.setChecked(True)
    assert dialog.statistics().target is None
    assert not dialog.target.isEnabled()


def test_chart_draws_on_agg():
    figure = Figure()
    ax = figure.add_subplot()
    draw_yield_per_pose(ax, [0.002, 0.0], [(0.0018, 0.0022), (0.0, 1e-5)], 0.9973)
    assert ax.get_yscale() == "log"
    assert len(ax.patches) == 2
    assert any(abs(line.get_ydata()[0] - 0.0027) < 1e-12 for line in ax.lines)


def test_result_box_shows_the_cli_text(qtbot):
    study = PROJECT.main
    study = study.with_robot(study.robot)
    result = allocate_for_yield(study, PROJECT.allocation, StatisticalSettings(), 0.99, samples=2_000,
                                calibration_samples=2_000, rounds=2)
    box = YieldResultDialog(result, "deg")
    qtbot.addWidget(box)
    text = box.text.toPlainText()
    assert "allocation to a yield of 0.99" in text
    assert "Exact worst case of this set" in text


def test_window_runs_the_yield_allocation_and_agrees_with_the_cli(qtbot, capsys):
    import json

    from PySide6.QtWidgets import QMessageBox

    from robotol.app.cli import main
    from robotol.app.gui.main_window import MainWindow
    from robotol.app.gui.settings import AppSettings

    window = MainWindow("sample:robot-a", AppSettings())
    qtbot.addWidget(window)
    window.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    window.show()
    qtbot.waitExposed(window)
    assert window.action_yield.isEnabled()
    with qtbot.waitSignal(window.jobs.sig_yield_ready, timeout=120_000) as blocker:
        window.jobs.run_yield_allocation(StatisticalSettings(target=0.99), 20_000)
    result = blocker.args[0]
    box = window.findChild(YieldResultDialog, "yield_result")
    assert box is not None
    assert "saving" in box.text.toPlainText()
    box.close()
    qtbot.waitUntil(lambda: not window.runner.busy, timeout=10_000)
    # the CLI on the same project and target: the same set (deterministic), yields within intervals
    assert main(["allocate", "sample:robot-a", "--scope", "survey", "--yield", "0.99",
                 "--yield-samples", "20000", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["cost"] == result.cost
    for mine, theirs in zip(result.verification.poses, doc["yield"]["poses"], strict=True):
        assert mine.interval[0] <= theirs["interval"][1]
        assert theirs["interval"][0] <= mine.interval[1]
