"""Plot builders on a plain Agg Figure, the contributions against linear bounds and FK, the canvas."""

from __future__ import annotations

import io
import math
import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from robotol.app.figures.draw import (  # noqa: E402
    INSIDE_COLOUR,
    OUTSIDE_COLOUR,
    get_scatter3d_offsets,
    plot_contributions,
    plot_distance_histogram,
    plot_sphere_scatter,
    plot_tolerance_bars,
    scatter_sample,
    set_scatter3d_offsets,
    update_contributions,
    update_distance_histogram,
    update_sphere_scatter,
    update_tolerance_bars,
)
from robotol.core.io.project import load_sample  # noqa: E402
from robotol.core.serial.contributions import error_contributions  # noqa: E402
from robotol.core.serial.kinematics import tool_position  # noqa: E402
from robotol.core.serial.linear_bounds import linear_bounds  # noqa: E402


def _render(fig: Figure) -> None:
    fig.savefig(io.BytesIO(), format="png")


# ---- The one wrapper of matplotlib's private 3-D offsets


def test_set_scatter3d_offsets_moves_points_and_changes_their_count():
    fig = Figure()
    ax = fig.add_subplot(projection="3d")
    collection = ax.scatter([0.0, 1.0], [0.0, 1.0], [0.0, 1.0])
    _render(fig)
    new = np.random.default_rng(0).normal(size=(7, 3))
    set_scatter3d_offsets(collection, new)
    np.testing.assert_array_equal(get_scatter3d_offsets(collection), new)
    assert collection.stale
    _render(fig)
    assert len(collection.get_offsets()) == 7  # projected on the last draw
    set_scatter3d_offsets(collection, np.zeros((0, 3)))
    _render(fig)
    assert get_scatter3d_offsets(collection).shape == (0, 3)


# ---- Sphere scatter


def test_sphere_scatter_splits_inside_and_outside():
    rng = np.random.default_rng(1)
    nominal = np.array([500.0, -20.0, 300.0])
    points = nominal + rng.normal(scale=0.6, size=(500, 3))
    outside = np.linalg.norm(points - nominal, axis=1) > 1.0
    fig = Figure()
    artists = plot_sphere_scatter(fig.add_subplot(projection="3d"), nominal, points, 1.0, outside,
                                  worst=points[np.argmax(np.linalg.norm(points - nominal, axis=1))])
    _render(fig)
    inside_xyz = get_scatter3d_offsets(artists.inside)
    outside_xyz = get_scatter3d_offsets(artists.outside)
    assert len(inside_xyz) == np.count_nonzero(~outside)
    assert len(outside_xyz) == np.count_nonzero(outside)
    # Offsets from the nominal point: inside ones lie within r, outside ones beyond.
    assert np.linalg.norm(inside_xyz, axis=1).max() <= 1.0
    assert np.linalg.norm(outside_xyz, axis=1).min() > 1.0
    # The wireframe lies on the sphere of radius r around the nominal point (the origin here).
    for segment in artists.sphere._segments3d:
        np.testing.assert_allclose(np.linalg.norm(segment, axis=1), 1.0, atol=1e-12)
    lo, hi = artists.ax.get_xlim()
    assert lo <= -np.abs(points - nominal).max()
    assert hi >= np.abs(points - nominal).max()

    update_sphere_scatter(artists, nominal, points[:10], 2.0, np.zeros(10, dtype=bool))
    assert len(get_scatter3d_offsets(artists.inside)) == 10
    assert len(get_scatter3d_offsets(artists.outside)) == 0
    assert len(get_scatter3d_offsets(artists.worst)) == 0
    for segment in artists.sphere._segments3d:
        np.testing.assert_allclose(np.linalg.norm(segment, axis=1), 2.0, atol=1e-12)
    with pytest.raises(ValueError, match="outside_mask has 3 entries for 10 points"):
        update_sphere_scatter(artists, nominal, points[:10], 2.0, np.zeros(3, dtype=bool))


def test_scatter_sample_keeps_the_worst_and_every_outside_point():
    rng = np.random.default_rng(2)
    distances = rng.uniform(0.0, 1.0, 100_000)
    distances[rng.choice(100_000, 300, replace=False)] += 0.5
    outside = np.flatnonzero(distances > 1.0)
    chosen = scatter_sample(distances, 1.0, limit=20_000)
    assert chosen.size == 20_000
    assert np.unique(chosen).size == chosen.size
    assert int(np.argmax(distances)) in chosen
    assert set(outside) <= set(chosen)
    np.testing.assert_array_equal(scatter_sample(distances[:50], 1.0, limit=20_000), np.arange(50))


