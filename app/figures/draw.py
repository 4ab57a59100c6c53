"""Qt-free plot builders: each takes a matplotlib ``Axes`` and returns handles to its artists.

The panels create the artists once with a ``plot_*`` function and then update
them in place with the matching ``update_*`` function followed by one
``canvas.draw_idle()``; nothing here calls pyplot, so every builder is tested
on a plain Agg :class:`~matplotlib.figure.Figure`.

* :func:`plot_sphere_scatter` — perturbed tool points around the nominal one
  inside the permitted sphere, drawn as a wireframe (serial paper Figs. 9, 12, 13).
* :func:`plot_tolerance_bars` — tolerance intervals before / after an allocation
  or auto-fix (in the manner of the parallel paper's Fig. 8).
* :func:`plot_distance_histogram` — distances of every combination with r marked.
* :func:`plot_contributions` — each parameter's first-order share of the error.
* :func:`plot_ranked_contributions` — the contributions ranked by their % share of
  the worst case (one at a time, 3DCS's HLM), the linear share beside, and the
  cumulative share as a line.
* :func:`plot_accuracy_map` — the linear worst-case error over two joints as a
  heat map, r as a contour, the worst pose found marked (``robotol.core.workspace.search``).
* :func:`scatter_sample` — the ≤ 20k combinations a scatter shows.
* :func:`set_scatter3d_offsets` — the one place that touches matplotlib's
  private ``_offsets3d``.

Units: mm for distances and points; the caller chooses the unit of tolerance bars.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.container import BarContainer
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d import Axes3D
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Path3DCollection
from numpy.typing import ArrayLike, NDArray

from robotol.app.figures.figure_style import legend_outside, thin_tick_labels, wrap_axis_label

Array = NDArray[np.float64]

INSIDE_COLOUR = "#2b7bba"
OUTSIDE_COLOUR = "#d62728"
#: The worst point: orange with a black edge, visible on white and on a dark palette.
WORST_COLOUR = "#ff9900"
SPHERE_COLOUR = "#7f7f7f"
ZERO_COLOUR = "#808080"
BEFORE_COLOUR = "#9ecae1"
AFTER_COLOUR = "#08519c"

#: Scale of the 3-D box in its axes: below 1 leaves room for the ΔZ label in a narrow plot.
SPHERE_ZOOM = 0.8
#: Most points a 3-D scatter shows (more only slow the drawing down).
SCATTER_LIMIT = 20_000


# ---- Helpers


def set_scatter3d_offsets(collection: Path3DCollection, xyz: ArrayLike) -> None:
    """Move the points of a 3-D scatter in place.

    matplotlib has no public setter for the data coordinates of a
    :class:`~mpl_toolkits.mplot3d.art3d.Path3DCollection`; this wraps the private
    ``_offsets3d`` so that a change in matplotlib breaks here only (and in its test).

    Parameters
    ----------
    collection : Path3DCollection
        Returned by ``Axes3D.scatter``, with one colour and one size for all points.
    xyz : array-like, shape (k, 3)
        New data coordinates; ``k`` may differ from the current count.
    """
    points = np.asarray(xyz, dtype=float).reshape(-1, 3)
    collection._offsets3d = (points[:, 0].copy(), points[:, 1].copy(), points[:, 2].copy())
    collection.stale = True


def get_scatter3d_offsets(collection: Path3DCollection) -> Array:
    """Data coordinates of a 3-D scatter, shape (k, 3) (the inverse of :func:`set_scatter3d_offsets`)."""
    x, y, z = collection._offsets3d
    return np.column_stack([np.asarray(x, float), np.asarray(y, float), np.asarray(z, float)])


def scatter_sample(
    distances: ArrayLike, radius: float, limit: int = SCATTER_LIMIT, *, seed: int = 0
) -> NDArray[np.int64]:
    """Indices of the combinations a scatter shows, at most ``limit`` of them.

    The worst combination is always included, then every combination outside
    the sphere (a seeded random subset of them if they alone exceed ``limit``),
    then a seeded random subset of the inside ones to fill up to ``limit``.

    Parameters
    ----------
    distances : array-like, shape (n,)
        Distance of each combination from the nominal point, mm.
    radius : float
        Permitted sphere radius r, mm.
    limit : int
        Largest number of indices returned (>= 1).

    Returns
    -------
    ndarray of int64, shape (min(n, limit),)
        Sorted combination indices.
    """
    dist = np.asarray(distances, dtype=float).reshape(-1)
    if limit < 1:
        raise ValueError(f"scatter limit must be >= 1, got {limit}")
    n = dist.size
    if n <= limit:
        return np.arange(n, dtype=np.int64)
    rng = np.random.default_rng(seed)
    worst = int(np.argmax(dist))
    outside = np.flatnonzero(dist > radius)
    outside = outside[outside != worst]
    room = limit - 1
    if outside.size > room:
        outside = rng.choice(outside, room, replace=False)
    room -= outside.size
    inside = np.flatnonzero(dist <= radius)
    inside = inside[inside != worst]
    if room and inside.size:
        inside = rng.choice(inside, min(room, inside.size), replace=False)
    else:
        inside = inside[:0]
    return np.sort(np.concatenate([[worst], outside, inside]).astype(np.int64))


def sphere_wireframe(centre: ArrayLike, radius: float, meridians: int = 12,
                     parallels: int = 7, resolution: int = 49) -> list[Array]:
    """Polylines of a wireframe sphere: ``meridians`` great half-circles and ``parallels`` circles.

    Returns a list of arrays of shape (resolution, 3), mm.
    """
    c = np.asarray(centre, dtype=float).reshape(3)
    t = np.linspace(0.0, 2.0 * np.pi, resolution)
    segments = []
    for lon in np.linspace(0.0, np.pi, meridians, endpoint=False):
        segments.append(c + radius * np.column_stack(
            [np.cos(lon) * np.cos(t), np.sin(lon) * np.cos(t), np.sin(t)]))
    for lat in np.linspace(-np.pi / 2, np.pi / 2, parallels + 2)[1:-1]:
        segments.append(c + radius * np.column_stack(
            [np.cos(lat) * np.cos(t), np.cos(lat) * np.sin(t), np.full_like(t, np.sin(lat))]))
    return segments


# ---- Sphere scatter


@dataclass
class SphereScatter:
    """Artists of :func:`plot_sphere_scatter` (updated by :func:`update_sphere_scatter`)."""

    ax: Axes3D
    sphere: Line3DCollection
    inside: Path3DCollection
    outside: Path3DCollection
    worst: Path3DCollection


def plot_sphere_scatter(
    ax: Axes3D,
    nominal: ArrayLike,
    points: ArrayLike,
    radius: float,
    outside_mask: ArrayLike,
    *,
    worst: ArrayLike | None = None,
    title: str | None = None,
) -> SphereScatter:
    """Perturbed tool points around the nominal one with the permitted sphere (serial paper Figs. 9, 12, 13).

    The axes show offsets from the nominal point (ΔX, ΔY, ΔZ in mm), so a
    sphere of 1 mm around a point 600 mm from the base stays readable.

    Parameters
    ----------
    ax : Axes3D
        A ``projection="3d"`` axes.
    nominal : array-like, shape (3,)
        Nominal tool point, mm.
    points : array-like, shape (k, 3)
        Perturbed tool points, mm.
    radius : float
        Permitted sphere radius r, mm.
    outside_mask : array-like of bool, shape (k,)
        True for points farther than r from ``nominal``.
    worst : array-like, shape (3,), optional
        The worst point, drawn as a black cross.
    """
    sphere = Line3DCollection(sphere_wireframe(np.zeros(3), radius), colors=SPHERE_COLOUR,
                              linewidths=0.5, alpha=0.6)
    ax.add_collection3d(sphere, autolim=False)
    inside = ax.scatter([], [], [], s=2, c=INSIDE_COLOUR, depthshade=False, label="inside r", alpha=0.5)
    # Outside points larger, edged and drawn last: in projection they may fall inside the outline.
    outside = ax.scatter([], [], [], s=18, c=OUTSIDE_COLOUR, edgecolors="black", linewidths=0.4,
                         depthshade=False, label="outside r", zorder=3)
    worst_artist = ax.scatter([], [], [], s=220, c=WORST_COLOUR, marker="*", edgecolors="black",
                              linewidths=0.8, depthshade=False, label="worst", zorder=4)
    ax.set_xlabel("ΔX [mm]")
    ax.set_ylabel("ΔY [mm]")
    ax.set_zlabel("ΔZ [mm]")
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):  # about five ticks: more crowd the foreshortened axes
        axis.set_major_locator(MaxNLocator(nbins=4))
    artists = SphereScatter(ax, sphere, inside, outside, worst_artist)
    update_sphere_scatter(artists, nominal, points, radius, outside_mask, worst=worst, title=title)
    legend_outside(ax)  # below the figure: inside, it hides the sphere's top
    return artists


def update_sphere_scatter(
    artists: SphereScatter,
    nominal: ArrayLike,
    points: ArrayLike,
    radius: float,
    outside_mask: ArrayLike,
    *,
    worst: ArrayLike | None = None,
    title: str | None = None,
) -> None:
    """Move the artists of :func:`plot_sphere_scatter` to new data (no redraw)."""
    p0 = np.asarray(nominal, dtype=float).reshape(3)
    offsets = np.asarray(points, dtype=float).reshape(-1, 3) - p0
    mask = np.asarray(outside_mask, dtype=bool).reshape(-1)
    if mask.shape[0] != offsets.shape[0]:
        raise ValueError(f"outside_mask has {mask.shape[0]} entries for {offsets.shape[0]} points")
    artists.sphere.set_segments(sphere_wireframe(np.zeros(3), radius))
    set_scatter3d_offsets(artists.inside, offsets[~mask])
    set_scatter3d_offsets(artists.outside, offsets[mask])
    worst_offsets = np.zeros((0, 3)) if worst is None else np.asarray(worst, float).reshape(1, 3) - p0
    set_scatter3d_offsets(artists.worst, worst_offsets)
    extent = max(float(radius), float(np.abs(offsets).max(initial=0.0))) * 1.05
    ax = artists.ax
    ax.set_xlim(-extent, extent)
    ax.set_ylim(-extent, extent)
    ax.set_zlim(-extent, extent)
    ax.set_box_aspect((1.0, 1.0, 1.0), zoom=SPHERE_ZOOM)
    if title is not None:
        ax.set_title(title, fontsize="medium")


# ---- Distance histogram


@dataclass
class DistanceHistogram:
    """Artists of :func:`plot_distance_histogram`."""

    ax: Axes
    bars: BarContainer
    radius_line: Line2D
    bins: int


def _histogram(distances: Array, radius: float, bins: int) -> tuple[Array, Array]:
    """Counts and edges of ``bins`` bins over [0, 1.02·max(max distance, r)] with r one of the edges."""
    top = max(float(distances.max(initial=0.0)), float(radius)) * 1.02
    n_inside = int(np.clip(round(bins * radius / top), 1, bins - 1))
    edges = np.concatenate([np.linspace(0.0, radius, n_inside + 1),
                            np.linspace(radius, top, bins - n_inside + 1)[1:]])
    counts, _ = np.histogram(distances, bins=edges)
    return counts, edges


def plot_distance_histogram(ax: Axes, distances: ArrayLike, radius: float, *, bins: int = 60,
                            title: str | None = None) -> DistanceHistogram:
    """Histogram of the combinations' distances from the nominal point, r marked.

    r is a bin edge, so every bar is wholly inside (blue) or beyond r (red);
    a distance of exactly r falls in the first red bin. Counts are on a log axis, since a few outside
    combinations among half a million would otherwise be invisible.

    Parameters
    ----------
    distances : array-like, shape (n,)
        mm.
    radius : float
        Permitted sphere radius r, mm.
    bins : int
        Number of bins over [0, 1.02·max(max distance, r)] (>= 2), equal on each side of r.
    """
    if bins < 2:
        raise ValueError(f"a distance histogram needs at least 2 bins, got {bins}")
    if not radius > 0:
        raise ValueError(f"radius must be > 0 mm, got {radius}")
    dist = np.asarray(distances, dtype=float).reshape(-1)
    counts, edges = _histogram(dist, radius, bins)
    bars = ax.bar(edges[:-1], counts, width=np.diff(edges), align="edge", color=INSIDE_COLOUR,
                  edgecolor="white", linewidth=0.3)
    radius_line = ax.axvline(radius, color=OUTSIDE_COLOUR, linestyle="--", linewidth=1.2,
                             label="r")
    ax.set_xlabel("distance from nominal point [mm]")
    ax.set_ylabel("combinations")
    ax.legend(loc="upper left", fontsize="small")
    artists = DistanceHistogram(ax, bars, radius_line, bins)
    update_distance_histogram(artists, dist, radius, title=title)
    ax.set_yscale("log")
    return artists


def update_distance_histogram(artists: DistanceHistogram, distances: ArrayLike, radius: float,
                              *, title: str | None = None) -> None:
    """Give the histogram's bars new heights and positions in place (no redraw)."""
    dist = np.asarray(distances, dtype=float).reshape(-1)
    counts, edges = _histogram(dist, radius, artists.bins)
    for rect, count, left, right in zip(artists.bars.patches, counts, edges[:-1], edges[1:],
                                        strict=True):
        rect.set_x(left)
        rect.set_width(right - left)
        rect.set_height(count)
        rect.set_facecolor(OUTSIDE_COLOUR if left >= radius else INSIDE_COLOUR)
    artists.radius_line.set_xdata([radius, radius])
    artists.radius_line.set_label(f"r = {radius:g} mm")
    ax = artists.ax
    ax.legend(loc="upper left", fontsize="small")
    ax.set_xlim(0.0, edges[-1])
    ax.set_ylim(0.8, max(float(counts.max(initial=1)), 1.0) * 30.0)  # headroom for the legend
    if title is not None:
        ax.set_title(title, fontsize="medium")


