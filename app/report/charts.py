"""The report's plots: :class:`~robotol.app.report.blocks.Plot` blocks drawn by the GUI's builders.

Every chart is one of the Qt-free builders of :mod:`robotol.app.figures.draw` that
the panels use, on whatever figure the renderer hands over (an Agg ``Figure``
saved as PNG for HTML, a subfigure of the A4 page for PDF). The numbers come
from core: the worst pose's distances from :func:`robotol.core.serial.check.scan_pose`,
the scattered points from :func:`robotol.core.serial.check.combination_points`, and the
first-order contributions ``‖J_k‖·h_k`` from
:func:`robotol.core.serial.contributions.error_contributions` (the results panel's).
Units: mm; angular tolerances in the project's angle unit, delta tolerances in µm.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from robotol.app.figures.draw import (
    plot_contributions,
    plot_distance_histogram,
    plot_grouped_bars,
    plot_sphere_scatter,
    plot_tolerance_bars,
    scatter_sample,
)
from robotol.app.report.blocks import Block, Heading, Plot
from robotol.core import units
from robotol.core.model import RobotStudy, Tolerance, is_angular
from robotol.core.serial.check import CheckResult, combination_points, scan_pose
from robotol.core.serial.contributions import error_contributions

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import FigureBase

    from robotol.core.delta import DeltaRobot
    from robotol.core.delta.design import DeltaCheck

__all__ = ["delta_plots", "serial_plots", "short_item"]


def serial_plots(study: RobotStudy, check: CheckResult, levels: int, scatter_points: int,
                 before: Mapping[str, Tolerance] | None, angle_unit: str = "rad") -> list[Block]:
    """The check at the worst pose (scatter, histogram), the tolerance intervals and contributions.

    ``before``: the tolerances the design started from (drawn beside the final ones), or None.
    Angular tolerances are drawn in ``angle_unit`` (the project's), with the unit on the axis.
    """
    robot = study.robot
    k = check.worst_pose
    q = study.poses[k]
    pose = scan_pose(robot, q, study.radius, levels=levels, keep_distances=True,
                     max_combinations=max(check.poses[k].combinations, 1))
    distances = np.asarray(pose.distances)
    index = scatter_sample(distances, study.radius, limit=max(1, scatter_points))
    points = combination_points(robot, q, index, levels=levels)
    outside = distances[index] > study.radius
    radius = study.radius
    tolerances = robot.tolerances()
    pids = list(tolerances)
    contributions = error_contributions(robot, q)
    title_pose = f"pose {k + 1} (the worst)"

    def draw_check(fig: FigureBase) -> None:
        grid = fig.add_gridspec(1, 3, width_ratios=(1.0, 0.1, 1.0))  # a gap for the ΔZ label
        ax3 = fig.add_subplot(grid[0], projection="3d")
        plot_sphere_scatter(ax3, pose.nominal, points, radius, outside, worst=pose.worst_point,
                            title=f"{len(index):,} of {pose.combinations:,} points")
        ax = fig.add_subplot(grid[2])
        plot_distance_histogram(ax, distances, radius, bins=40,
                                title=f"all {pose.combinations:,} distances")

    def draw_tolerances(fig: FigureBase) -> None:
        groups = [[p for p in pids if not is_angular(robot, p)], [p for p in pids if is_angular(robot, p)]]
        groups = [g for g in groups if g]
        for n, group in enumerate(groups, start=1):
            ax = fig.add_subplot(1, len(groups), n)
            angular = is_angular(robot, group[0])
            scale = units.to_shown(1.0, True, angle_unit) if angular else 1.0
            after = np.array([[tolerances[p].lower, tolerances[p].upper] for p in group]) * scale
            prior = None
            if before is not None:
                prior = np.array([[before[p].lower, before[p].upper] if p in before else [0.0, 0.0]
                                  for p in group]) * scale
            plot_tolerance_bars(ax, prior, after, group, unit=units.unit_symbol(angular, angle_unit),
                                labels=("before", "final"),
                                title="angles" if angular else "lengths")

    def draw_contributions(fig: FigureBase) -> None:
        ax = fig.add_subplot(1, 1, 1)
        plot_contributions(ax, contributions.parameters, contributions.values,
                           title=f"first-order contributions, {title_pose}")

    return [
        Heading("Plots", 2),
        Plot(draw_check, caption=f"Left: perturbed tool points around the nominal one at {title_pose}, "
             f"r = {radius:g} mm sphere (serial paper Figs. 9, 12, 13). Right: distances of every "
             "combination, r dashed.", height=3.3),
        Plot(draw_tolerances, caption="Final tolerance intervals (lower to upper deviation)"
             + ("; before = the project's tolerances." if before is not None else "."), height=2.6),
        Plot(draw_contributions, caption="Each parameter's first-order share ‖∂p/∂x_k‖·h_k of the "
             "tool point error at the worst pose (h_k the half-width).",
             height=0.6 + 0.2 * len(pids)),
    ]


def short_item(item: str) -> str:
    """A delta tolerance item's name short enough for an axis tick."""
    return item.replace("_length", "").replace("radial_", "r.").replace("thrust_", "t.")


def _draw_f_per_pose(ax: Axes, check: DeltaCheck, *, title: str) -> None:
    f_max = check.f_max
    loop = [p.f_closed_loop for p in check.poses]
    eq19 = [p.f_centroid for p in check.poses]
    if check.governing_model == "closed_loop":
        series = {"closed loop (governs)": loop, "Eq. 19 estimate (not used for the verdict)": eq19}
    else:
        series = {"Eq. 19 (governs)": eq19, "closed loop (not used for the verdict)": loop}
    plot_grouped_bars(
        ax, [str(k) for k in range(1, len(check.poses) + 1)], series,
        limits={f"f_max = {f_max:g} mm": f_max}, ylabel="f = |σ| [mm]", xlabel="survey pose",
        title=title)
    # headroom for the legend's three rows above the tallest bar (the layout test measures it)
    ax.set_ylim(0.0, ax.get_ylim()[1] * 1.8)
    ax.legend(loc="upper left", fontsize="small")


def delta_plots(original: DeltaRobot, final: DeltaRobot, check: DeltaCheck,
                shares: Mapping[str, float] | None, items: tuple[str, ...]) -> list[Block]:
    """Tolerance zones of the items (before/after a design) and f per pose or each item's share of f².

    ``shares``: each item's fraction of f² at the most loaded pose from a design, or None
    (no design: the second panel shows f per pose instead).
    """
    designed = shares is not None
    widths_before = original.widths
    widths_after = final.widths

    def draw_delta(fig: FigureBase) -> None:
        ax = fig.add_subplot(1, 2, 1)
        after = np.column_stack([-widths_after / 2, widths_after / 2]) * 1e3
        prior = np.column_stack([-widths_before / 2, widths_before / 2]) * 1e3 if designed else None
        plot_tolerance_bars(ax, prior, after, [short_item(i) for i in items], unit="µm",
                            labels=("before", "final"), title="tolerances ±t/2")
        ax.tick_params(axis="x", labelrotation=90, labelsize="small")  # seven names never run together
        bx = fig.add_subplot(1, 2, 2)
        if shares is not None:
            plot_contributions(bx, list(items), [100 * shares[i] for i in items], unit="%",
                               title="share of f² at the most loaded pose")
            bx.set_xlabel("share of f² [%]")
        else:
            _draw_f_per_pose(bx, check, title="f per pose")

    def draw_f(fig: FigureBase) -> None:
        _draw_f_per_pose(fig.add_subplot(1, 1, 1), check, title="f per survey pose (Eq. 21)")

    blocks: list[Block] = [
        Heading("Plots", 2),
        Plot(draw_delta, caption="Left: tolerance zones of the seven items (µm)"
             + ("; right: each item's share of f² (Fig. 8)." if designed else
                "; right: f per survey pose."), height=3.2),
    ]
    if designed:
        governs = "closed-loop" if check.governing_model == "closed_loop" else "Eq. 19"
        blocks.append(Plot(draw_f, caption=f"f of both σ models at each survey pose, f_max dashed; "
                           f"the {governs} σ decides the verdict, the other is shown for comparison "
                           "only.", height=2.4))
    return blocks