def test_scatter_sample_with_more_outside_points_than_the_limit():
    distances = np.linspace(0.0, 3.0, 10_001)
    chosen = scatter_sample(distances, 1.0, limit=500)
    assert chosen.size == 500
    assert 10_000 in chosen
    assert np.all(distances[chosen] > 1.0)
    with pytest.raises(ValueError, match="limit must be >= 1"):
        scatter_sample(distances, 1.0, limit=0)


# ---- Histogram


def test_histogram_counts_every_distance_and_colours_beyond_r():
    rng = np.random.default_rng(4)
    distances = rng.uniform(0.0, 1.3, 20_000)
    fig = Figure()
    artists = plot_distance_histogram(fig.add_subplot(), distances, 1.0, bins=40)
    _render(fig)
    patches = artists.bars.patches
    assert sum(p.get_height() for p in patches) == distances.size
    red = sum(p.get_height() for p in patches if p.get_facecolor() == to_rgba(OUTSIDE_COLOUR))
    blue = sum(p.get_height() for p in patches if p.get_facecolor() == to_rgba(INSIDE_COLOUR))
    assert red == np.count_nonzero(distances > 1.0)
    assert blue == np.count_nonzero(distances <= 1.0)
    assert artists.radius_line.get_xdata()[0] == 1.0
    assert artists.ax.get_yscale() == "log"

    update_distance_histogram(artists, distances[:100] * 0.5, 1.0)
    assert sum(p.get_height() for p in patches) == 100
    assert all(p.get_facecolor() == to_rgba(INSIDE_COLOUR) for p in patches if p.get_height())
    with pytest.raises(ValueError, match="at least 2 bins"):
        plot_distance_histogram(Figure().add_subplot(), distances, 1.0, bins=1)


# ---- Contributions


@pytest.fixture(scope="module")
def robot_a():
    study = load_sample("robot-a").main
    return study.robot, study.poses[0]


def test_contributions_sum_to_the_linear_worst_case_bound(robot_a):
    robot, q = robot_a
    contributions = error_contributions(robot, q)
    assert contributions.parameters == tuple(robot.tolerances())
    assert contributions.bound == pytest.approx(linear_bounds(robot, q).worst_case, rel=1e-12)
    assert contributions.shares().sum() == pytest.approx(1.0)


def test_each_contribution_matches_finite_differences_of_the_forward_kinematics(robot_a):
    robot, q = robot_a
    contributions = error_contributions(robot, q)
    q_arr = np.asarray(q)
    for pid, value in zip(contributions.parameters, contributions.values, strict=True):
        h = robot.tolerance(pid).half_width
        step = 1e-3 * h
        plus = tool_position(robot, q_arr, {pid: np.array(step)})
        minus = tool_position(robot, q_arr, {pid: np.array(-step)})
        slope = np.linalg.norm(plus - minus) / (2 * step)
        assert value == pytest.approx(slope * h, rel=1e-6, abs=1e-12), pid


def test_asymmetric_tolerance_shifts_the_centre(robot_a):
    robot, q = robot_a
    shifted = robot.with_tolerances({"d1": (0.0, 0.3)})
    contributions = error_contributions(shifted, q)
    assert contributions.centre_shift > 0.0
    assert contributions.bound == pytest.approx(linear_bounds(shifted, q).worst_case, rel=1e-12)


def test_contribution_bars_update_in_place():
    fig = Figure()
    artists = plot_contributions(fig.add_subplot(), ["d1", "a2", "q3"], [0.1, 0.3, 0.2])
    _render(fig)
    assert [p.get_width() for p in artists.bars.patches] == [0.1, 0.3, 0.2]
    assert [t.get_text() for t in artists.ax.get_yticklabels()] == ["d1", "a2", "q3"]
    update_contributions(artists, [0.5, 0.0, 0.25])
    assert [p.get_width() for p in artists.bars.patches] == [0.5, 0.0, 0.25]
    with pytest.raises(ValueError, match="2 contributions for 3 bars"):
        update_contributions(artists, [1.0, 2.0])


# ---- Tolerance bars