def plot_binned_histogram(ax: Axes, edges: ArrayLike, counts: ArrayLike, radius: float, *,
                          ylabel: str = "samples", title: str | None = None) -> BarContainer:
    """Counts already binned (``len(edges) == len(counts) + 1``, mm), r marked, bars beyond r red.

    For a histogram a job has binned (the Monte Carlo check's sampled distances): the
    same look as :func:`plot_distance_histogram`, counts on a log axis.
    """
    edge_arr = np.asarray(edges, dtype=float).reshape(-1)
    count_arr = np.asarray(counts, dtype=float).reshape(-1)
    if edge_arr.size != count_arr.size + 1 or count_arr.size < 1:
        raise ValueError(f"a binned histogram needs one more edge than counts, got {edge_arr.size} "
                         f"edges and {count_arr.size} counts")
    colours = [OUTSIDE_COLOUR if left >= radius else INSIDE_COLOUR for left in edge_arr[:-1]]
    bars = ax.bar(edge_arr[:-1], count_arr, width=np.diff(edge_arr), align="edge", color=colours,
                  edgecolor="white", linewidth=0.3)
    ax.axvline(radius, color=OUTSIDE_COLOUR, linestyle="--", linewidth=1.2, label=f"r = {radius:g} mm")
    ax.set_xlabel("distance from nominal point [mm]")
    ax.set_ylabel(ylabel)
    ax.set_yscale("log")
    ax.set_xlim(0.0, float(edge_arr[-1]))
    ax.set_ylim(0.8, max(float(count_arr.max(initial=1.0)), 1.0) * 30.0)  # headroom for the legend
    ax.legend(loc="upper left", fontsize="small")
    if title is not None:
        ax.set_title(title, fontsize="medium")
    return bars


