"""The yield chart (issue 28): the predicted yield at each pose with its 95 % interval (Qt-free).

Plotted as the fraction *outside* on a log axis (a yield of 0.9973 and one of 0.99994 differ by
a factor 45 there, and not at all on a linear yield axis), one bar per pose with the interval as an
error bar, and the target's fraction outside as a horizontal line. Takes ``ax``, so it renders on
Agg in tests as in the window.
"""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib.axes import Axes


def draw_yield_per_pose(ax: Axes, outside: Sequence[float], intervals: Sequence[tuple[float, float]],
                        target: float | None = None, *, title: str = "") -> None:
    """Bars of the fraction outside per pose (from 1), with intervals and the target's line."""
    poses = list(range(1, len(outside) + 1))
    floor = 1e-9
    heights = [max(v, floor) for v in outside]
    lower = [max(h - max(lo, floor), 0.0) for h, (lo, _) in zip(heights, intervals, strict=True)]
    upper = [max(hi - h, 0.0) for h, (_, hi) in zip(heights, intervals, strict=True)]
    ax.bar(poses, heights, color="#4c78a8", label="fraction outside r")
    ax.errorbar(poses, heights, yerr=[lower, upper], fmt="none", ecolor="black", capsize=3,
                label="95 % interval")
    if target is not None:
        ax.axhline(1.0 - target, color="#e45756", linestyle="--", label=f"target {target:.6g}")
    ax.set_yscale("log")
    ax.set_xlabel("pose")
    ax.set_ylabel("fraction of robots outside r")
    ax.set_xticks(poses)
    if title:
        ax.set_title(title)
    ax.legend(loc="best", fontsize="small")
