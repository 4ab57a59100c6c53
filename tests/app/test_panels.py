"""Result panels with real core results: what they show, and one draw per user action."""

from __future__ import annotations

import math
import os
import threading
import time

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PySide6.QtCore import Qt  # noqa: E402

from robotol.app.gui.panels import header_texts  # noqa: E402
from robotol.app.gui.panels.results_panel import ResultsPanel, sample_result  # noqa: E402
from robotol.core.model import is_angular  # noqa: E402
from robotol.core.serial.check import check_study  # noqa: E402

EDIT = Qt.ItemDataRole.EditRole
VALUE = Qt.ItemDataRole.UserRole  # robotol.app.gui.panels.VALUE_ROLE: raw numbers of the small tables


@pytest.fixture(scope="module")
def failing_check():
    """Robot A with the §VI.IV tolerances: every pose has combinations outside r = 1 mm."""
    return sample_result("vi-iv")


@pytest.fixture(scope="module")
def passing_check():
    return sample_result("table-2")


@pytest.fixture(scope="module")
def results_panel(qapp, failing_check):
    """One shown panel for the module (building and drawing it takes a second or two)."""
    panel = ResultsPanel()
    panel.resize(1400, 900)
    panel.set_check_result(*failing_check)
    panel.show()
    for _ in range(20):
        qapp.processEvents()
    # The first renders settle (the resize debounce, then the render thread) before a test counts draws.
    canvases = (panel.sphere_canvas, panel.histogram_canvas, panel.contributions_canvas)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and not all(
            c.idle and not c._resize_timer.isActive() for c in canvases):
        qapp.processEvents()
        time.sleep(0.005)
    qapp.processEvents()
    yield panel
    panel.close()
    panel.deleteLater()
    qapp.processEvents()


def _settled(qtbot, *canvases) -> None:
    """Wait until the render thread has built and rendered ``canvases`` (it re-raises their errors)."""
    qtbot.waitUntil(lambda: all(canvas.idle for canvas in canvases), timeout=30_000)
    for canvas in canvases:
        canvas.wait_idle()


def _count_draws(panel: ResultsPanel) -> dict[str, list[int]]:
    counts: dict[str, list[int]] = {}
    for name in ("sphere_canvas", "histogram_canvas", "contributions_canvas"):
        canvas = getattr(panel, name).canvas
        counts[name] = []
        # Each entry: the thread that rendered (never the GUI thread).
        canvas.mpl_connect("draw_event", lambda _event, c=counts[name]: c.append(threading.get_ident()))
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
    verdict_column = header_texts(panel.summary).index("verdict")
    for row, pose in enumerate(result.poses):
        assert float(panel.summary.item(row, max_column).text()) == pytest.approx(pose.max_distance, abs=1e-6)
        assert panel.summary.item(row, max_column).data(VALUE) == pose.max_distance
        assert panel.summary.item(row, verdict_column).text() == "FAIL"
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
    assert panel.verdict.text().startswith("PASS at the 10 survey poses — robot robot-a")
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
    canvases = [panel.sphere_canvas, panel.histogram_canvas, panel.contributions_canvas]
    qtbot.wait(300)
    _settled(qtbot, *canvases)
    # The plot on screen is rendered once; the plots of the hidden tabs once each when shown.
    assert panel.plots.currentWidget() is panel.sphere_canvas
    assert {name: len(c) for name, c in counts.items()} == {
        "sphere_canvas": 1, "histogram_canvas": 0, "contributions_canvas": 0}
    for tab in (1, 2, 0):
        panel.plots.setCurrentIndex(tab)
        qtbot.wait(50)
        _settled(qtbot, *canvases)
    assert {name: len(c) for name, c in counts.items()} == {
        "sphere_canvas": 1, "histogram_canvas": 1, "contributions_canvas": 1}
    assert threading.main_thread().ident not in {t for c in counts.values() for t in c}
    # The plots and the table show the new pose.
    pose = result.poses[target]
    assert panel.current_pose == target
    assert f"pose {target + 1}:" in panel._sphere.ax.get_title()
    assert panel.model.combination_index(0) == pose.worst_index
    heights = sum(p.get_height() for p in panel._histogram.bars.patches)
    assert heights == pose.combinations


def test_sphere_scatter_shows_every_outside_point_and_the_worst(qtbot, results_panel, failing_check):
    from robotol.app.figures.draw import get_scatter3d_offsets

    study, result = failing_check
    _settled(qtbot, results_panel.sphere_canvas)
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