# ---- Contributions


@dataclass
class ContributionBars:
    """Artists of :func:`plot_contributions`."""

    ax: Axes
    bars: BarContainer
    names: tuple[str, ...]


def plot_contributions(ax: Axes, names: Sequence[str], values: ArrayLike, *,
                       unit: str = "mm", title: str | None = None) -> ContributionBars:
    """Horizontal bars of each parameter's contribution to the tool point error.

    Parameters
    ----------
    names : sequence of str, length P
        Parameter ids, drawn top to bottom in this order.
    values : array-like, shape (P,)
        Contribution of each parameter (for example ``‖J_k‖·h_k``), in ``unit``.
    """
    vals = np.asarray(values, dtype=float).reshape(-1)
    if vals.size != len(names):
        raise ValueError(f"{vals.size} contributions for {len(names)} parameter names")
    positions = np.arange(len(names))
    bars = ax.barh(positions, vals, color=AFTER_COLOUR, height=0.7)
    ax.set_yticks(positions, list(names))
    thin_tick_labels(ax, "y")
    ax.invert_yaxis()
    ax.set_xlabel(f"first-order contribution ‖J_k‖·h_k [{unit}]")
    artists = ContributionBars(ax, bars, tuple(names))
    update_contributions(artists, vals, title=title)
    return artists