def test_tolerance_bars_span_lower_to_upper():
    before = np.array([[-0.15, 0.15], [-0.1, 0.1], [0.0, 0.2]])
    after = np.array([[-0.1, 0.1], [-0.05, 0.08], [0.0, 0.1]])
    fig = Figure()
    artists = plot_tolerance_bars(fig.add_subplot(), before, after, ["d1", "a1", "a2"], unit="mm")
    _render(fig)
    for bars, expected in ((artists.before, before), (artists.after, after)):
        assert bars is not None
        got = np.array([[p.get_y(), p.get_y() + p.get_height()] for p in bars.patches])
        np.testing.assert_allclose(got, expected, atol=1e-15)
    assert artists.ax.get_ylabel() == "deviation [mm]"
    lo, hi = artists.ax.get_ylim()
    assert lo < -0.15
    assert hi > 0.2

    update_tolerance_bars(artists, before, after * 2)
    got = np.array([[p.get_y(), p.get_y() + p.get_height()] for p in artists.after.patches])
    np.testing.assert_allclose(got, after * 2, atol=1e-15)

    only_after = plot_tolerance_bars(Figure().add_subplot(), None, after, ["d1", "a1", "a2"])
    assert only_after.before is None
    with pytest.raises(ValueError, match=r"after must have shape \(3, 2\)"):
        plot_tolerance_bars(Figure().add_subplot(), None, after[:2], ["d1", "a1", "a2"])


# ---- The Qt canvas


def test_canvas_expands_has_a_toolbar_and_exports(qtbot, tmp_path):
    from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg, NavigationToolbar2QT
    from PySide6.QtWidgets import QSizePolicy

    from robotol.app.gui.canvas import MplCanvas

    canvas = MplCanvas()
    qtbot.addWidget(canvas)
    assert canvas.image.sizePolicy().horizontalPolicy() == QSizePolicy.Policy.Expanding
    assert canvas.image.sizePolicy().verticalPolicy() == QSizePolicy.Policy.Expanding
    assert canvas.zoom_button is not None
    assert canvas.save_button is not None
    canvas.update_figure(lambda figure: figure.add_subplot().plot([0, 1], [math.pi, 0]))
    canvas.show()
    qtbot.waitExposed(canvas)
    magic = {"png": b"\x89PNG", "svg": b"<?xml", "pdf": b"%PDF"}
    for suffix, head in magic.items():
        path = tmp_path / f"plot.{suffix}"
        canvas.export(path)
        assert path.read_bytes().startswith(head)
    with pytest.raises(ValueError, match=r"plot\.jpg: plots export as png, svg, pdf"):
        canvas.export(tmp_path / "plot.jpg")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plot.pdf", "plot.png", "plot.svg"]
    # Zoom… opens the figure on a Qt canvas with matplotlib's navigation toolbar (pan, zoom).
    dialog = canvas.open_zoom()
    qtbot.waitExposed(dialog)
    assert dialog.findChild(NavigationToolbar2QT) is not None
    assert isinstance(canvas.figure.canvas, FigureCanvasQTAgg)
    renders = canvas.renders
    canvas.update_figure(lambda figure: figure.axes[0].set_title("changed"))
    qtbot.wait(100)
    assert canvas.renders == renders  # the render thread leaves the zoomed figure alone
    dialog.close()
    qtbot.waitUntil(lambda: canvas.renders > renders and canvas.idle, timeout=10_000)
    assert canvas.figure.axes[0].get_title() == "changed"  # queued meanwhile, applied after


# ---- Rendering off the GUI thread (issue 15, item 7)


def _red_pixels(image) -> int:
    from PySide6.QtGui import QColor

    step = 4
    return sum(QColor(image.pixel(x, y)).red() > 200 and QColor(image.pixel(x, y)).green() < 60
               for x in range(0, image.width(), step) for y in range(0, image.height(), step))


def test_figures_are_built_and_rendered_off_the_gui_thread(qtbot):
    import threading

    from robotol.app.gui.canvas import MplCanvas

    canvas = MplCanvas(toolbar=False)
    qtbot.addWidget(canvas)
    canvas.resize(400, 300)
    built_in, drawn_in = [], []
    canvas.canvas.mpl_connect("draw_event", lambda _event: drawn_in.append(threading.get_ident()))

    def build(figure):
        built_in.append(threading.get_ident())
        figure.add_subplot().plot([0, 1], [0, 1], color="red", linewidth=12)

    canvas.update_figure(build)
    canvas.wait_idle()
    assert built_in  # hidden: built, not rendered
    assert not drawn_in
    canvas.show()
    qtbot.waitUntil(lambda: canvas.rendered_count == 1, timeout=10_000)
    main = threading.main_thread().ident
    assert built_in == [built_in[0]]
    assert built_in[0] != main
    assert drawn_in
    assert main not in drawn_in
    assert canvas.render_threads == set(drawn_in)
    image = canvas.image.image
    assert (image.width(), image.height()) == (canvas.image.width(), canvas.image.height())
    assert _red_pixels(image) > 20  # the line is in the image on screen


