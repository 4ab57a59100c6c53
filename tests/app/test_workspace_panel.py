"""The Workspace tab driven as a user: Run → Verify workspace, the accuracy map, cancel, the plot on Agg.

Oracles: the same core calls (``find_worst_pose`` with the same seed and
sample count, ``accuracy_map`` at the worst pose) run here directly, and for
the plot builder a synthetic map whose r contour is known in closed form.
"""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
from matplotlib.figure import Figure
from PySide6.QtCore import Qt

from robotol.app.figures.accuracy_map import plot_accuracy_map, update_accuracy_map
from robotol.app.gui.panels import VALUE_ROLE, header_texts, table_texts
from robotol.app.gui.panels.workspace_panel import WorkspacePanel, default_map_joints
from robotol.core.workspace.search import DEFAULT_SEED as WORKSPACE_SEED
from robotol.core.workspace.search import AccuracyMap, accuracy_map, find_worst_pose

SMALL_SCREEN = 3_000


def _open_workspace_tab(qtbot, window) -> WorkspacePanel:
    index = window.tabs.indexOf(window.sheet_view("Workspace"))
    assert window.tabs.isTabVisible(index)
    window.tabs.setCurrentIndex(index)  # as a click on the tab: builds the panel
    panel = window.workspace_panel.panel
    assert isinstance(panel, WorkspacePanel)
    return panel


def _type_samples(qtbot, panel, count: int) -> None:
    editor = panel.samples.lineEdit()
    panel.samples.setFocus()
    editor.selectAll()
    qtbot.keyClicks(editor, str(count))
    qtbot.keyClick(editor, Qt.Key.Key_Return)


def _run_menu_action(window, text: str):
    run_menu = next(a.menu() for a in window.menuBar().actions() if a.text() == "&Run")
    return next(a for a in run_menu.actions() if a.text().replace("&", "") == text)


def _summary_value(panel, quantity: str):
    for row, cells in enumerate(table_texts(panel.summary)):
        if cells[0] == quantity:
            return cells[1], panel.summary.item(row, 1).data(VALUE_ROLE)
    raise AssertionError(f"no summary row {quantity!r}")