def update_contributions(artists: ContributionBars, values: ArrayLike, *,
                         title: str | None = None) -> None:
    """New bar lengths for the same parameters (no redraw)."""
    vals = np.asarray(values, dtype=float).reshape(-1)
    if vals.size != len(artists.names):
        raise ValueError(f"{vals.size} contributions for {len(artists.names)} bars")
    for rect, value in zip(artists.bars.patches, vals, strict=True):
        rect.set_width(value)
    artists.ax.set_xlim(0.0, max(float(vals.max(initial=0.0)), 1e-12) * 1.1)
    if title is not None:
        artists.ax.set_title(title, fontsize="medium")


def plot_ranked_contributions(ax: Axes, names: Sequence[str], worst_case: ArrayLike, linear: ArrayLike,
                              *, title: str | None = None) -> NDArray[np.int64]:
    """Contributions ranked, largest on top, as % shares; returns the order drawn (indices of ``names``).

    Parameters
    ----------
    names : sequence of str, length P
    worst_case : array-like, shape (P,)
        One-at-a-time distances (each parameter alone at its worst limit), mm:
        the bars, as % of their sum; each tick label is the name and its % share.
    linear : array-like, shape (P,)
        ``‖J_k‖ h_k``, mm: drawn as a tick at its % of its own sum.
    """
    wc = np.asarray(worst_case, dtype=float).reshape(-1)
    lin = np.asarray(linear, dtype=float).reshape(-1)
    if wc.size != len(names) or lin.size != len(names):
        raise ValueError(f"{wc.size} and {lin.size} contributions for {len(names)} parameter names")
    order = np.argsort(-wc, kind="stable").astype(np.int64)

    def percent(values: Array) -> Array:
        total = float(values.sum())
        return 100.0 * values[order] / total if total > 0 else np.zeros(len(order))

    share, linear_share = percent(wc), percent(lin)
    positions = np.arange(len(order), dtype=float)
    ax.barh(positions, share, color=AFTER_COLOUR, height=0.7, label="one at a time")
    ax.scatter(linear_share, positions, marker="|", s=90, linewidths=1.5, color=BEFORE_COLOUR, zorder=3,
               label="linear")
    ax.plot(np.cumsum(share), positions, color=OUTSIDE_COLOUR, marker="o", markersize=3, linewidth=1.0,
            label="cumulative")
    # Each share beside its name: at the bar's end it would sit on the cumulative line.
    ax.set_yticks(positions, [f"{names[i]}  {v:.0f} %" for i, v in zip(order, share, strict=True)])
    ax.invert_yaxis()
    thin_tick_labels(ax, "y")
    ax.set_xlim(0.0, 105.0)
    spec = ax.get_subplotspec()
    if spec is None or spec.is_last_row():  # stacked charts share one x label, at the bottom
        ax.set_xlabel("share of the worst case [%]")
    ax.grid(axis="x", linewidth=0.3, alpha=0.6)
    legend_outside(ax)
    if title is not None:
        ax.set_title(title, fontsize="medium")
    return order