def test_what_a_build_captured_is_released_in_the_gui_thread(qtbot):
    """A build's closure may hold the last reference of a panel; the render thread never drops it."""
    import gc
    import threading

    from PySide6.QtWidgets import QApplication

    from robotol.app.gui.canvas import MplCanvas

    released_in = []

    class Captured:  # stands for a panel (a Python-owned QWidget) that a bound-method build holds
        def __del__(self):
            released_in.append(threading.get_ident())

    canvas = MplCanvas(toolbar=False)
    qtbot.addWidget(canvas)
    canvas.resize(300, 200)
    canvas.show()
    for _ in range(5):
        captured = Captured()
        canvas.update_figure(lambda figure, held=captured: figure.clear())
        del captured  # now only the queued build holds it
        canvas.wait_idle()
    qtbot.waitUntil(lambda: len(released_in) == 5, timeout=10_000)
    QApplication.processEvents()
    gc.collect()
    assert released_in == [threading.main_thread().ident] * 5


def test_a_resize_renders_again_once_at_the_new_size(qtbot):
    from robotol.app.gui.canvas import MplCanvas

    canvas = MplCanvas(toolbar=False)
    qtbot.addWidget(canvas)
    canvas.resize(400, 300)
    canvas.update_figure(lambda figure: figure.add_subplot().plot([0, 1], [0, 1], color="red", linewidth=12))
    canvas.show()
    qtbot.waitUntil(lambda: canvas.rendered_count == 1 and canvas.idle, timeout=10_000)
    assert canvas.image.image.width() == 400
    for width in (450, 500, 560, 600):  # a drag (the events come before the debounce ends): one render
        canvas.resize(width, 320)
    qtbot.waitUntil(lambda: canvas.rendered_count == 2 and canvas.idle, timeout=10_000)
    qtbot.wait(300)
    assert canvas.rendered_count == 2
    image = canvas.image.image
    assert (image.width(), image.height()) == (600, 320) == (canvas.image.width(), canvas.image.height())
    assert _red_pixels(image) > 20


def test_builds_reach_the_render_thread_only_after_the_window_has_repainted(qtbot):
    """A result's table repaint never competes with its plots' render for the GIL (issue 15 item 7)."""
    import time

    from PySide6.QtWidgets import QWidget

    from robotol.app.gui.canvas import MplCanvas

    events: list[str] = []

    class Table(QWidget):
        def paintEvent(self, event):
            events.append("paint")

    table = Table()
    qtbot.addWidget(table)
    table.resize(200, 100)
    table.show()
    canvas = MplCanvas(toolbar=False)
    qtbot.addWidget(canvas)
    canvas.resize(400, 300)
    canvas.show()
    qtbot.waitUntil(lambda: canvas.rendered_count == 1 and canvas.idle, timeout=10_000)
    qtbot.wait(50)
    events.clear()
    table.update()  # as a model reset does, before the panel updates its plots
    canvas.update_figure(lambda figure: events.append("build"))  # appended in the render thread
    time.sleep(0.1)  # the render thread is free to run anything it was handed
    assert events == []
    assert not canvas.idle
    qtbot.waitUntil(lambda: canvas.rendered_count == 2 and canvas.idle, timeout=10_000)
    assert events == ["paint", "build"]
    # wait_idle hands over builds still waiting for the repaint (no deadlock in tests or export).
    canvas.update_figure(lambda figure: events.append("built at once"))
    canvas.wait_idle(timeout=10)
    assert events[-1] == "built at once"


