"""Workspace verification: the worst pose found over the joint ranges and an accuracy map.

* :meth:`WorkspacePanel.set_workspace` — a ``robotol.core.workspace.search.find_worst_pose``
  result: the worst pose found, its exact largest distance (serial paper
  Eqs. 5–6 at the check's levels) against r with the verdict, how many poses
  the linear screen looked at and how many of them exceed r, and every
  candidate pose the search checked exactly;
* :meth:`WorkspacePanel.set_accuracy_map` — a ``robotol.core.workspace.search.accuracy_map``
  over two joints as a heat map with r as a contour line and the worst pose
  marked.

The panel computes nothing. Choosing other joints or another resolution asks
for a new map through :attr:`WorkspacePanel.sig_map_requested` (debounced);
the main window runs it in its worker and feeds the map back. The number of
poses to screen is a setting the window reads (:attr:`sig_samples_changed`).

Run ``python -m robotol.app.gui.panels.workspace_panel`` for robot A (a 20,000-pose search).
"""

from __future__ import annotations

import math
import sys
from typing import TYPE_CHECKING

from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QComboBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSpinBox,
    QSplitter,
    QVBoxLayout,
    QWidget,
)

from robotol.app.figures.accuracy_map import AccuracyMapArtists, plot_accuracy_map, update_accuracy_map
from robotol.app.gui.canvas import MplCanvas
from robotol.app.gui.panels import FAIL_STYLE, PASS_STYLE, fill_table, make_table, show_standalone
from robotol.app.gui.panels.stale_banner import add_banner
from robotol.core.model import RobotStudy
from robotol.core.workspace.search import DEFAULT_MAP_STEPS, DEFAULT_SAMPLES, default_map_joints

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from robotol.core.workspace.search import AccuracyMap, WorkspaceResult

#: Quiet time after the last change of a map control before a map is requested, ms.
MAP_REQUEST_DELAY_MS = 300
ORIGIN_TEXT = {"screen": "screened", "survey": "survey pose", "refined": "local search"}


def verdict_text(result: WorkspaceResult) -> str:
    """One line: pass / fail of the worst pose found, its distance against r, what was screened."""
    worst = result.worst
    # A search finds real poses; the absence of a worse one is not proven, so no PASS here.
    head = "NO POSE ABOVE r FOUND (searched, not certified)" if result.passed else "FAIL"
    if result.passed:
        where = (f"the worst pose found stays within r = {result.radius:g} mm "
                 f"(margin {result.radius - result.max_distance:.6f} mm)")
    else:
        where = (f"at the worst pose found {worst.outside:,} of {worst.combinations:,} combinations "
                 f"lie outside r = {result.radius:g} mm")
    return (f"{head} — workspace of robot {result.robot}: largest distance {result.max_distance:.6f} mm "
            f"(exact, {result.levels} levels); {where}. {result.screened:,} poses screened, "
            f"{result.exceeding:,} exceed r by the linear bound ({result.bound}).")