# ---- Tolerance bars


@dataclass
class ToleranceBars:
    """Artists of :func:`plot_tolerance_bars`."""

    ax: Axes
    before: BarContainer | None
    after: BarContainer
    zero_line: LineCollection | Line2D


def _intervals(values: ArrayLike | None, count: int, what: str) -> Array | None:
    if values is None:
        return None
    arr = np.asarray(values, dtype=float)
    if arr.shape != (count, 2):
        raise ValueError(f"{what} must have shape ({count}, 2) of (lower, upper), got {arr.shape}")
    return arr


def plot_tolerance_bars(
    ax: Axes,
    before: ArrayLike | None,
    after: ArrayLike,
    names: Sequence[str],
    *,
    unit: str = "mm",
    labels: tuple[str, str] = ("before", "after"),
    title: str | None = None,
) -> ToleranceBars:
    """Tolerance intervals of each parameter before and after, as floating bars.

    Each bar spans a tolerance from its lower to its upper deviation, so an
    asymmetric interval shows as such; the two sets sit side by side per
    parameter (in the manner of the parallel paper's Fig. 8).

    Parameters
    ----------
    before : array-like, shape (P, 2), or None
        (lower, upper) deviations before, in ``unit``; None draws only ``after``.
    after : array-like, shape (P, 2)
        (lower, upper) deviations after, in ``unit``.
    names : sequence of str, length P
        Parameter ids along the x axis.
    unit : str
        Unit for the axis label (the caller scales the values).
    """
    count = len(names)
    after_arr = _intervals(after, count, "after")
    before_arr = _intervals(before, count, "before")
    assert after_arr is not None
    x = np.arange(count, dtype=float)
    width = 0.38 if before_arr is not None else 0.6
    before_bars = None
    if before_arr is not None:
        before_bars = ax.bar(x - width / 2, before_arr[:, 1] - before_arr[:, 0], width,
                             bottom=before_arr[:, 0], color=BEFORE_COLOUR, label=labels[0])
    after_bars = ax.bar(x + (width / 2 if before_arr is not None else 0.0),
                        after_arr[:, 1] - after_arr[:, 0], width, bottom=after_arr[:, 0],
                        color=AFTER_COLOUR, label=labels[1])
    zero = ax.axhline(0.0, color=ZERO_COLOUR, linewidth=0.8)  # mid-grey: seen on white and dark axes
    ax.set_xticks(x, list(names))
    ax.set_ylabel(f"deviation [{unit}]")
    ax.set_xlim(-0.6, count - 0.4)
    legend_outside(ax)
    thin_tick_labels(ax, "x")
    ax.grid(axis="y", linewidth=0.3, alpha=0.6)
    if title is not None:
        ax.set_title(title, fontsize="medium")
    _autoscale_bars(ax, before_arr, after_arr)
    return ToleranceBars(ax, before_bars, after_bars, zero)


