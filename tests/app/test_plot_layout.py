"""Charts at the sizes a 1024×700 window gives them: no text clipped by the figure, none overlapping.

Each chart is rendered by Agg at the plot area's size in pixels (330 × 480 beside
the tables at 1024 px) and the drawn texts' boxes are measured (issue 17 item 4).
"""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.text import Text

from robotol.app.figures.draw import (
    plot_distance_histogram,
    plot_grouped_bars,
    plot_ranked_contributions,
    plot_sphere_scatter,
    plot_tolerance_bars,
)
from robotol.app.figures.figure_style import legend_columns, legend_outside, thin_tick_labels, wrap_axis_label

#: The plot area beside the tables in a 1024 × 700 window, inches at 100 dpi.
NARROW = (3.3, 4.8)
#: The chart of the Transfer tab at 1024 × 700: wide and short.
SHORT = (4.6, 1.9)
TWELVE = ["q1", "d1", "a1", "q2", "a2", "q3", "a3", "q4", "d4", "q5", "q6", "d6"]


def _figure(size: tuple[float, float]) -> Figure:
    figure = Figure(figsize=size, dpi=100, layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def _drawn_texts(figure: Figure) -> list[Text]:
    """The non-empty texts of the last draw, without tick labels beyond the axis limits (not drawn)."""
    figure.canvas.draw()
    hidden = set()
    for ax in figure.axes:
        for axis in ax._axis_map.values():
            low, high = sorted(axis.get_view_interval())
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                if not low - 1e-9 * (high - low) <= tick.get_loc() <= high + 1e-9 * (high - low):
                    hidden.update((id(tick.label1), id(tick.label2)))
    return [t for t in figure.findobj(Text) if t.get_visible() and t.get_text().strip()
            and id(t) not in hidden and t.get_window_extent().width > 0]


def _clipped(figure: Figure) -> list[str]:
    """Texts that reach beyond the figure's edges (one pixel of slack), and the same for whole axes."""
    box = figure.bbox
    out = []
    for text in _drawn_texts(figure):
        extent = text.get_window_extent()
        inside = (box.x0 - 1 <= extent.x0 and extent.x1 <= box.x1 + 1
                  and box.y0 - 1 <= extent.y0 and extent.y1 <= box.y1 + 1)
        if not inside:
            out.append(f"{text.get_text()!r} at x {extent.x0:.0f}..{extent.x1:.0f}, "
                       f"y {extent.y0:.0f}..{extent.y1:.0f} of {box.width:.0f} × {box.height:.0f}")
    tight = figure.get_tightbbox().transformed(figure.dpi_scale_trans)  # everything drawn, px
    if tight.x0 < -1 or tight.y0 < -1 or tight.x1 > box.width + 1 or tight.y1 > box.height + 1:
        out.append(f"drawn area {tight.x0:.0f}..{tight.x1:.0f} × {tight.y0:.0f}..{tight.y1:.0f}")
    return out


def _overlapping(labels: list[Text]) -> list[tuple[str, str]]:
    boxes = [(t.get_text(), t.get_window_extent()) for t in labels if t.get_text()]
    return [(a, b) for k, (a, first) in enumerate(boxes) for b, second in boxes[k + 1:]
            if first.overlaps(second)]


#: The plot area at 1600 × 1000.
LARGE = (5.9, 8.1)


@pytest.mark.parametrize("size", [NARROW, LARGE])
def test_sphere_scatter_keeps_its_axis_labels_title_and_legend_inside_a_narrow_plot(size):
    figure = _figure(size)
    points = np.random.default_rng(0).normal(scale=0.4, size=(400, 3))
    outside = np.linalg.norm(points, axis=1) > 1.0
    artists = plot_sphere_scatter(figure.add_subplot(projection="3d"), np.zeros(3), points, 1.0, outside,
                                  worst=points[0], title="pose 9: 20,000 of 531,441 tool points\n"
                                                         "0 outside r = 1 mm")
    assert not _clipped(figure)
    assert artists.ax.get_legend() is None  # below the figure, not over the sphere
    legend, = figure.legends
    assert {t.get_text() for t in legend.get_texts()} == {"inside r", "outside r", "worst"}
    drawn = {t.get_text() for t in _drawn_texts(figure)}
    assert {"ΔX [mm]", "ΔY [mm]", "ΔZ [mm]"} <= drawn
    shown = {id(t) for t in _drawn_texts(figure)}
    ax = artists.ax
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        ticks = [t for t in axis.get_ticklabels() if id(t) in shown]
        assert 3 <= len(ticks) <= 6
        assert not _overlapping(ticks + [axis.label]), axis.label.get_text()


def test_stacked_ranked_contributions_of_twelve_parameters_neither_clip_nor_overlap():
    figure = _figure(NARROW)
    rng = np.random.default_rng(1)
    titles = ("pose 9\n(one at a time: Σ 1.2519 mm)", "all poses\n(each parameter's largest)")
    for k, title in enumerate(titles, start=1):
        worst = rng.uniform(0.0, 0.2, size=12)
        plot_ranked_contributions(figure.add_subplot(2, 1, k), TWELVE, worst, worst * 0.9, title=title)
    assert not _clipped(figure)
    top, bottom = figure.axes
    for ax in (top, bottom):
        assert not _overlapping(ax.get_yticklabels()), ax.get_title()
    # One x label, under the lower chart; the legend in rows of two below everything.
    assert top.get_xlabel() == ""
    assert bottom.get_xlabel() == "share of the worst case [%]"
    legend, = figure.legends
    assert legend._ncols == 2
    assert legend.get_window_extent().y1 <= bottom.get_tightbbox().y0 + 1


def test_histogram_and_tolerance_bars_fit_a_narrow_plot():
    figure = _figure(NARROW)
    distances = np.random.default_rng(2).gamma(4.0, 0.08, size=5000)
    plot_distance_histogram(figure.add_subplot(), distances, 1.0,
                            title="pose 9: max 0.8692 mm\n0 % outside r\nmean 0.3203 mm, σ 0.1309 mm")
    assert not _clipped(figure)
    figure = _figure(NARROW)
    intervals = np.column_stack([-np.linspace(0.05, 0.12, 12), np.linspace(0.05, 0.12, 12)])
    plot_tolerance_bars(figure.add_subplot(), intervals * 1.2, intervals, TWELVE, unit="mm",
                        title="auto-fix: lengths")
    assert not _clipped(figure)
    assert not _overlapping(figure.axes[0].get_xticklabels())


def test_a_short_per_pose_chart_keeps_its_y_label_and_upright_pose_numbers():
    figure = _figure(SHORT)
    poses = [str(k) for k in range(1, 11)]
    plot_grouped_bars(figure.add_subplot(), poses, {"robot-b: final": np.linspace(0.3, 0.45, 10)},
                      limits={"r = 0.5 mm": 0.5}, ylabel="largest distance [mm]", xlabel="survey pose",
                      title="robot-b: exact check per survey pose")
    ax = figure.axes[0]
    assert not _clipped(figure)
    assert ax.get_ylabel() == "largest distance\n[mm]"
    assert {t.get_rotation() for t in ax.get_xticklabels()} == {0.0}  # ten short numbers fit upright
    assert not _overlapping(ax.get_xticklabels())


@pytest.mark.parametrize(("labels", "columns"), [
    (["linear", "cumulative", "one at a time"], 2),
    (["inside r", "outside r", "worst"], 3),
    (["f_max = 0.05 mm", "Eq. 19 estimate (not used for the verdict)", "closed loop (governs)"], 1),
    (["a", "b", "c", "d", "e"], 4),
])
def test_legend_columns_fill_a_narrow_row(labels, columns):
    assert legend_columns(labels) == columns


def test_legend_rows_chosen_for_a_narrow_plot_fit_it():
    """The columns legend_columns picks, drawn at the narrow width, stay inside the figure."""
    for labels in (["linear", "cumulative", "one at a time"], ["inside r", "outside r", "worst"],
                   ["before (robot-a)", "after auto-fix", "r = 1 mm"]):
        figure = _figure(NARROW)
        ax = figure.add_subplot()
        for label in labels:
            ax.plot([0, 1], [0, 1], label=label)
        legend_outside(ax)
        assert not _clipped(figure), labels


def test_axis_labels_wrap_their_unit_only_when_long():
    assert wrap_axis_label("largest distance [mm]") == "largest distance\n[mm]"
    assert wrap_axis_label("t [mm]") == "t [mm]"
    assert wrap_axis_label("combinations and more") == "combinations and more"


def test_long_x_tick_labels_turn_and_short_ones_stay_upright():
    figure = _figure(NARROW)
    ax = figure.add_subplot()
    ax.set_xticks(range(12), [f"step {k}: loosen" for k in range(12)])
    thin_tick_labels(ax, "x")
    assert {t.get_rotation() for t in ax.get_xticklabels()} == {45.0}
    ax = figure.add_subplot()
    ax.set_xticks(range(12), TWELVE)
    thin_tick_labels(ax, "x")
    assert {t.get_rotation() for t in ax.get_xticklabels()} == {0.0}
