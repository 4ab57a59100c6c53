"""Monte Carlo as a panel like the other results (issue 27 item 4): histogram, readable bound,
out of date after an edit, saved with the project."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QMessageBox

from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.panels.monte_carlo_panel import outside_text, percent_text, view_of_monte_carlo
from robotol.app.gui.settings import AppSettings
from robotol.core.io.project import load_sample
from robotol.core.serial.kinematics import forward
from robotol.core.serial.monte_carlo_study import (
    MonteCarloSettings,
    MonteCarloStudy,
    distance_histogram,
    monte_carlo_study,
    monte_carlo_study_from_dict,
)

JOB_MS = 30_000


def test_the_bound_reads_as_a_designer_reads_it():
    # 0 of n: the exact one-sided 95 % bound p solves (1 - p)^n = 0.05 (the rule of three, ~3/n).
    study = MonteCarloStudy("r", 1.0, MonteCarloSettings(samples=200_000), poses=())
    assert study.outside == 0
    n = 1_000_000
    bound = -math.expm1(math.log(0.05) / n)
    assert (1 - bound) ** n == pytest.approx(0.05, rel=1e-9)
    assert outside_text(0, n, (0.0, 3.84e-6), bound) == "0 of 1,000,000 outside; 95 % upper bound 3.0e-4 %"
    assert outside_text(12, 1000, (0.0069, 0.021), 0.021) == (
        "12 of 1,000 outside (1.2 %; 95 % interval 0.69 % – 2.1 %)")
    assert percent_text(4.24e-22) == "4.2e-20 %"
    assert percent_text(0.5) == "50 %"


def test_the_histogram_bins_the_distances_an_independent_loop_computes():
    study = replace(load_sample("robot-a").main, poses=load_sample("robot-a").main.poses[:2], radius=0.4)
    settings = MonteCarloSettings(samples=300, seed=3)
    histogram = distance_histogram(study, settings)
    assert histogram.samples == 600
    assert study.radius in histogram.edges  # r is a bin edge
    # The oracle: the same draws, one sample at a time through forward kinematics.
    tolerances = study.robot.tolerances()
    distances = []
    for k, q in enumerate(study.poses):
        rng = np.random.default_rng(3 + k)
        draws = {pid: rng.uniform(t.lower, t.upper, 300) for pid, t in tolerances.items()}
        nominal = forward(study.robot, np.array(q))[:3, 3]
        for i in range(300):
            frame = forward(study.robot, np.array(q), {pid: draws[pid][i] for pid in draws})
            distances.append(float(np.linalg.norm(frame[:3, 3] - nominal)))
    counts, _ = np.histogram(distances, bins=np.array(histogram.edges))
    assert tuple(int(c) for c in counts) == histogram.counts
    beyond = sum(c for c, left in zip(histogram.counts, histogram.edges, strict=False)
                 if left >= study.radius)
    assert beyond == sum(d >= study.radius for d in distances)


def test_a_study_survives_its_document():
    study = replace(load_sample("robot-a").main, poses=load_sample("robot-a").main.poses[:2])
    result = monte_carlo_study(study, MonteCarloSettings(samples=200, seed=1))
    again = monte_carlo_study_from_dict(json.loads(json.dumps(result.to_dict())))
    assert again == result
    view = view_of_monte_carlo(again)
    assert len(view.rows) == 2
    assert view.counts == result.histogram.counts


@pytest.fixture
def window(qtbot):
    win = MainWindow("sample:robot-a", AppSettings())
    qtbot.addWidget(win)
    win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    win.resize(1024, 700)
    win.show()
    yield win
    win.live.shutdown()
    win.runner.shutdown()
    win.autosaver.stop()


def _tolerance_column(model):
    return next(c for c in range(model.columnCount())
                if model.headerData(c, Qt.Orientation.Horizontal).split(" [")[0] == "±d")


def test_the_monte_carlo_tab_goes_stale_after_an_edit_and_is_saved_with_the_project(qtbot, window, tmp_path):
    with qtbot.waitSignal(window.jobs.sig_monte_carlo_ready, timeout=JOB_MS):
        window.run_monte_carlo(MonteCarloSettings(samples=300, seed=2))
    panel = window.monte_carlo_panel.panel
    assert window.tabs.currentWidget() is window.monte_carlo_panel
    assert not panel.banner.stale
    assert panel.summary.text().startswith(panel.view.outside_text)
    panel.histogram_canvas.wait_idle()
    assert sum(p.get_height() for p in panel.histogram_canvas.figure.axes[0].patches) == 300 * len(
        window.document.project.main.poses)
    model = window.dh_model
    assert model.setData(model.index(1, _tolerance_column(model)), "0.3", Qt.ItemDataRole.EditRole)
    assert panel.banner.stale  # an edit of what it sampled
    window.document.undo_stack.undo()
    assert not panel.banner.stale  # undone back to its inputs
    path = tmp_path / "mc.robotol.json"
    assert window.save_as(str(path))
    items = json.loads(path.read_text(encoding="utf-8"))["results"]["items"]
    assert [i["kind"] for i in items].count("monte-carlo") == 1

    other = MainWindow(str(path), AppSettings())
    qtbot.addWidget(other)
    other.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    try:
        restored = other.monte_carlo_panel.panel
        assert restored is not None
        assert restored.view == panel.view
        assert not restored.banner.stale
        model = other.dh_model
        assert model.setData(model.index(1, _tolerance_column(model)), "0.3", Qt.ItemDataRole.EditRole)
        assert restored.banner.stale
    finally:
        other.live.shutdown()
        other.runner.shutdown()
        other.autosaver.stop()