class WorkspacePanel(QWidget):
    """The worst pose over the joint ranges, the candidates checked exactly, and the accuracy map."""

    sig_map_requested = Signal(int, int, int)
    """``(joint_x, joint_y, steps)``: the user asks for an accuracy map (joints from 1)."""
    sig_samples_changed = Signal(int)
    """Number of poses the next workspace verification screens."""
    sig_verify_requested = Signal()
    """The Verify button was pressed (the window runs ``find_worst_pose``)."""
    sig_rerun_requested = Signal()
    """The result is out of date and the user asks for it again."""

    def __init__(self, parent: QWidget | None = None) -> None:
        QWidget.__init__(self, parent)
        self._study: RobotStudy | None = None
        self._result: WorkspaceResult | None = None
        self._map: AccuracyMap | None = None
        self._angle_unit = "deg"
        #: Built and updated in the render thread (see MplCanvas.update_figure).
        self._map_artists: AccuracyMapArtists | None = None
        self._replot_map = False

        self.samples = QSpinBox()
        self.samples.setObjectName("workspace_samples")
        self.samples.setRange(100, 10_000_000)
        self.samples.setSingleStep(10_000)
        self.samples.setGroupSeparatorShown(True)
        self.samples.setValue(DEFAULT_SAMPLES)
        self.samples.setToolTip("random poses the linear screen of the worst-pose search draws over "
                                "the joint ranges (the best ones are then checked exactly)")
        self.verify_button = QPushButton("Verify workspace")
        self.verify_button.setToolTip("search the joint ranges for the worst pose (Run → Verify workspace)")

        self.verdict = QLabel("No workspace verification yet: Run → Verify workspace.")
        self.verdict.setWordWrap(True)
        self.summary = make_table()
        self.summary.setObjectName("workspace_summary")
        self.candidates = make_table()
        self.candidates.setObjectName("workspace_candidates")
        self.candidates_title = QLabel("Poses checked exactly")
        self.candidates_title.setWordWrap(True)  # its long text must not widen the window
        row_height = self.fontMetrics().height() + 6
        for table in (self.summary, self.candidates):
            table.verticalHeader().setDefaultSectionSize(row_height)

        self.joint_x = QComboBox()
        self.joint_x.setObjectName("map_joint_x")
        self.joint_y = QComboBox()
        self.joint_y.setObjectName("map_joint_y")
        self.steps = QSpinBox()
        self.steps.setObjectName("map_steps")
        self.steps.setRange(5, 201)
        self.steps.setValue(DEFAULT_MAP_STEPS)
        self.steps.setToolTip("grid points along each joint's range")
        self.map_caption = QLabel("")
        self.map_caption.setWordWrap(True)
        self.map_canvas = MplCanvas(figsize=(6.0, 5.0))
        self._map_ax: Axes | None = None
        self.map_canvas.update_figure(self._empty_map)

        self._request_timer = QTimer(self)
        self._request_timer.setSingleShot(True)
        self._request_timer.setInterval(MAP_REQUEST_DELAY_MS)
        self._request_timer.timeout.connect(self.request_map)

        self._build_layout()
        self.samples.valueChanged.connect(self.sig_samples_changed)
        self.verify_button.clicked.connect(self.sig_verify_requested)
        self.joint_x.currentIndexChanged.connect(lambda index: self._on_joint_changed(self.joint_x, index))
        self.joint_y.currentIndexChanged.connect(lambda index: self._on_joint_changed(self.joint_y, index))
        self.steps.valueChanged.connect(lambda value: self._schedule_request())
        self._set_map_controls_enabled(False)

    # ---- Public API

    def set_workspace(self, study: RobotStudy, result: WorkspaceResult) -> None:
        """Show ``result``, the ``robotol.core.workspace.search.find_worst_pose`` search of ``study``.

        The map controls offer ``study``'s joints; when the robot changed, they
        return to :func:`default_map_joints`.
        """
        if len(result.worst_q) != study.robot.dof:
            raise ValueError(f"the worst pose has {len(result.worst_q)} joint values, robot "
                             f"{study.robot.name!r} has {study.robot.dof} joints")
        same_robot = (self._study is not None and self._study.robot.dof == study.robot.dof
                      and self.joint_x.count() == study.robot.dof)
        self._study, self._result = study, result
        self.banner.set_has_result(True)
        self.verdict.setText(verdict_text(result))
        self.verdict.setStyleSheet(PASS_STYLE if result.passed else FAIL_STYLE)
        if not same_robot:
            self._fill_joint_combos(study)
        self._fill_summary()
        self._fill_candidates()
        self._set_map_controls_enabled(True)

    def set_accuracy_map(self, amap: AccuracyMap) -> None:
        """Draw ``amap`` (an ``AccuracyMap`` of workspace.search), the worst pose marked if inside."""
        self._map = amap
        worst, label = None, None
        if self._result is not None and len(self._result.worst_q) >= max(amap.joint_x, amap.joint_y):
            q = self._result.worst_q
            worst = (q[amap.joint_x - 1], q[amap.joint_y - 1])
            label = f"worst pose found (exact {self._result.max_distance:.6f} mm)"
        where = ("the other joints at the worst pose found" if amap.samples == 0
                 else f"each cell the largest over {amap.samples} settings of the other joints")
        title = (f"q{amap.joint_x} × q{amap.joint_y}: largest {amap.max_error:.4f} mm, "
                 f"r = {amap.radius:g} mm")
        angle_unit, replot = self._angle_unit, self._replot_map
        self._replot_map = False

        def build(figure: Figure) -> None:  # in the render thread, after the builds queued before
            if replot or self._map_artists is None:
                figure.clear()
                self._map_ax = figure.add_subplot()
                self._map_artists = plot_accuracy_map(self._map_ax, amap, worst=worst, worst_label=label,
                                                      angle_unit=angle_unit, title=title)
            else:
                update_accuracy_map(self._map_artists, amap, worst=worst, worst_label=label, title=title)

        self.map_canvas.update_figure(build)
        cells = amap.error_grid.size
        self.map_caption.setText(
            f"Linear worst-case error ({amap.bound}) on a {amap.x_values.size} × {amap.y_values.size} "
            f"grid, {where}; {amap.exceeding_cells:,} of {cells:,} cells above r. The exact check at "
            "the worst pose is the verdict.")

    def set_stale(self, stale: bool) -> None:
        """Mark the result out of date (the project no longer matches its inputs)."""
        self.banner.set_stale(stale)

    def clear(self) -> None:
        """Show nothing (no result)."""
        self.banner.set_has_result(False)
        self._study, self._result, self._map = None, None, None
        self._request_timer.stop()
        self.verdict.setText("No workspace verification yet: Run → Verify workspace.")
        self.verdict.setStyleSheet("")
        for table in (self.summary, self.candidates):
            fill_table(table, [], [])
        self.map_caption.setText("")
        self._replot_map = False
        self.map_canvas.update_figure(self._empty_map)
        self._set_map_controls_enabled(False)

    def set_angle_unit(self, unit: str) -> None:
        """Show revolute joint values in ``"deg"`` or ``"rad"``."""
        if unit not in ("deg", "rad"):
            raise ValueError(f"angle unit must be 'deg' or 'rad', got {unit!r}")
        if unit == self._angle_unit:
            return
        self._angle_unit = unit
        if self._result is not None:
            self._fill_summary()
            self._fill_candidates()
        if self._map is not None:
            self._replot_map = True  # new axes in the new unit
            self.set_accuracy_map(self._map)

    def set_samples(self, samples: int) -> None:
        """Show the number of poses the next verification screens."""
        self.samples.setValue(int(samples))

    def map_joints(self) -> tuple[int, int]:
        """(joint_x, joint_y) chosen in the combo boxes, numbered from 1 (0, 0 before a result)."""
        return self.joint_x.currentIndex() + 1, self.joint_y.currentIndex() + 1

    def request_map(self) -> None:
        """Ask for the map of the chosen joints and resolution now (:attr:`sig_map_requested`)."""
        self._request_timer.stop()
        joint_x, joint_y = self.map_joints()
        if self._study is None or joint_x < 1 or joint_y < 1 or joint_x == joint_y:
            return
        self.sig_map_requested.emit(joint_x, joint_y, self.steps.value())

    @property
    def result(self) -> WorkspaceResult | None:
        """The ``WorkspaceResult`` shown, or None."""
        return self._result

    @property
    def accuracy_map(self) -> AccuracyMap | None:
        """The ``AccuracyMap`` drawn, or None."""
        return self._map

    @property
    def map_artists(self) -> AccuracyMapArtists | None:
        """The map's artists once drawn (after ``map_canvas.wait_idle()``), or None."""
        return self._map_artists

    def _empty_map(self, figure: Figure) -> None:
        """An empty map (in the render thread)."""
        figure.clear()
        self._map_ax = figure.add_subplot()
        self._map_ax.set_title("accuracy map (no verification yet)", fontsize="medium")
        self._map_artists = None

    # ---- Private API

    def _build_layout(self) -> None:
        top = QHBoxLayout()
        top.addWidget(QLabel("Poses to screen:"))
        top.addWidget(self.samples)
        top.addWidget(self.verify_button)
        top.addStretch(1)

        left = QSplitter(Qt.Orientation.Vertical)
        left.addWidget(self.summary)
        box = QWidget()
        box_layout = QVBoxLayout(box)
        box_layout.setContentsMargins(0, 0, 0, 0)
        box_layout.addWidget(self.candidates_title)
        box_layout.addWidget(self.candidates)
        left.addWidget(box)
        left.setSizes([360, 370])

        controls = QHBoxLayout()
        controls.addWidget(QLabel("x joint:"))
        controls.addWidget(self.joint_x)
        controls.addWidget(QLabel("y joint:"))
        controls.addWidget(self.joint_y)
        controls.addWidget(QLabel("grid points:"))
        controls.addWidget(self.steps)
        controls.addStretch(1)
        right = QWidget()
        right_layout = QVBoxLayout(right)
        right_layout.setContentsMargins(0, 0, 0, 0)
        right_layout.addLayout(controls)
        right_layout.addWidget(self.map_canvas, 1)
        right_layout.addWidget(self.map_caption)

        main = QSplitter(Qt.Orientation.Horizontal)
        main.addWidget(left)
        main.addWidget(right)
        main.setSizes([750, 530])
        layout = QVBoxLayout(self)
        layout.addLayout(top)
        layout.addWidget(self.verdict)
        layout.addWidget(main, 1)
        self.banner = add_banner(layout, "Re-run verification")
        self.banner.dims(main, self.verdict)
        self.banner.sig_rerun_requested.connect(self.sig_rerun_requested)

    def _set_map_controls_enabled(self, enabled: bool) -> None:
        for widget in (self.joint_x, self.joint_y, self.steps):
            widget.setEnabled(enabled)

    def _fill_joint_combos(self, study: RobotStudy) -> None:
        # Short enough for the combo at 1024 px; a prismatic joint is told by its unit.
        names = [f"q{j}" + (" [mm]" if joint.joint_type == "prismatic" else "")
                 for j, joint in enumerate(study.robot.joints, start=1)]
        joint_x, joint_y = default_map_joints(study.robot.dof)
        for combo, joint in ((self.joint_x, joint_x), (self.joint_y, joint_y)):
            combo.blockSignals(True)
            combo.clear()
            combo.addItems(names)
            combo.setCurrentIndex(joint - 1)
            combo.setProperty("previous", joint - 1)
            combo.blockSignals(False)

    def _on_joint_changed(self, combo: QComboBox, index: int) -> None:
        other = self.joint_y if combo is self.joint_x else self.joint_x
        if index >= 0 and index == other.currentIndex():
            # The two axes must differ: the other axis takes the joint this one left.
            previous = combo.property("previous")
            other.blockSignals(True)
            other.setCurrentIndex(int(previous) if previous is not None else (index + 1) % other.count())
            other.setProperty("previous", other.currentIndex())
            other.blockSignals(False)
        combo.setProperty("previous", index)
        self._schedule_request()

    def _schedule_request(self) -> None:
        if self._study is not None:
            self._request_timer.start()

    def _joint_text(self, index: int, value: float, digits: int = 4) -> tuple[str, float]:
        """A joint value shown in the window's unit (``digits`` decimals in deg and mm); raw value kept."""
        assert self._study is not None
        if self._study.robot.joints[index].joint_type == "prismatic":
            return f"{value:.{digits}f}", value
        if self._angle_unit == "deg":
            return f"{math.degrees(value):.{digits}f}", value
        return f"{value:.{digits + 2}f}", value

    def _joint_header(self, index: int) -> str:
        assert self._study is not None
        prismatic = self._study.robot.joints[index].joint_type == "prismatic"
        return f"q{index + 1} [{'mm' if prismatic else self._angle_unit}]"

    def _fill_summary(self) -> None:
        result, study = self._result, self._study
        assert result is not None
        assert study is not None
        worst = result.worst
        rows: list[list[object]] = [
            ["worst pose found, largest distance [mm]", (f"{result.max_distance:.6f}", result.max_distance)],
            ["permitted radius r [mm]", (f"{result.radius:g}", result.radius)],
            ["verdict", "pass" if result.passed else "FAIL"],
            ["margin r − distance [mm]", (f"{result.radius - result.max_distance:+.6f}",
                                          result.radius - result.max_distance)],
            ["combinations at the worst pose", (f"{worst.combinations:,}", worst.combinations)],
            ["outside r at the worst pose", (f"{worst.outside:,} ({worst.outside_percent:.3f} %)",
                                             worst.outside)],
        ]
        for index, value in enumerate(result.worst_q):
            text, raw = self._joint_text(index, value)
            rows.append([f"worst pose {self._joint_header(index)}", (text, raw)])
        rows += [
            ["poses screened", (f"{result.screened:,}", result.screened)],
            [f"exceeding r by the linear bound ({result.bound})", (f"{result.exceeding:,}",
                                                                    result.exceeding)],
            ["exceeding r by the triangle bound", (f"{result.exceeding_worst_case:,}",
                                                   result.exceeding_worst_case)],
            ["largest linear bound [mm]", (f"{result.max_bound:.6f}", result.max_bound)],
            ["poses checked exactly", (f"{len(result.candidates):,}", len(result.candidates))],
            ["corner checks of the local search", (f"{result.evaluations:,}", result.evaluations)],
            ["levels per parameter", (f"{result.levels}", result.levels)],
            ["seed", "none" if result.seed is None else (f"{result.seed}", result.seed)],
            ["worst combination", ", ".join(f"{pid} {dev:+.6g}" for pid, dev in worst.worst.items())],
        ]
        fill_table(self.summary, ["quantity", "value"], rows)

    def _fill_candidates(self) -> None:
        result, study = self._result, self._study
        assert result is not None
        assert study is not None
        dof = study.robot.dof
        headers = ["rank", "max distance [mm]", "verdict", "linear bound [mm]", "found by",
                   *(self._joint_header(j) for j in range(dof))]
        rows = []
        for rank, candidate in enumerate(result.candidates, start=1):
            rows.append([
                (str(rank), rank), (f"{candidate.max_distance:.6f}", candidate.max_distance),
                "pass" if candidate.max_distance <= result.radius else "FAIL",
                (f"{candidate.bound:.6f}", candidate.bound),
                ORIGIN_TEXT.get(candidate.origin, candidate.origin),
                *(self._joint_text(j, value, digits=2) for j, value in enumerate(candidate.q)),
            ])
        fill_table(self.candidates, headers, rows)
        self.candidates_title.setText(
            f"Poses checked exactly ({len(rows)}, worst first): the screen's best, the survey poses, "
            "and the ends of the local search")


# ---- Stand-alone demo


def main(argv: list[str] | None = None) -> int:
    """Show robot A's workspace verification in a window (computed before the window opens)."""
    from robotol.core.io.project import load_sample
    from robotol.core.workspace.search import accuracy_map, find_worst_pose

    def build() -> WorkspacePanel:
        study = load_sample("robot-a").main
        result = find_worst_pose(study, samples=20_000)
        panel = WorkspacePanel()
        panel.set_workspace(study, result)
        joint_x, joint_y = panel.map_joints()
        panel.set_accuracy_map(accuracy_map(study, joint_x, joint_y, steps=DEFAULT_MAP_STEPS,
                                            q=result.worst_q))
        return panel

    return show_standalone(build, "workspace of robot robot-a", (1400, 850))


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["DEFAULT_MAP_STEPS", "DEFAULT_SAMPLES", "WorkspacePanel", "default_map_joints", "main",
           "verdict_text"]