def test_verify_workspace_then_map_other_joints_then_open_another_project(qtbot, window):
    """One user session (one verification: the search costs seconds)."""
    study = window.document.project.main
    levels = window.document.project.check.levels
    panel = _open_workspace_tab(qtbot, window)
    _type_samples(qtbot, panel, SMALL_SCREEN)
    assert window.workspace_samples == SMALL_SCREEN

    _run_menu_action(window, "Verify workspace").trigger()
    assert window.runner.busy
    # The oracle, computed here while the worker runs (its result is queued until the loop turns).
    oracle = find_worst_pose(study, samples=SMALL_SCREEN, levels=levels, seed=WORKSPACE_SEED)
    with qtbot.waitSignal(window.sig_accuracy_map_ready, timeout=60_000):
        pass

    result = panel.result
    assert result.max_distance == pytest.approx(oracle.max_distance, rel=0, abs=1e-12)
    assert result.screened == SMALL_SCREEN == oracle.screened
    assert result.exceeding == oracle.exceeding
    text, value = _summary_value(panel, "worst pose found, largest distance [mm]")
    assert text == f"{oracle.max_distance:.6f}"
    assert value == pytest.approx(oracle.max_distance, abs=1e-12)
    assert _summary_value(panel, "verdict")[0] == ("pass" if oracle.passed else "FAIL")
    assert _summary_value(panel, "poses screened")[0] == f"{SMALL_SCREEN:,}"
    assert _summary_value(panel, "exceeding r by the linear bound (corner_max)")[1] == oracle.exceeding
    # The worst pose in the window's angle unit (degrees by default).
    assert window.settings.angle_unit == "deg"
    for j, q in enumerate(oracle.worst_q, start=1):
        shown, raw = _summary_value(panel, f"worst pose q{j} [deg]")
        assert float(shown) == pytest.approx(math.degrees(q), abs=1e-4)
        assert raw == pytest.approx(q, abs=1e-9)
    searched = "NO POSE ABOVE r FOUND (searched, not certified)"
    assert panel.verdict.text().startswith(searched if oracle.passed else "FAIL")
    # Every candidate checked exactly, worst first, distances as the core found them.
    assert panel.candidates.rowCount() == len(oracle.candidates)
    distances = [panel.candidates.item(r, 1).data(VALUE_ROLE) for r in range(panel.candidates.rowCount())]
    assert distances == sorted(distances, reverse=True)
    assert distances[0] == pytest.approx(oracle.max_distance, abs=1e-12)
    assert window.tabs.currentWidget() is window.sheet_view("Workspace")
    assert "worst pose found" in window.statusBar().currentMessage()

    # The verification's map: the default joints, the other joints at the worst pose found.
    joint_x, joint_y = default_map_joints(study.robot.dof)
    assert panel.map_joints() == (joint_x, joint_y) == (2, 3)
    expected = accuracy_map(study, joint_x, joint_y, steps=panel.steps.value(), q=result.worst_q)
    panel.map_canvas.wait_idle()  # the artists are built in the render thread
    drawn = np.asarray(panel.map_artists.image.get_array())
    np.testing.assert_allclose(drawn, expected.error_grid, rtol=0, atol=1e-12)
    marker = panel.map_artists.worst.get_xydata()[0]
    np.testing.assert_allclose(marker, np.degrees([result.worst_q[joint_x - 1], result.worst_q[joint_y - 1]]))

    # Other joints and another resolution: one map, run in the worker.
    worst_q = result.worst_q
    requests = []
    panel.sig_map_requested.connect(lambda *args: requests.append(args))
    with qtbot.waitSignal(window.sig_accuracy_map_ready, timeout=30_000):
        panel.joint_y.setCurrentIndex(4)  # y: q5
        panel.steps.setValue(21)
        # Both edits within the debounce delay: a single request, answered by the worker.
        qtbot.waitUntil(lambda: window.runner.busy, timeout=2000)
    assert requests == [(2, 5, 21)]
    expected = accuracy_map(study, 2, 5, steps=21, q=worst_q)
    panel.map_canvas.wait_idle()  # the artists are built in the render thread
    drawn = np.asarray(panel.map_artists.image.get_array())
    assert drawn.shape == (21, 21)
    np.testing.assert_allclose(drawn, expected.error_grid, rtol=0, atol=1e-12)
    assert panel.accuracy_map.joint_x == 2
    assert panel.accuracy_map.joint_y == 5
    np.testing.assert_allclose(panel.map_artists.worst.get_xydata()[0], np.degrees([worst_q[1], worst_q[4]]))
    assert panel.map_artists.ax.get_ylabel() == "q5 [deg]"

    # Choosing the other axis's joint swaps the axes instead of mapping a joint against itself.
    panel.joint_x.setCurrentIndex(4)
    assert panel.map_joints() == (5, 2)

    # Radians on the View menu: the panel follows the window's preference.
    window.action_radians.trigger()
    qtbot.waitSignal(window.sig_accuracy_map_ready, timeout=30_000).wait()  # the swapped map
    shown, raw = _summary_value(panel, "worst pose q2 [rad]")
    assert float(shown) == pytest.approx(worst_q[1], abs=1e-6)
    panel.map_canvas.wait_idle()  # the artists are built in the render thread
    assert panel.map_artists.ax.get_xlabel() == "q5 [rad]"

    # Another project empties the tab.
    window.open_path("sample:puma560")
    assert panel.result is None
    assert panel.accuracy_map is None
    assert panel.candidates.rowCount() == 0
    assert not panel.joint_x.isEnabled()
    # No verification to map yet: a request starts no job.
    window.run_accuracy_map(2, 3, 11)
    assert not window.runner.busy




def test_cancel_a_workspace_verification_aborts_and_never_returns(qtbot, window):
    panel = _open_workspace_tab(qtbot, window)
    _type_samples(qtbot, panel, 5_000_000)  # a screen of many seconds
    results = []
    window.sig_workspace_ready.connect(lambda *args: results.append(args))
    window.action_workspace.trigger()
    worker = window.runner.worker
    returned = []
    worker.returned.connect(lambda value: returned.append(value))
    # the worker starts at once in its pool, so `started` may be emitted before a waitSignal
    # could connect to it: wait for its state instead
    qtbot.waitUntil(lambda: worker.is_running, timeout=5000)
    qtbot.wait(100)  # well into the screen
    with qtbot.waitSignal(worker.aborted, timeout=5000):
        qtbot.mouseClick(window.cancel_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: worker.done, timeout=5000)
    qtbot.wait(50)
    assert returned == []
    assert results == []
    assert panel.result is None
    assert not window.runner.busy
    assert window.statusBar().currentMessage() == "Cancelled"


# ---- The plot builder on a plain Agg figure


