"""The workspace accuracy map: the error over two joints as a heat map with the r contour (Qt-free).

Built by the workspace panel and the report from an ``AccuracyMap`` of
:mod:`robotol.core.workspace.accuracy_map` (or its ``to_dict()``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypedDict

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colorbar import Colorbar
from matplotlib.contour import ContourSet
from matplotlib.image import AxesImage
from matplotlib.lines import Line2D
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

# ---- Accuracy map (workspace heat map)

MAP_COLOURMAP = "viridis"
RADIUS_LINE_COLOUR = "#ff4040"


@dataclass
class AccuracyMapArtists:
    """Artists of :func:`plot_accuracy_map` (updated by :func:`update_accuracy_map`).

    ``radius_contour`` is None when no cell reaches r (a contour at r would
    have no line); the contour is the one artist rebuilt on update, since
    matplotlib cannot move a ``ContourSet`` in place.
    """

    ax: Axes
    image: AxesImage
    colorbar: Colorbar | None
    radius_contour: ContourSet | None
    radius_key: Line2D
    radius_tick: Line2D | None
    worst: Line2D
    angle_unit: str


class _MapData(TypedDict):
    """What :func:`update_accuracy_map` draws: the grid (mm) over two joints' values, r (mm)."""

    x: Array
    y: Array
    grid: Array
    radius: float
    joint_x: int
    joint_y: int
    units: tuple[str, ...]


def _map_data(amap: object) -> _MapData:
    """The fields a heat map needs from a ``workspace.search.AccuracyMap`` or its ``to_dict()``."""
    if isinstance(amap, Mapping):
        get = amap.__getitem__
    else:
        def get(key: str) -> Any:
            return getattr(amap, key)
    x = np.asarray(get("x_values"), dtype=float).reshape(-1)
    y = np.asarray(get("y_values"), dtype=float).reshape(-1)
    grid = np.asarray(get("error_grid"), dtype=float)
    if grid.shape != (y.size, x.size):
        raise ValueError(f"error_grid has shape {grid.shape}, expected (ny, nx) = ({y.size}, {x.size})")
    if x.size < 2 or y.size < 2:
        raise ValueError(f"an accuracy map needs at least 2 values per axis, got {x.size} × {y.size}")
    for name, values in (("x_values", x), ("y_values", y)):
        step = np.diff(values)
        if not (np.all(step > 0) and np.allclose(step, step[0], rtol=1e-6, atol=0.0)):
            raise ValueError(f"{name} must be evenly spaced and increasing (a grid of accuracy_map)")
    units = tuple(get("units")) if _has(amap, "units") else ("rad", "rad")
    return {"x": x, "y": y, "grid": grid, "radius": float(get("radius")),
            "joint_x": int(get("joint_x")), "joint_y": int(get("joint_y")), "units": units}


def _has(amap: object, key: str) -> bool:
    return key in amap if isinstance(amap, Mapping) else hasattr(amap, key)


def _axis_scale(unit: str, angle_unit: str) -> tuple[float, str]:
    """Factor from core units (rad / mm) to the shown unit, and the shown unit's name."""
    if unit == "rad" and angle_unit == "deg":
        return 180.0 / np.pi, "deg"
    return 1.0, unit


def _pixel_extent(values: Array) -> tuple[float, float]:
    half = 0.5 * (values[1] - values[0])
    return float(values[0] - half), float(values[-1] + half)