def update_tolerance_bars(artists: ToleranceBars, before: ArrayLike | None, after: ArrayLike) -> None:
    """New intervals for the same parameters (no redraw)."""
    count = len(artists.after.patches)
    after_arr = _intervals(after, count, "after")
    before_arr = _intervals(before, count, "before")
    assert after_arr is not None
    for rect, (lo, hi) in zip(artists.after.patches, after_arr, strict=True):
        rect.set_y(lo)
        rect.set_height(hi - lo)
    if artists.before is not None and before_arr is not None:
        for rect, (lo, hi) in zip(artists.before.patches, before_arr, strict=True):
            rect.set_y(lo)
            rect.set_height(hi - lo)
    _autoscale_bars(artists.ax, before_arr, after_arr)


def _autoscale_bars(ax: Axes, before: Array | None, after: Array) -> None:
    stacked = after if before is None else np.vstack([before, after])
    low = min(float(stacked[:, 0].min(initial=0.0)), 0.0)
    high = max(float(stacked[:, 1].max(initial=0.0)), 0.0)
    pad = 0.08 * (high - low) if high > low else 1.0
    ax.set_ylim(low - pad, high + pad)


# ---- Grouped bars (per pose / per step / per item)


@dataclass
class GroupedBars:
    """Artists of :func:`plot_grouped_bars`."""

    ax: Axes
    labels: tuple[str, ...]
    series: dict[str, BarContainer]
    limits: dict[str, Line2D]