def _linear_map(radius: float, offset: float = 0.0) -> AccuracyMap:
    """error = offset + x + y over a grid in rad: the contour at r is the line x + y = r − offset."""
    x = np.linspace(-1.0, 1.0, 21)
    y = np.linspace(-0.5, 0.5, 11)
    grid = offset + x[None, :] + y[:, None]
    return AccuracyMap(joint_x=2, joint_y=3, x_values=x, y_values=y, error_grid=grid, radius=radius)


def test_plot_accuracy_map_draws_the_grid_the_r_contour_and_the_worst_pose():
    fig = Figure()
    ax = fig.add_subplot()
    amap = _linear_map(radius=0.3)
    artists = plot_accuracy_map(ax, amap, worst=(0.9, 0.4), title="map")
    fig.savefig(io.BytesIO(), format="png")

    np.testing.assert_array_equal(np.asarray(artists.image.get_array()), amap.error_grid)
    # Pixels are centred on the grid values, shown in degrees.
    dx, dy = math.degrees(0.1), math.degrees(0.1)
    np.testing.assert_allclose(artists.image.get_extent(),
                               [-math.degrees(1.0) - dx / 2, math.degrees(1.0) + dx / 2,
                                -math.degrees(0.5) - dy / 2, math.degrees(0.5) + dy / 2])
    assert ax.get_xlabel() == "q2 [deg]"
    assert ax.get_ylabel() == "q3 [deg]"
    # The contour lies on x + y = r (closed form), in degrees on the axes.
    vertices = np.vstack([p.vertices for p in artists.radius_contour.get_paths() if len(p.vertices)])
    assert len(vertices) > 5
    np.testing.assert_allclose(np.radians(vertices).sum(axis=1), 0.3, atol=1e-9)
    above = int(np.count_nonzero(amap.error_grid > 0.3))
    assert artists.radius_key.get_label() == f"r = 0.3 mm: {above:,} of 231 cells above"
    np.testing.assert_allclose(artists.worst.get_xydata()[0], np.degrees([0.9, 0.4]))
    assert artists.colorbar is not None
    assert artists.radius_tick.get_ydata()[0] == pytest.approx(0.3)
    assert ax.get_title() == "map"

    # Another map entirely below r: no contour (and no matplotlib warning), no worst marker.
    below = _linear_map(radius=5.0, offset=2.0)
    update_accuracy_map(artists, below.to_dict())
    fig.savefig(io.BytesIO(), format="png")
    assert artists.radius_contour is None
    assert artists.radius_tick is None
    assert artists.radius_key.get_label() == "r = 5 mm: no cell above"
    assert len(artists.worst.get_xydata()) == 0
    np.testing.assert_array_equal(np.asarray(artists.image.get_array()), below.error_grid)
    assert artists.image.get_clim() == pytest.approx((below.error_grid.min(), below.error_grid.max()))


def test_plot_accuracy_map_in_radians_and_bad_grids():
    fig = Figure()
    artists = plot_accuracy_map(fig.add_subplot(), _linear_map(radius=0.3), angle_unit="rad",
                                colorbar=False)
    assert artists.colorbar is None
    assert artists.image.get_extent()[1] == pytest.approx(1.05)
    assert artists.ax.get_xlabel() == "q2 [rad]"
    uneven = _linear_map(radius=0.3).to_dict()
    uneven["x_values"] = [v ** 3 for v in uneven["x_values"]]
    with pytest.raises(ValueError, match="x_values must be evenly spaced"):
        update_accuracy_map(artists, uneven)
    wrong = _linear_map(radius=0.3).to_dict()
    wrong["error_grid"] = wrong["error_grid"][:-1]
    with pytest.raises(ValueError, match=r"error_grid has shape \(10, 21\), expected \(ny, nx\)"):
        update_accuracy_map(artists, wrong)
    with pytest.raises(ValueError, match="angle_unit"):
        plot_accuracy_map(Figure().add_subplot(), _linear_map(0.3), angle_unit="grad")


def test_panel_headers_follow_the_robot(qtbot):
    from robotol.core.io.project import load_sample

    panel = WorkspacePanel()
    qtbot.addWidget(panel)
    study = load_sample("robot-a").main
    result = find_worst_pose(study, samples=500, candidates=2, refine=0, include_survey=False)
    panel.set_workspace(study, result)
    assert header_texts(panel.candidates)[-6:] == [f"q{j} [deg]" for j in range(1, 7)]
    assert panel.candidates.rowCount() == 2
    with pytest.raises(ValueError, match="the worst pose has 2 joint values, robot 'robot-a' has 6"):
        panel.set_workspace(study, _TwoJointResult())


class _TwoJointResult:
    worst_q = (0.0, 0.0)