def plot_accuracy_map(
    ax: Axes,
    amap: object,
    *,
    worst: ArrayLike | None = None,
    worst_label: str | None = None,
    angle_unit: str = "deg",
    colorbar: bool = True,
    title: str | None = None,
) -> AccuracyMapArtists:
    """Heat map of the linear worst-case error over two joints, r as a contour, the worst pose marked.

    Parameters
    ----------
    ax : Axes
        A 2-D axes.
    amap : AccuracyMap or mapping
        ``robotol.core.workspace.search.accuracy_map``'s result or its ``to_dict()``:
        ``x_values`` (nx,), ``y_values`` (ny,) evenly spaced joint values
        (rad / mm), ``error_grid`` (ny, nx) in mm with row i at ``y_values[i]``,
        ``radius`` r in mm, ``joint_x``, ``joint_y`` (from 1), ``units``.
    worst : array-like, shape (2,), optional
        (x, y) joint values (rad / mm) of the worst pose found, drawn as a cross.
    worst_label : str, optional
        Its legend text (default "worst pose found").
    angle_unit : {"deg", "rad"}
        Unit of the revolute axes.
    colorbar : bool
        Add a colour bar (in the axes' figure) with r marked on it.

    Returns
    -------
    AccuracyMapArtists
    """
    if angle_unit not in ("deg", "rad"):
        raise ValueError(f"angle_unit must be 'deg' or 'rad', got {angle_unit!r}")
    image = ax.imshow(np.zeros((2, 2)), origin="lower", aspect="auto", interpolation="nearest",
                      cmap=MAP_COLOURMAP)
    key = ax.plot([], [], color=RADIUS_LINE_COLOUR, linewidth=1.6, label="r")[0]
    worst_artist = ax.plot([], [], linestyle="none", marker="X", markersize=11, markerfacecolor="black",
                           markeredgecolor="white", markeredgewidth=1.2, label="worst pose found")[0]
    bar = ax.figure.colorbar(image, ax=ax) if colorbar else None
    if bar is not None:
        bar.set_label("linear worst-case error [mm]")
    artists = AccuracyMapArtists(ax, image, bar, None, key, None, worst_artist, angle_unit)
    update_accuracy_map(artists, amap, worst=worst, worst_label=worst_label, title=title)
    return artists


def update_accuracy_map(artists: AccuracyMapArtists, amap: object, *, worst: ArrayLike | None = None,
                        worst_label: str | None = None, title: str | None = None) -> None:
    """Show another accuracy map on the artists of :func:`plot_accuracy_map` (no redraw)."""
    data = _map_data(amap)
    ax = artists.ax
    scale_x, unit_x = _axis_scale(data["units"][0], artists.angle_unit)
    scale_y, unit_y = _axis_scale(data["units"][1], artists.angle_unit)
    x, y, grid, radius = data["x"] * scale_x, data["y"] * scale_y, data["grid"], data["radius"]
    low, high = float(grid.min()), float(grid.max())
    if high <= low:
        high = low + max(abs(low), 1.0) * 1e-9
    artists.image.set_data(grid)
    artists.image.set_extent((*_pixel_extent(x), *_pixel_extent(y)))
    artists.image.set_clim(low, high)
    ax.set_xlim(*_pixel_extent(x))
    ax.set_ylim(*_pixel_extent(y))
    ax.set_xlabel(f"q{data['joint_x']} [{unit_x}]")
    ax.set_ylabel(f"q{data['joint_y']} [{unit_y}]")

    if artists.radius_contour is not None:
        artists.radius_contour.remove()
        artists.radius_contour = None
    crossed = low < radius < high
    if crossed:  # a contour level outside the data would draw nothing (and warn)
        artists.radius_contour = ax.contour(x, y, grid, levels=[radius], colors=RADIUS_LINE_COLOUR,
                                            linewidths=1.6)
    above = int(np.count_nonzero(grid > radius))
    artists.radius_key.set_label(f"r = {radius:g} mm: {above:,} of {grid.size:,} cells above"
                                 if above else f"r = {radius:g} mm: no cell above")

    if artists.colorbar is not None:
        if artists.radius_tick is not None:
            artists.radius_tick.remove()
            artists.radius_tick = None
        if low <= radius <= high:
            artists.radius_tick = artists.colorbar.ax.axhline(radius, color=RADIUS_LINE_COLOUR,
                                                              linewidth=2.0)

    if worst is None:
        artists.worst.set_data([], [])
    else:
        wx, wy = np.asarray(worst, dtype=float).reshape(2)
        artists.worst.set_data([wx * scale_x], [wy * scale_y])
    handles = [artists.radius_key] + ([artists.worst] if worst is not None else [])
    if worst_label is not None:
        artists.worst.set_label(worst_label)
    # Below the axes: inside, the legend would hide part of the map.
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncols=1,
              fontsize="small", frameon=False)
    if title is not None:
        ax.set_title(title, fontsize="medium")