SERIES_COLOURS = ("#08519c", "#fd8d3c", "#31a354", "#756bb1")
LIMIT_COLOURS = ("#d62728", "#7f7f7f", "#9467bd")


def plot_grouped_bars(
    ax: Axes,
    labels: Sequence[str],
    series: Mapping[str, ArrayLike],
    *,
    limits: dict[str, float] | None = None,
    ylabel: str = "",
    xlabel: str = "",
    title: str | None = None,
) -> GroupedBars:
    """Bars of one or more series side by side per label, with dashed horizontal limits.

    For example the largest distance per survey pose against r, per auto-fix
    step, the designed widths t_i of a delta robot (parallel paper Fig. 8), or
    f per pose of both σ models against f_max.

    Parameters
    ----------
    labels : sequence of str, length L
        Categories along the x axis.
    series : dict of str to array-like, each shape (L,)
        Legend name → one value per label.
    limits : dict of str to float, optional
        Legend name → value of a horizontal dashed line (``"r = 1 mm"`` → 1.0).
    """
    count = len(labels)
    arrays = {name: np.asarray(values, dtype=float).reshape(-1) for name, values in series.items()}
    for name, values in arrays.items():
        if values.size != count:
            raise ValueError(f"series {name!r} has {values.size} values for {count} labels")
    x = np.arange(count, dtype=float)
    width = 0.8 / max(len(arrays), 1)
    bars = {}
    for k, (name, values) in enumerate(arrays.items()):
        offset = (k - (len(arrays) - 1) / 2) * width
        bars[name] = ax.bar(x + offset, values, width * 0.95, label=name,
                            color=SERIES_COLOURS[k % len(SERIES_COLOURS)])
    lines = {}
    for k, (name, value) in enumerate((limits or {}).items()):
        lines[name] = ax.axhline(value, color=LIMIT_COLOURS[k % len(LIMIT_COLOURS)], linestyle="--",
                                 linewidth=1.2, label=name)
    ax.set_xticks(x, list(labels))
    ax.set_xlim(-0.6, count - 0.4)
    ax.set_ylabel(wrap_axis_label(ylabel))
    if xlabel:
        ax.set_xlabel(xlabel)
    ax.grid(axis="y", linewidth=0.3, alpha=0.6)
    if len(arrays) > 1 or lines:
        legend_outside(ax)
    thin_tick_labels(ax, "x")
    if title is not None:
        ax.set_title(title, fontsize="medium")
    top = max([float(v.max(initial=0.0)) for v in arrays.values()] + list((limits or {}).values()) + [0.0])
    ax.set_ylim(0.0, top * 1.15 if top > 0 else 1.0)
    return GroupedBars(ax, tuple(labels), bars, lines)


def mark_comparison(artists: GroupedBars, values: ArrayLike, label: str) -> Line2D:
    """A comparison series set apart from the bars: hollow markers over each label, not a bar.

    For a value that does not decide the verdict (the delta's Eq. 19 estimate beside the
    governing model): it is seen, and read as a comparison, not as the answer.
    """
    ax = artists.ax
    data = np.asarray(values, dtype=float).reshape(-1)
    if data.size != len(artists.labels):
        raise ValueError(f"{data.size} comparison values for {len(artists.labels)} labels")
    (line,) = ax.plot(np.arange(data.size, dtype=float), data, linestyle="none", marker="D",
                      markersize=5, markerfacecolor="none", markeredgecolor=ZERO_COLOUR, label=label)
    low, high = ax.get_ylim()
    ax.set_ylim(low, max(high, float(data.max(initial=0.0)) * 1.15))
    legend_outside(ax)
    return line
