"""The Monte Carlo tab: a sampled estimate shown like the other results (issue 27 item 4).

The panel is generic over what computed the estimate: it shows a
:class:`SampledResultView` — a headline, the samples outside with a readable 95 %
bound ("0 of 1,000,000 outside; 95 % upper bound 3.0e-4 %"), a histogram already
binned, and a per-pose table. :func:`view_of_monte_carlo` makes one of a
:class:`~robotol.core.serial.monte_carlo_study.MonteCarloStudy`; another sampled
analysis (a yield estimate) needs only its own ``view_of_…`` function.

Like the other result panels it is marked out of date when the project no longer
matches the estimate's inputs (:meth:`MonteCarloPanel.set_stale`, with Re-run), and
the window saves the estimate with the project (kind ``"monte-carlo"`` of
:mod:`robotol.core.io.stored_results`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QLabel, QSplitter, QVBoxLayout, QWidget

from robotol.app.figures.draw import plot_binned_histogram
from robotol.app.gui.canvas import MplCanvas
from robotol.app.gui.panels import FAIL_STYLE, fill_table, make_table
from robotol.app.gui.panels.stale_banner import add_banner
from robotol.core import units

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from robotol.core.serial.monte_carlo_study import MonteCarloStudy

EMPTY_TEXT = "No Monte Carlo check yet (Run → Monte Carlo check…)."
#: Neutral style of an estimate with no sample outside: an estimate is not a proof, so not green.
ESTIMATE_STYLE = ("color: #1f2d3d; background-color: #e8eef7; border: 1px solid #5b7db1; "
                  "border-radius: 3px; padding: 3px 6px; font-weight: bold;")


@dataclass(frozen=True)
class SampledResultView:
    """What the panel shows of a sampled estimate, whatever computed it.

    Fractions are shares (0..1); ``edges`` (mm) and ``counts`` are the histogram,
    ``limit`` the r it marks (mm); ``rows`` the per-pose table under ``headers``
    (cells as :func:`~robotol.app.gui.panels.fill_table` takes them).
    """

    headline: str
    samples: int
    outside: int
    interval: tuple[float, float]
    upper_bound: float
    limit: float
    edges: tuple[float, ...]
    counts: tuple[int, ...]
    histogram_title: str
    headers: tuple[str, ...]
    rows: tuple[tuple[object, ...], ...]
    note: str = ""

    @property
    def outside_text(self) -> str:
        """The samples outside with a readable 95 % bound (see :func:`outside_text`)."""
        return outside_text(self.outside, self.samples, self.interval, self.upper_bound)


def percent_text(share: float) -> str:
    """A share (0..1) as a readable percentage: ``0.038 %``, ``3.0e-4 %``, ``12 %``, ``0 %``."""
    value = 100.0 * share
    if value == 0:
        return "0 %"
    if value >= 0.01:
        return f"{value:.2g} %" if value < 10 else f"{value:.3g} %"
    mantissa, exponent = f"{value:.1e}".split("e")
    return f"{mantissa}e{int(exponent)} %"


def outside_text(outside: int, samples: int, interval: tuple[float, float], upper_bound: float) -> str:
    """The samples outside with a readable 95 % bound, never a lower end like 4.24e-20 %.

    ``0 of 1,000,000 outside; 95 % upper bound 3.0e-4 %``, or
    ``12 of 1,000 outside (1.2 %; 95 % interval 0.69 – 2.1 %)``.
    """
    if outside == 0:
        return f"0 of {samples:,} outside; 95 % upper bound {percent_text(upper_bound)}"
    low, high = interval
    return (f"{outside:,} of {samples:,} outside ({percent_text(outside / samples)}; "
            f"95 % interval {percent_text(low)} – {percent_text(high)})")


def view_of_monte_carlo(result: MonteCarloStudy, angle_unit: str = "deg") -> SampledResultView:
    """The panel's view of a Monte Carlo check of a study (angles in ``angle_unit``)."""
    limit = result.angle_limit

    def angle(value: float | None) -> str:
        return units.value_text(value or 0.0, True, angle_unit, 4)

    requirement = f"r = {result.radius:g} mm" + ("" if limit is None else f", angle ≤ {angle(limit)}")
    headline = (f"Monte Carlo check of robot {result.robot}: {result.settings.distribution}, "
                f"{result.settings.samples:,} samples per pose × {len(result.poses)} poses, {requirement}")
    headers = ["pose", "samples", "outside", "outside [%]", "max distance [mm]", "mean distance [mm]"]
    if limit is not None:
        headers += [f"max angle [{units.angle_symbol(angle_unit)}]", "beyond the angle"]
    rows = []
    for k, pose in enumerate(result.poses, start=1):
        row: list[object] = [(str(k), k), (f"{pose.samples:,}", pose.samples),
                          (f"{pose.outside:,}", pose.outside),
                          (percent_text(pose.outside_fraction), pose.outside_fraction),
                          (f"{pose.max_distance:.6f}", pose.max_distance),
                          (f"{pose.mean_distance:.6f}", pose.mean_distance)]
        if limit is not None:
            row += [(angle(pose.max_angle), pose.max_angle or 0.0),
                    (f"{pose.outside_angle or 0:,}", pose.outside_angle or 0)]
        rows.append(tuple(row))
    histogram = result.histogram
    edges = histogram.edges if histogram is not None else (0.0, result.radius, 2 * result.radius)
    counts = histogram.counts if histogram is not None else (0, 0)
    per_pose = histogram.per_pose if histogram is not None else 0
    note = ("An estimate, not a proof: no sample outside does not show that no combination is. "
            "The exact check (Run → Check, 2 levels for the corners) proves a pass.")
    if limit is not None:
        note = (f"Largest sampled angle {angle(result.max_angle)} ({result.outside_angle or 0:,} samples "
                f"beyond {angle(limit)}); a sample outside r or beyond the angle counts as outside. " + note)
    return SampledResultView(
        headline=headline, samples=result.samples, outside=result.outside,
        interval=result.outside_interval, upper_bound=result.outside_upper_bound, limit=result.radius,
        edges=tuple(edges), counts=tuple(counts),
        histogram_title=f"Sampled distances ({per_pose:,} per pose, pooled)" if per_pose else
        "Sampled distances (not stored)",
        headers=tuple(headers), rows=tuple(rows), note=note)