def test_clear_and_show_results_without_distances(qtbot, failing_check):
    study, result = failing_check
    panel = ResultsPanel()
    qtbot.addWidget(panel)
    panel.set_check_result(study, result)
    assert panel.model.rowCount() == result.poses[result.worst_pose].combinations
    panel.clear()
    assert panel.summary.rowCount() == 0
    assert panel.model.rowCount() == 0
    assert panel.current_pose == -1
    assert panel.verdict.text() == "No check yet."
    # A check too large to keep every distance still shows its summary and worst case.
    bare = check_study(study)
    panel.set_check_result(study, bare)
    assert panel.summary.rowCount() == len(bare.poses)
    assert panel.current_pose == bare.worst_pose
    assert panel.model.rowCount() == 0
    assert not panel.table.isEnabled()
    assert "too many to keep" in panel.table_caption.text()
    _settled(qtbot, panel.sphere_canvas)
    title = panel.sphere_canvas.figure.axes[0].get_title()
    assert f"{bare.poses[bare.worst_pose].outside:,} outside" in title


# ---- Allocation panel


@pytest.fixture(scope="module")
def allocation():
    from robotol.app.gui.panels.allocation_panel import sample_allocation

    return sample_allocation()


@pytest.fixture(scope="module")
def autofix_two_poses():
    """The §VI.IV auto-fix on robot A's first two survey poses (a few exact re-checks)."""
    from robotol.app.gui.panels.allocation_panel import sample_autofix

    return sample_autofix(poses=2)


def _column(table, title):
    from robotol.app.gui.panels import header_texts

    return header_texts(table).index(title)


def _bar_intervals(container):
    return np.array([[p.get_y(), p.get_y() + p.get_height()] for p in container.patches])


def test_allocation_panel_shows_the_allocated_tolerances(qtbot, allocation):
    from robotol.app.gui.panels.allocation_panel import AllocationPanel
    from robotol.core.units import tolerance_text

    study, result = allocation
    panel = AllocationPanel()
    qtbot.addWidget(panel)
    panel.show()
    qtbot.waitExposed(panel)
    counts = []
    panel.bars_canvas.canvas.mpl_connect("draw_event", lambda _e: counts.append(1))
    panel.set_allocation(result, before=study.robot.tolerances(), study=study)
    qtbot.wait(200)
    _settled(qtbot, panel.bars_canvas, panel.steps_canvas)
    assert counts == [1]
    assert panel.summary.text().startswith("PASS" if result.check.passed else "FAIL")
    table = panel.tolerances
    after = _column(table, "after")
    before = _column(table, "before")
    shown = {table.item(r, 0).text(): r for r in range(table.rowCount())}
    assert set(shown) == set(result.tolerances)
    for pid, tol in result.tolerances.items():
        angular = is_angular(study.robot, pid)  # angles in the project's unit, degrees by default
        assert table.item(shown[pid], after).text() == tolerance_text(tol.lower, tol.upper, angular, "deg")
        old = study.robot.tolerance(pid)
        assert table.item(shown[pid], before).text() == tolerance_text(old.lower, old.upper, angular, "deg")
    # Steps: each group alone, then the combined exact check.
    steps = panel.steps
    assert [steps.item(r, 0).text() for r in range(steps.rowCount())] == [
        "link group", "joint group", "combined"]
    distance = _column(steps, "max distance [mm]")
    assert steps.item(2, distance).data(VALUE) == pytest.approx(result.check.max_distance)
    assert steps.item(0, distance).data(VALUE) == pytest.approx(result.link_group.max_distance)
    # Bars: lengths in mm, angles in degrees (the project's unit), spanning lower..upper.
    length_ax, angle_ax = panel.bars_canvas.figure.axes
    lengths = [t.get_text() for t in length_ax.get_xticklabels()]
    angles = [t.get_text() for t in angle_ax.get_xticklabels()]
    assert sorted(lengths + angles) == sorted(result.tolerances)
    after_bars = [c for c in length_ax.containers if c.get_label() == "allocated"][0]
    np.testing.assert_allclose(
        _bar_intervals(after_bars),
        [[result.tolerances[p].lower, result.tolerances[p].upper] for p in lengths], atol=1e-15)
    after_angles = [c for c in angle_ax.containers if c.get_label() == "allocated"][0]
    np.testing.assert_allclose(
        _bar_intervals(after_angles),
        [[math.degrees(result.tolerances[p].lower), math.degrees(result.tolerances[p].upper)]
         for p in angles], atol=1e-12)


