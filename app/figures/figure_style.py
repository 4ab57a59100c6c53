"""How RoboTol's figures look: one legend below the figure, thinned tick labels, palette colours.

Qt-free helpers of :mod:`robotol.app.figures.draw` (constrained layout makes the
room for what they place outside the axes); :func:`theme_figure` is what
:class:`robotol.app.gui.canvas.MplCanvas` applies for a dark palette.
"""

from __future__ import annotations

from typing import Any, Literal

from matplotlib.axes import Axes
from matplotlib.figure import Figure


def theme_figure(figure: Figure, *, background: str | None = None, base: str | None = None,
                 text: str | None = None) -> None:
    """Colour ``figure`` for a dark (all three colours given) or the default light palette.

    ``background`` is the figure's colour, ``base`` the axes', ``text`` the labels', ticks' and
    spines' (``"#rrggbb"``); None restores matplotlib's white and black.
    """
    dark = base is not None
    background, base, text = background or "white", base or "white", text or "black"
    # matplotlib's own light panes
    pane: str | tuple[float, float, float, float] = base if dark else (0.95, 0.95, 0.95, 0.5)
    figure.set_facecolor(background)
    for ax in figure.axes:
        ax.set_facecolor(base)
        for spine in ax.spines.values():
            spine.set_edgecolor(text)
        ax.tick_params(colors=text, which="both")
        for label in (ax.title, ax.xaxis.label, ax.yaxis.label):
            label.set_color(text)
        zaxis = getattr(ax, "zaxis", None)
        if zaxis is not None:  # a 3-D axes: its panes and z label
            zaxis.label.set_color(text)
            for axis in (ax.xaxis, ax.yaxis, zaxis):
                axis.set_pane_color(pane)  # type: ignore[union-attr]  # Axis3D, untyped
        legend = ax.get_legend()
        if legend is not None:
            legend.get_frame().set_facecolor(base)
            for entry in legend.get_texts():
                entry.set_color(text)
    for legend in figure.legends:
        for entry in legend.get_texts():
            entry.set_color(text)


#: Tick labels beyond which the labels' font shrinks (twelve parameters fit a small plot).
DENSE_TICKS = 8


def legend_outside(ax: Axes) -> None:
    """The legend in rows below the figure, outside the data and clear of every title.

    One legend per figure: the entries of every axes that asked for one, each
    label once (the lengths and angles of one chart share theirs). Constrained
    layout makes the room.
    """
    figure = ax.get_figure()
    handles, labels = ax.get_legend_handles_labels()
    if figure is None or not handles:
        return
    entries: dict[str, Any] = {}
    for legend in list(figure.legends):
        for handle, text in zip(legend.legend_handles, legend.get_texts(), strict=False):
            entries.setdefault(text.get_text(), handle)
        legend.remove()
    for handle, label in zip(handles, labels, strict=True):
        entries.setdefault(label, handle)
    figure.legend(list(entries.values()), list(entries), loc="outside lower center",
                  ncols=legend_columns(list(entries)), fontsize="small", frameon=False,
                  columnspacing=1.0, handlelength=1.5, handletextpad=0.5)


#: Characters a legend row may hold: its entries fit a plot 330 px wide (a 1024 px window).
LEGEND_ROW_CHARACTERS = 42
#: What a legend entry costs besides its text (handle, padding, spacing), in characters.
LEGEND_ENTRY_CHARACTERS = 6


def legend_columns(labels: list[str]) -> int:
    """Columns of a legend below a narrow figure: the most (≤ 4) whose widest entries fit one row."""
    widths = sorted((len(label) + LEGEND_ENTRY_CHARACTERS for label in labels), reverse=True)
    columns = 1
    for n in range(2, min(len(widths), 4) + 1):
        if sum(widths[:n]) <= LEGEND_ROW_CHARACTERS:
            columns = n
    return columns


#: Characters of x tick labels (each plus a gap) a narrow plot holds side by side at x-small size.
X_TICK_CHARACTERS = 40
#: An axis label longer than this puts its unit on a second line (short, wide charts).
AXIS_LABEL_CHARACTERS = 16


def wrap_axis_label(label: str) -> str:
    """``"largest distance\n[mm]"`` for a long label with a unit, so a short chart's y label fits."""
    if len(label) <= AXIS_LABEL_CHARACTERS or " [" not in label:
        return label
    head, _, unit = label.rpartition(" [")
    return f"{head}\n[{unit}"


def thin_tick_labels(ax: Axes, axis: Literal["x", "y"]) -> None:
    """Keep many categorical tick labels apart: a smaller font, and long x labels turned 45°.

    Short x labels (pose numbers, parameter ids) stay upright while they fit a
    narrow plot side by side (:data:`X_TICK_CHARACTERS`).
    """
    ticks = ax.get_xticklabels() if axis == "x" else ax.get_yticklabels()
    if len(ticks) <= DENSE_TICKS:
        return
    ax.tick_params(axis=axis, labelsize="x-small")
    longest = max(len(label.get_text()) for label in ticks)
    if axis == "x" and len(ticks) * (longest + 1) > X_TICK_CHARACTERS:
        for label in ticks:
            label.set_rotation(45)
            label.set_horizontalalignment("right")
            label.set_rotation_mode("anchor")