class MonteCarloPanel(QWidget):
    """A sampled estimate: its headline and bound, the histogram of distances, the per-pose table."""

    sig_rerun_requested = Signal()
    """The estimate is out of date and the user asks for it again."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.summary = QLabel(EMPTY_TEXT)
        self.summary.setObjectName("monte_carlo_summary")
        self.summary.setWordWrap(True)
        self.note = QLabel("")
        self.note.setWordWrap(True)
        self.table = make_table()
        self.histogram_canvas = MplCanvas(figsize=(6.0, 4.0))
        self.view: SampledResultView | None = None
        main = QSplitter(Qt.Orientation.Horizontal)
        main.addWidget(self.table)
        main.addWidget(self.histogram_canvas)
        main.setSizes([520, 500])
        layout = QVBoxLayout(self)
        layout.addWidget(self.summary)
        layout.addWidget(self.note)
        layout.addWidget(main, 1)
        self.banner = add_banner(layout, "Re-run")
        self.banner.dims(main, self.summary, self.note)
        self.banner.sig_rerun_requested.connect(self.sig_rerun_requested)

    # ---- Public API

    def set_result(self, view: SampledResultView) -> None:
        """Show ``view`` (current: the banner's out-of-date mark goes)."""
        self.view = view
        self.banner.set_has_result(True)
        self.summary.setText(f"{view.outside_text} — {view.headline}")
        self.summary.setToolTip(self.summary.text())
        self.summary.setStyleSheet(ESTIMATE_STYLE if view.outside == 0 else FAIL_STYLE)
        self.note.setText(view.note)
        fill_table(self.table, list(view.headers), [list(row) for row in view.rows])
        edges, counts, limit, title = view.edges, view.counts, view.limit, view.histogram_title

        def build(figure: Figure) -> None:  # in the render thread
            figure.clear()
            plot_binned_histogram(figure.add_subplot(), edges, counts, limit, title=title)

        self.histogram_canvas.update_figure(build)

    def set_stale(self, stale: bool) -> None:
        """Mark the estimate out of date (the project no longer matches its inputs)."""
        self.banner.set_stale(stale)

    def clear(self) -> None:
        """Show nothing."""
        self.view = None
        self.banner.set_has_result(False)
        self.summary.setText(EMPTY_TEXT)
        self.summary.setToolTip("")
        self.summary.setStyleSheet("")
        self.note.setText("")
        fill_table(self.table, [], [])
        self.histogram_canvas.update_figure(lambda figure: figure.clear())