def test_autofix_panel_lists_every_exact_recheck(qtbot, autofix_two_poses):
    from robotol.app.gui.panels import table_texts
    from robotol.app.gui.panels.allocation_panel import AllocationPanel

    study, result = autofix_two_poses
    assert len(result.steps) >= 2
    panel = AllocationPanel()
    qtbot.addWidget(panel)
    panel.set_autofix(result, study=study)
    steps = panel.steps
    assert steps.rowCount() == len(result.steps)
    distance = _column(steps, "max distance [mm]")
    outside = _column(steps, "outside")
    for row, step in enumerate(result.steps):
        assert steps.item(row, _column(steps, "action")).text() == step.action
        assert steps.item(row, distance).data(VALUE) == pytest.approx(step.max_distance)
        assert steps.item(row, outside).data(VALUE) == step.outside
        assert steps.item(row, _column(steps, "pass")).text() == ("pass" if step.passed else "FAIL")
    assert steps.item(0, _column(steps, "pass")).text() == "FAIL"
    # Independent exact check of the final set: the last step's distance is the truth.
    recheck = check_study(study.with_robot(result.robot))
    assert steps.item(steps.rowCount() - 1, distance).data(VALUE) == pytest.approx(
        recheck.max_distance, abs=1e-9)
    # The step plot has one bar per step and the r line.
    _settled(qtbot, panel.steps_canvas)
    ax = panel.steps_canvas.figure.axes[0]
    heights = [p.get_height() for p in ax.containers[0].patches]
    np.testing.assert_allclose(heights, [s.max_distance for s in result.steps])
    assert ax.lines[0].get_ydata()[0] == study.radius
    # The JSON document gives the same tables.
    texts = table_texts(panel.steps), table_texts(panel.tolerances)
    panel.clear()
    assert panel.steps.rowCount() == 0
    panel.set_autofix(result.to_dict(), study=study)
    assert (table_texts(panel.steps), table_texts(panel.tolerances)) == texts


def test_allocation_and_autofix_are_two_results_each_with_a_true_chart_title(qtbot, allocation,
                                                                           autofix_two_poses):
    """Issue 27 item 5: an auto-fix never replaces the allocation; each chart says what it draws."""
    from robotol.app.gui.panels import table_texts
    from robotol.app.gui.panels.allocation_panel import AllocationPanel

    study, result = allocation
    fixed_study, fixed = autofix_two_poses
    panel = AllocationPanel()
    qtbot.addWidget(panel)
    panel.resize(1024, 640)
    panel.show()
    panel.set_allocation(result, study=study)  # as the window shows it: no "before"
    allocation_texts = table_texts(panel.allocation_view.tolerances)
    panel.set_autofix(fixed, study=fixed_study)
    assert panel.results.currentWidget() is panel.autofix_view
    assert panel.latest is panel.autofix_view
    assert table_texts(panel.allocation_view.tolerances) == allocation_texts  # kept, not replaced
    assert panel.autofix_view.steps.rowCount() == len(fixed.steps)
    assert panel.results.tabText(0) == "First allocation (earlier)"
    assert panel.results.tabText(1) == "Auto-fix"
    assert panel.banner.apply.text() == "Apply auto-fixed tolerances"
    _settled(qtbot, panel.allocation_view.bars_canvas, panel.autofix_view.bars_canvas)

    def drawn(view):
        axes = view.bars_canvas.figure.axes
        return axes[0].get_title(), {c.get_label() for ax in axes for c in ax.containers}

    title, labels = drawn(panel.allocation_view)
    assert title == "Allocated tolerances: lengths"
    assert labels == {"allocated"}  # no "before" in the title without before bars
    title, labels = drawn(panel.autofix_view)
    assert title == "Before / after auto-fix: lengths"
    assert labels == {"start", "auto-fixed"}
    # With the tolerances before, the allocation's chart is before / after, and says so.
    panel.set_allocation(result, before=study.robot.tolerances(), study=study)
    _settled(qtbot, panel.allocation_view.bars_canvas)
    title, labels = drawn(panel.allocation_view)
    assert title == "Before / after allocation: lengths"
    assert labels == {"before", "allocated"}
    assert panel.results.tabText(1) == "Auto-fix (earlier)"
    assert panel.banner.apply.text() == "Apply allocated tolerances"
    panel.clear()
    assert not panel.allocation_view.has_result
    assert not panel.autofix_view.has_result
    assert panel.results.tabText(0) == "First allocation"


# ---- Transfer panel


@pytest.fixture(scope="module")
def family():
    from robotol.app.gui.panels.transfer_panel import sample_family

    return sample_family()


def _working(panel):
    table = panel.working
    return {table.item(r, 0).text(): table.item(r, 1) for r in range(table.rowCount())}