def test_the_application_start_lets_the_gui_thread_have_the_gil_within_a_millisecond(qtbot):
    """Set where the application starts (issue 23 item 6), not by the render thread's constructor."""
    import sys

    from PySide6.QtWidgets import QApplication

    from robotol.app.gui.startup import GIL_SWITCH_INTERVAL_S, configure_application

    before = sys.getswitchinterval()
    try:
        sys.setswitchinterval(0.005)  # Python's default
        configure_application(QApplication.instance())
        assert GIL_SWITCH_INTERVAL_S <= 0.001
        assert sys.getswitchinterval() == pytest.approx(GIL_SWITCH_INTERVAL_S, abs=1e-9)
        sys.setswitchinterval(0.0005)
        configure_application(QApplication.instance())
        assert sys.getswitchinterval() == pytest.approx(0.0005, abs=1e-9)  # never raised
    finally:
        sys.setswitchinterval(before)


# ---- Dark palette (issue 17 item 5)


def test_plots_and_outside_rows_follow_the_dark_palette(qtbot):
    from matplotlib.colors import to_hex
    from PySide6.QtCore import Qt as _Qt
    from PySide6.QtGui import QPalette
    from PySide6.QtWidgets import QApplication

    from robotol.app.gui.canvas import MplCanvas
    from robotol.app.gui.models.combinations_model import CombinationsModel
    from robotol.app.gui.palette import dark_palette
    from robotol.core.model import DHJoint, SerialRobot, Tolerance
    from robotol.core.serial.check import scan_pose

    app = QApplication.instance()
    light = app.palette()
    canvas = MplCanvas()
    qtbot.addWidget(canvas)
    ax = canvas.figure.add_subplot()
    ax.plot([0, 1], [0, 1], label="a")
    ax.legend()
    canvas.draw_idle()
    assert to_hex(canvas.figure.get_facecolor()) == "#ffffff"
    try:
        app.setPalette(dark_palette())
        qtbot.waitUntil(lambda: to_hex(canvas.figure.get_facecolor()) != "#ffffff", timeout=2000)
        base = dark_palette().color(QPalette.ColorRole.Base).name()
        assert to_hex(ax.get_facecolor()) == base
        text = dark_palette().color(QPalette.ColorRole.WindowText).name()
        assert to_hex(ax.xaxis.label.get_color()) == text
    finally:
        app.setPalette(light)
    qtbot.waitUntil(lambda: to_hex(canvas.figure.get_facecolor()) == "#ffffff", timeout=2000)
    # An outside row brings its own dark text with its pink background.
    robot = SerialRobot(name="arm", joints=(DHJoint(a=100.0, tolerances={"a": Tolerance.symmetric(1.0)}),))
    check = scan_pose(robot, (0.0,), 0.5, keep_distances=True)
    model = CombinationsModel()
    model.set_pose(robot, (0.0,), check.distances, 0.5)
    outside = [r for r in range(model.rowCount())
               if model.data(model.index(r, model.outside_column), _Qt.ItemDataRole.EditRole)]
    assert outside
    for column in range(model.columnCount()):
        index = model.index(outside[0], column)
        background = model.data(index, _Qt.ItemDataRole.BackgroundRole).color()
        foreground = model.data(index, _Qt.ItemDataRole.ForegroundRole).color()
        assert abs(background.lightness() - foreground.lightness()) > 120


def test_ranked_contributions_put_the_largest_share_on_top_with_the_cumulative_line():
    from robotol.app.figures.draw import plot_ranked_contributions

    fig = Figure(layout="constrained")
    ax = fig.add_subplot()
    names = ["d1", "a2", "q3", "q4"]
    order = plot_ranked_contributions(ax, names, [0.1, 0.4, 0.2, 0.3], [0.1, 0.35, 0.25, 0.3])
    _render(fig)
    assert [names[i] for i in order] == ["a2", "q4", "q3", "d1"]
    # Each name with its share (40 % of the one-at-a-time sum 1.0 mm, …), not a label on the bar.
    assert [t.get_text() for t in ax.get_yticklabels()] == ["a2  40 %", "q4  30 %", "q3  20 %", "d1  10 %"]
    assert not [t for t in ax.texts if t.get_text().endswith("%")]
    widths = [p.get_width() for p in ax.containers[0].patches]
    np.testing.assert_allclose(widths, [40.0, 30.0, 20.0, 10.0])
    cumulative = [line for line in ax.get_lines() if line.get_label() == "cumulative"][0]
    np.testing.assert_allclose(cumulative.get_xdata(), [40.0, 70.0, 90.0, 100.0])
    legend, = fig.legends  # below the figure, outside the data
    assert {t.get_text() for t in legend.get_texts()} == {"one at a time", "linear", "cumulative"}
