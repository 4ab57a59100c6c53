"""Result panels with real core results: what they show, and one draw per user action."""

from __future__ import annotations

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PySide6.QtCore import Qt  # noqa: E402

from app.panels.results_panel import ResultsPanel, sample_result  # noqa: E402
from core.check import check_study  # noqa: E402

EDIT = Qt.ItemDataRole.EditRole


@pytest.fixture(scope="module")
def failing_check():
    """Robot A with the §VI.IV tolerances: every pose has combinations outside r = 1 mm."""
    return sample_result("vi-iv")


@pytest.fixture(scope="module")
def passing_check():
    return sample_result("table-2")


@pytest.fixture
def results_panel(qtbot, failing_check):
    panel = ResultsPanel()
    qtbot.addWidget(panel)
    panel.resize(1400, 900)
    panel.set_check_result(*failing_check)
    panel.show()
    qtbot.waitExposed(panel)
    qtbot.wait(50)
    return panel


def _count_draws(panel: ResultsPanel) -> dict[str, list[int]]:
    counts: dict[str, list[int]] = {}
    for name in ("sphere_canvas", "histogram_canvas", "contributions_canvas"):
        canvas = getattr(panel, name).canvas
        counts[name] = []
        canvas.mpl_connect("draw_event", lambda _event, c=counts[name]: c.append(1))
    return counts


# ---- Results panel


def test_summary_rows_and_verdict(results_panel, failing_check):
    study, result = failing_check
    panel = results_panel
    assert panel.summary.rowCount() == len(result.poses)
    assert panel.verdict.text().startswith("FAIL")
    assert f"{sum(p.outside for p in result.poses):,} of {result.combinations:,}" in panel.verdict.text()
    max_column = next(c for c in range(panel.summary.columnCount())
                      if panel.summary.horizontalHeaderItem(c).text() == "max distance [mm]")
    for row, pose in enumerate(result.poses):
        assert float(panel.summary.item(row, max_column).text()) == pytest.approx(pose.max_distance, abs=1e-6)
        assert panel.summary.item(row, panel.summary.columnCount() - 1).text() == "FAIL"
    # The worst pose is shown first, its worst combination at the top of the table.
    assert panel.current_pose == result.worst_pose
    worst = result.poses[result.worst_pose]
    assert panel.model.combination_index(0) == worst.worst_index
    assert panel.model.data(panel.model.index(0, panel.model.distance_column), EDIT) == pytest.approx(
        worst.max_distance, abs=1e-12)


def test_passing_check_says_pass(qtbot, passing_check):
    panel = ResultsPanel()
    qtbot.addWidget(panel)
    panel.set_check_result(*passing_check)
    assert panel.verdict.text().startswith("PASS — robot robot-a, 10 poses")
    assert "every one of 5,314,410 combinations lies within r = 1 mm" in panel.verdict.text()


def test_selecting_another_pose_draws_each_plot_exactly_once(qtbot, results_panel, failing_check):
    study, result = failing_check
    panel = results_panel
    counts = _count_draws(panel)
    target = (result.worst_pose + 3) % len(result.poses)
    rect = panel.summary.visualRect(panel.summary.model().index(target, 0))
    with qtbot.waitSignal(panel.sig_pose_selected) as blocker:
        qtbot.mouseClick(panel.summary.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())
    assert blocker.args == [target]
    qtbot.wait(300)
    assert {name: len(c) for name, c in counts.items()} == {
        "sphere_canvas": 1, "histogram_canvas": 1, "contributions_canvas": 1}
    # The plots and the table show the new pose.
    pose = result.poses[target]
    assert panel.current_pose == target
    assert f"pose {target + 1}:" in panel._sphere.ax.get_title()
    assert panel.model.combination_index(0) == pose.worst_index
    heights = sum(p.get_height() for p in panel._histogram.bars.patches)
    assert heights == pose.combinations


def test_sphere_scatter_shows_every_outside_point_and_the_worst(results_panel, failing_check):
    from app.plots.draw import get_scatter3d_offsets

    study, result = failing_check
    pose = result.poses[results_panel.current_pose]
    outside = get_scatter3d_offsets(results_panel._sphere.outside)
    inside = get_scatter3d_offsets(results_panel._sphere.inside)
    assert len(outside) == pose.outside
    assert len(outside) + len(inside) == 20_000
    assert np.linalg.norm(outside, axis=1).min() > study.radius
    worst = get_scatter3d_offsets(results_panel._sphere.worst)[0]
    assert np.linalg.norm(worst) == pytest.approx(pose.max_distance, abs=1e-9)


def test_outside_only_and_go_to_worst(qtbot, results_panel, failing_check):
    study, result = failing_check
    panel = results_panel
    pose = result.poses[panel.current_pose]
    panel.outside_only.setChecked(True)
    assert panel.model.rowCount() == pose.outside
    assert f"{pose.outside:,} of {pose.combinations:,} shown" in panel.table_caption.text()
    panel.model.sort(0, Qt.SortOrder.AscendingOrder)
    panel.go_to_worst()
    current = panel.table.currentIndex()
    assert panel.model.combination_index(current.row()) == pose.worst_index
    panel.outside_only.setChecked(False)
    assert panel.model.rowCount() == pose.combinations


def test_clear_and_refuse_results_without_distances(qtbot, results_panel, failing_check):
    study, result = failing_check
    panel = results_panel
    panel.clear()
    assert panel.summary.rowCount() == 0
    assert panel.model.rowCount() == 0
    assert panel.current_pose == -1
    assert panel.verdict.text() == "No check yet."
    bare = check_study(study)
    with pytest.raises(ValueError, match="keep_distances=True"):
        panel.set_check_result(study, bare)