def test_transfer_panel_family_and_problem_3_working(qtbot, family):
    from robotol.app.gui.panels.transfer_panel import TransferPanel
    from robotol.core.units import tolerance_text

    panel = TransferPanel()
    qtbot.addWidget(panel)
    panel.set_transfer(family)
    assert not panel.family_box.isHidden()
    names = [panel.family.item(r, 0).text() for r in range(panel.family.rowCount())]
    assert names == [r.name for r in family.results]
    # Robot B first (Problem 1, §VI.II.I): k = k_r = 2, Table 4's ±0.075 for d1.
    working = _working(panel)
    assert working["k"].data(VALUE) == pytest.approx(2.0)
    assert working["k_r"].data(VALUE) == pytest.approx(2.0)
    final = panel.tolerances.horizontalHeaderItem(
        [panel.tolerances.horizontalHeaderItem(c).text()
         for c in range(panel.tolerances.columnCount())].index("final"))
    assert final is not None
    # Select robot D (Problem 3, §VI.III): r_C chosen 0.7 mm, m = 0.1, i1 = 7, i2 = 5.
    d = names.index("robot-d")
    panel.family.selectRow(d)
    working = _working(panel)
    assert working["problem"].text().startswith("Problem 3")
    assert working["r_C chosen"].data(VALUE) == pytest.approx(0.7)
    assert working["m"].data(VALUE) == pytest.approx(0.1)
    assert working["i1"].data(VALUE) == 7
    assert working["i2"].data(VALUE) == 5
    assert working["scale factor"].data(VALUE) == pytest.approx(5 / 7)
    result = family.results[d]
    table = panel.tolerances
    headers = [table.horizontalHeaderItem(c).text() for c in range(table.columnCount())]
    assert headers[:4] == ["parameter", "sample", "robot C", "rule (C)"]
    rows = {table.item(r, 0).text(): r for r in range(table.rowCount())}
    for pid, tol in result.tolerances.items():
        angular = is_angular(result.study.robot, pid)
        assert table.item(rows[pid], headers.index("final")).text() == tolerance_text(
            tol.lower, tol.upper, angular, "deg")
        assert table.item(rows[pid], headers.index("unit")).text() == ("°" if angular else "mm")
    # Eq. 17 for d1: 0.15 · 250/335 = ±0.111940 (the paper's ±0.112).
    assert table.item(rows["d1"], headers.index("robot C")).text() == "±0.11194"
    # The plot: robot C's r per pose (Table 10) and the final check per pose.
    _settled(qtbot, panel.canvas)
    ax = panel.canvas.figure.axes[0]
    assert len(ax.containers) == 2
    np.testing.assert_allclose([p.get_height() for p in ax.containers[1].patches],
                               [p.max_distance for p in result.check.poses])


def test_transfer_panel_single_result(qtbot, family):
    from robotol.app.gui.panels.transfer_panel import TransferPanel

    panel = TransferPanel()
    qtbot.addWidget(panel)
    result = family.results[1]  # robot B', Problem 2 (§VI.II.II case 1)
    panel.set_transfer(result)
    assert panel.family_box.isHidden()
    assert panel.summary.text().startswith("PASS — Problem 2")
    working = _working(panel)
    assert working["i2"].data(VALUE) / working["i1"].data(VALUE) == pytest.approx(0.3 / 0.5)
    panel.clear()
    assert panel.working.rowCount() == 0


# ---- Delta results panel


@pytest.fixture(scope="module")
def delta_design():
    from robotol.app.gui.panels.delta_results_panel import sample_design

    return sample_design()


def test_delta_panel_matches_the_cli_document_and_check(qtbot, delta_design):
    from robotol.app.cli.delta_design import build_report
    from robotol.app.gui.panels import table_texts
    from robotol.app.gui.panels.delta_results_panel import DeltaResultsPanel
    from robotol.core.delta import ITEMS, check_design
    from robotol.core.io.project import load_sample

    panel = DeltaResultsPanel()
    qtbot.addWidget(panel)
    panel.set_design(delta_design)
    assert panel.summary.text().startswith("PASS")
    table = panel.tolerances
    assert table.rowCount() == 7
    widths = [table.item(r, 1).data(VALUE) for r in range(7)]
    np.testing.assert_allclose(widths, delta_design.widths, rtol=1e-12)
    check = check_design(delta_design.robot)
    poses = panel.poses
    f_closed = _column(poses, "f closed loop [mm]")
    f_centroid = _column(poses, "f centroid [mm]")
    for k, pose in enumerate(check.poses):
        assert poses.item(k, f_closed).data(VALUE) == pytest.approx(pose.f_closed_loop, rel=1e-12)
        assert poses.item(k, f_centroid).data(VALUE) == pytest.approx(pose.f_centroid, rel=1e-12)
    # Fig. 8 bars: the designed widths t1..t7.
    _settled(qtbot, panel.canvas)
    widths_ax = panel.canvas.figure.axes[0]
    np.testing.assert_allclose([p.get_height() for p in widths_ax.containers[0].patches],
                               delta_design.widths, rtol=1e-12)
    assert [t.get_text() for t in widths_ax.get_xticklabels()] == [f"t{i}" for i in range(1, 8)]
    shares_ax = panel.canvas.figure.axes[1]
    assert sum(p.get_height() for p in shares_ax.containers[0].patches) == pytest.approx(100.0)
    assert list(delta_design.shares) == list(ITEMS)
    # The CLI's own document (an independent builder) gives the same tables.
    texts = table_texts(panel.tolerances), table_texts(panel.poses)
    doc, _robot = build_report(load_sample("delta").delta)
    panel.set_design(doc)
    assert (table_texts(panel.tolerances), table_texts(panel.poses)) == texts


def test_delta_panel_names_the_governing_model(qtbot, delta_design):
    from robotol.app.gui.panels.delta_results_panel import DeltaResultsPanel
    from robotol.core.delta import check_design

    panel = DeltaResultsPanel()
    qtbot.addWidget(panel)
    panel.set_design(delta_design)
    check = check_design(delta_design.robot)
    ratio = max(p.f_eq19 for p in check.poses) / check.max_f
    text = panel.summary.text()
    assert text.startswith("PASS by the closed-loop σ model (governs)")
    assert f"paper's Eq. 19 estimate — not used for the verdict, ratio {ratio:.2f}" in text
    # The legends sit below the figure, outside the data (one for all its axes).
    _settled(qtbot, panel.canvas)
    legend = [t.get_text() for lg in panel.canvas.figure.legends for t in lg.get_texts()]
    assert "closed loop (governs)" in legend
    assert "Eq. 19 estimate (not used for the verdict)" in legend


def test_delta_chart_draws_the_governing_model_and_sets_the_comparison_apart(qtbot, delta_design):
    """Issue 27 item 7: bars are the verdict's f against f_max; the Eq. 19 estimate is markers."""
    from robotol.app.gui.panels.delta_results_panel import DeltaResultsPanel
    from robotol.core.delta import check_design

    panel = DeltaResultsPanel()
    qtbot.addWidget(panel)
    panel.set_design(delta_design)
    _settled(qtbot, panel.canvas)
    f_ax = panel.canvas.figure.axes[2]
    check = check_design(delta_design.robot)
    (bars,) = f_ax.containers  # one series of bars: the governing model only
    assert bars.get_label() == "closed loop (governs)"
    heights = [p.get_height() for p in bars.patches]
    np.testing.assert_allclose(heights, [p.f for p in check.poses], rtol=1e-12)
    assert max(heights) <= check.f_max * (1 + 1e-9)  # the verdict's bars stay under f_max
    (markers,) = [line for line in f_ax.lines if line.get_label().startswith("Eq. 19")]
    assert markers.get_linestyle() == "None"  # set apart: markers, not bars
    np.testing.assert_allclose(markers.get_ydata(), [p.f_eq19 for p in check.poses], rtol=1e-12)
    assert f_ax.get_ylim()[1] >= max(p.f_eq19 for p in check.poses)  # seen whole
    assert f_ax.get_title() == "f per pose (Eq. 21): closed loop governs"


def test_combinations_are_numbered_from_1_as_the_workbook_row(results_panel, failing_check):
    """The worst combination's row header, the verdict and the workbook's "#" name the same number."""
    from robotol.core.io.excel.combinations import CombinationPlan, combination_rows

    study, result = failing_check
    panel = results_panel
    worst = result.poses[result.worst_pose]
    number = worst.worst_index + 1
    panel.select_pose(result.worst_pose)
    row = panel.model.row_of_combination(worst.worst_index)
    assert panel.model.headerData(row, Qt.Orientation.Vertical) == str(number)
    assert f"pose {result.worst_pose + 1}, combination #{number}." in panel.verdict.text()
    assert panel.summary.item(result.worst_pose, 0).text() == str(result.worst_pose + 1)
    # The workbook's Combinations sheet: column "#" of the worst combination's row.
    plan = CombinationPlan(study, result.worst_pose, result.levels, worst.combinations,
                           worst.combinations, tuple(study.robot.tolerances()))
    row = next(combination_rows(plan, worst.worst_index, worst.worst_index + 1))
    assert row[0] == number
    assert row[-2] == pytest.approx(worst.max_distance, abs=1e-9)
