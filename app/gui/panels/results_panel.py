"""Results of the exact check: per-pose summary, the combinations table and its plots.

* the verdict and a per-pose summary (largest distance, outside count and
  percent, pass / fail) — the serial paper's Table 10;
* the combinations of the selected pose like the paper's Fig. 10, sortable and
  filterable to the outside ones (:class:`robotol.app.gui.models.combinations_model.CombinationsModel`);
* the perturbed tool points in the permitted sphere (Figs. 9, 12, 13), the
  histogram of distances and each parameter's first-order contribution.

Selecting another pose updates the artists in place and redraws each plot once.
What a pose shows beyond the check (every tool point, the table's order, the
scatter's sample, the contributions) is a :class:`~robotol.app.gui.panels.pose_view.PoseView`,
which the window prepares in a worker (:attr:`ResultsPanel.prepare_in_worker`);
the plots are drawn only while the panel is visible.

Run ``python -m robotol.app.gui.panels.results_panel`` to see robot A's check
(``--tolerances vi-iv`` for the §VI.IV example with points outside).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from PySide6.QtCore import QEvent, QItemSelectionModel, QObject, Qt, QTimer, Signal
from PySide6.QtGui import QFont, QShowEvent
from PySide6.QtWidgets import (
    QAbstractItemView,
    QCheckBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QPushButton,
    QSplitter,
    QStyle,
    QTableView,
    QTableWidget,
    QTableWidgetItem,
    QTabWidget,
    QVBoxLayout,
    QWidget,
)

from robotol.app.figures.draw import (
    plot_distance_histogram,
    plot_ranked_contributions,
    plot_sphere_scatter,
    update_distance_histogram,
    update_sphere_scatter,
)
from robotol.app.gui.canvas import MplCanvas
from robotol.app.gui.live_check import angle_verdict
from robotol.app.gui.models.combinations_model import CombinationsModel
from robotol.app.gui.panels import (
    FAIL_BACKGROUND,
    FAIL_COLOUR,
    FAIL_STYLE,
    PASS_BACKGROUND,
    PASS_COLOUR,
    PASS_STYLE,
    VALUE_ROLE,
    show_standalone,
)
from robotol.app.gui.panels.pose_view import PoseView, prepare_pose
from robotol.app.gui.panels.stale_banner import keep_layout_between_resizes
from robotol.core import units
from robotol.core.model import RobotStudy
from robotol.core.serial.check import CheckResult, PoseCheck
from robotol.core.serial.contributions import Contributions
from robotol.core.workspace.scope import survey_phrase

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from robotol.app.gui.workers import JobRunner

#: Pose views kept (each holds every tool point of its pose).
CACHED_VIEWS = 3
#: The summary's first joint column (after pose, max distance, outside, %, verdict); a check with
#: an orientation limit has two more before it (max angle, outside angle). The combinations per
#: pose, the same at every pose, are in the "outside" header's tooltip (and the CSV export).
SUMMARY_JOINTS = 5
#: Widest the summary asks the splitter for, px: every column of a 6-joint arm's summary (robot A:
#: about 650 px), so at 1024 px the joints are in view too and the plots keep about 350 px; the
#: two columns of an orientation limit would leave the plots too little, and its joints scroll.
SUMMARY_MAX_WIDTH = 680


def _numeric_item(text: str, value: float | int | None = None) -> QTableWidgetItem:
    item = QTableWidgetItem(text)
    item.setTextAlignment(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
    if value is not None:
        item.setData(VALUE_ROLE, value)
    item.setFlags(Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable)
    return item


def outside_radius(check: PoseCheck, distances: np.ndarray) -> int | None:
    """Combinations outside r alone (None when unknown: an orientation limit and no distances).

    Without an orientation limit that is ``check.outside``; with one, ``outside`` also counts
    the combinations beyond the angle limit, so the distances are counted (render thread).
    """
    if check.angle_limit is None:
        return check.outside
    if distances.size != check.combinations:
        return None
    return int(np.count_nonzero(distances > check.radius))


def sphere_title(pose: int, check: PoseCheck, shown: int, distances: np.ndarray) -> str:
    """Two lines: the tool points shown, and how many lie outside r (and turn beyond the limit)."""
    head = f"pose {pose + 1}: {shown:,} of {check.combinations:,} tool points\n"
    beyond_r = outside_radius(check, distances)
    if check.angle_limit is None:
        return head + f"{check.outside:,} outside r = {check.radius:g} mm"
    if beyond_r is None:
        return head + f"{check.outside:,} outside r = {check.radius:g} mm or beyond the angle limit"
    return head + (f"{beyond_r:,} outside r = {check.radius:g} mm, "
                   f"{check.outside_angle or 0:,} beyond the angle limit")


def histogram_title(pose: int, check: PoseCheck, distances: np.ndarray) -> str:
    """Three lines: the pose's largest distance, its % outside r, and the distances' mean and σ."""
    beyond_r = outside_radius(check, distances)
    outside = check.outside if beyond_r is None else beyond_r
    percent = 100.0 * outside / check.combinations if check.combinations else 0.0
    stats = (f"mean {float(np.mean(distances)):.4f} mm, σ {float(np.std(distances)):.4f} mm"
             if distances.size > 1 else "only the worst distance is kept")
    where = "outside r" if beyond_r is not None else "outside r or beyond the angle limit"
    return f"pose {pose + 1}: max {check.max_distance:.4f} mm\n{percent:.3g} % {where}\n{stats}"


def verdict_text(result: CheckResult, angle_unit: str = "deg") -> str:
    """One line: pass / fail, how many combinations, the largest distance and where; with an
    orientation limit the largest angle against the limit too (in ``angle_unit``)."""
    n_poses = len(result.poses)
    if not n_poses:
        return "No survey pose checked."
    if result.nothing_to_verify:
        return (f"Nothing to verify — robot {result.robot} has no toleranced parameter: give a "
                "parameter a tolerance on the Robot sheet.")
    worst = result.poses[result.worst_pose]
    outside = result.outside
    head = "PASS" if result.passed else "FAIL"
    oriented = result.angle_limit is not None and result.max_angle is not None
    within = f"r = {result.radius:g} mm" + (" and the orientation limit" if oriented else "")
    beyond = f"r = {result.radius:g} mm" + (" or beyond the orientation limit" if oriented else "")
    where = (f"every one of {result.combinations:,} combinations lies within {within}"
             if result.passed else
             f"{outside:,} of {result.combinations:,} combinations lie outside {beyond} "
             f"({sum(not p.passed for p in result.poses)} of {n_poses} poses fail)")
    angle = f"; largest angle {angle_verdict(result, angle_unit)}" if oriented else ""
    return (f"{head} {survey_phrase(n_poses)} — robot {result.robot}, {result.levels} levels per parameter: "
            f"{where}; largest distance {result.max_distance:.6f} mm at pose {result.worst_pose + 1}, "
            f"combination #{worst.worst_index + 1}{angle}.")


class ResultsPanel(QWidget):
    """The exact check of a study: summary per pose, combinations table and plots."""

    sig_pose_selected = Signal(int)
    """The pose (0-based) shown in the combinations table and the plots changed."""

    def __init__(self, parent: QWidget | None = None) -> None:
        QWidget.__init__(self, parent)
        self._study: RobotStudy | None = None
        self._result: CheckResult | None = None
        self._pose = -1
        self._views: dict[int, PoseView] = {}
        #: Prepare a pose's view in a worker when it is selected (the window sets it; else here).
        self.prepare_in_worker = False
        self._view_runner: JobRunner | None = None
        #: A pose selected while the panel was hidden, prepared once it is shown.
        self._pose_owed: int | None = None
        self._angle_unit = "deg"
        self._over_poses: Contributions | None = None

        self.verdict = QLabel("No check yet.")
        self.verdict.setWordWrap(True)

        self.summary = QTableWidget(0, 0)
        self.summary.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.summary.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
        self.summary.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.summary.verticalHeader().setVisible(False)
        self.summary.setAlternatingRowColors(True)
        self.summary.setWordWrap(False)
        # No stretched last column: it is a joint (q6), and a wide one reads as a gap in the table.
        self.summary.horizontalHeader().setStretchLastSection(False)
        # Compact rows, as in the combinations table: ten poses in view at 1024 × 700 need no scrolling.
        self.summary.verticalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Fixed)
        self.summary.verticalHeader().setDefaultSectionSize(self.fontMetrics().height() + 6)
        self.summary.viewport().installEventFilter(self)  # the pose shown stays in view on resizes

        self.model = CombinationsModel(self)
        self.table = QTableView()
        self.table.setModel(self.model)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.setAlternatingRowColors(True)
        self.table.setSortingEnabled(True)
        self.table.setWordWrap(False)
        vertical = self.table.verticalHeader()
        vertical.setSectionResizeMode(QHeaderView.ResizeMode.Fixed)
        vertical.setDefaultSectionSize(self.fontMetrics().height() + 6)
        self.table.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Interactive)
        self.table.horizontalHeader().setHighlightSections(False)

        self.outside_only = QCheckBox("outside only")
        self.outside_only.setToolTip("show only the combinations farther than r from the nominal point")
        self.worst_button = QPushButton("Go to worst")
        self.worst_button.setToolTip("select the combination with the largest distance")
        self.table_caption = QLabel("")

        self.sphere_canvas = MplCanvas(figsize=(5.0, 4.5))
        self.histogram_canvas = MplCanvas(figsize=(5.0, 3.0))
        self.contributions_canvas = MplCanvas(figsize=(5.0, 3.0))
        # The artists are built and updated in the render thread (MplCanvas.update_figure).
        self._sphere: Any = None
        self._histogram: Any = None
        self.sphere_canvas.update_figure(self._build_sphere)
        self.histogram_canvas.update_figure(self._build_histogram)
        self.contributions_canvas.update_figure(_empty_contributions)

        for canvas in self._canvases():
            keep_layout_between_resizes(canvas)
        self._build_layout()
        self.summary.itemSelectionChanged.connect(self._on_summary_selection)
        self.outside_only.toggled.connect(self._on_outside_only)
        self.worst_button.clicked.connect(self.go_to_worst)
        self.model.modelReset.connect(self._update_caption)
        self.model.modelReset.connect(self._answer_columns_first)  # a reset restores the order
        self.model.layoutChanged.connect(self._update_caption)
        self._set_enabled(False)

    # ---- Public API

    def set_angle_unit(self, unit: str) -> None:
        """Show joint values and angular deviations in ``"deg"`` or ``"rad"`` (the project's unit)."""
        units.check_angle_unit(unit)
        if unit == self._angle_unit:
            return
        self._angle_unit = unit
        self.model.set_angle_unit(unit)
        if self._study is not None and self._result is not None:
            self.verdict.setText(verdict_text(self._result, unit))
            pose = self._pose
            self._fill_summary(self._study, self._result)
            self.summary.blockSignals(True)
            self.summary.selectRow(pose)
            self.summary.blockSignals(False)
            self._fit_columns()

    def set_check_result(self, study: RobotStudy, result: CheckResult,
                         views: Mapping[int, PoseView] | None = None) -> None:
        """Show ``result``, the exact check of ``study``, and select the worst pose.

        Poses checked with ``keep_distances=True`` can be browsed combination by
        combination; for the others (a check too large to keep every distance) the
        summary, the worst combination and the contributions are shown. ``views``
        are poses prepared beforehand (:func:`~robotol.app.gui.panels.pose_view.prepare_pose`).
        """
        if len(result.poses) != len(study.poses):
            raise ValueError(f"check has {len(result.poses)} poses, study {study.robot.name!r} "
                             f"has {len(study.poses)}")
        self._study, self._result = study, result
        self._views = {k: v for k, v in (views or {}).items() if v.fits(study, result)}
        self._pose_owed = None
        self.verdict.setText(verdict_text(result, self._angle_unit))
        self.verdict.setStyleSheet(PASS_STYLE if result.passed else
                                   "" if result.nothing_to_verify else FAIL_STYLE)
        self._fill_summary(study, result)
        self._over_poses = None  # comes with the first pose view (prepared in the worker)
        self._set_enabled(True)
        self._pose = -1
        self.select_pose(result.worst_pose)

    def set_live_state(self, state: object) -> None:
        """The live verdict's state (robotol.app.gui.live_check.LiveState): "checking…" or why not checked."""
        kind, text = getattr(state, "state", ""), getattr(state, "text", "")
        if kind == "checking":
            self.verdict.setText("checking…" if self._result is None
                                 else f"checking… (shown: {verdict_text(self._result, self._angle_unit)})")
            self.verdict.setStyleSheet("color: #666;")
        elif kind in ("over budget", "invalid", "error"):
            shown = "" if self._result is None else " — the tables below show an earlier check"
            self.verdict.setText(f"{text}{shown}")
            self.verdict.setStyleSheet("color: #8a6d00; font-weight: bold;")

    def clear(self) -> None:
        """Show nothing (no result)."""
        self._study, self._result, self._pose = None, None, -1
        self._views, self._pose_owed = {}, None
        self.verdict.setText("No check yet.")
        self.verdict.setStyleSheet("")
        self.summary.blockSignals(True)
        self.summary.clear()
        self.summary.setRowCount(0)
        self.summary.setColumnCount(0)
        self.summary.blockSignals(False)
        self.model.clear()
        self.sphere_canvas.update_figure(lambda figure: update_sphere_scatter(
            self._sphere, np.zeros(3), np.zeros((0, 3)), 1.0, np.zeros(0, dtype=bool),
            title="tool points (no check yet)"))
        self.histogram_canvas.update_figure(lambda figure: update_distance_histogram(
            self._histogram, np.zeros(0), 1.0, title="distances"))
        self.contributions_canvas.update_figure(_empty_contributions)
        self._over_poses = None
        self._set_enabled(False)

    def shutdown(self) -> None:
        """Stop preparing a pose (the window closes)."""
        if self._view_runner is not None:
            self._view_runner.shutdown()

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:
        if watched is self.summary.viewport() and event.type() == QEvent.Type.Resize:
            QTimer.singleShot(0, self._keep_pose_in_view)  # once the scroll bars know the new size
        return super().eventFilter(watched, event)

    def _keep_pose_in_view(self) -> None:
        if 0 <= self._pose < self.summary.rowCount():
            self.summary.scrollTo(self.summary.model().index(self._pose, 0))

    def showEvent(self, event: QShowEvent) -> None:
        super().showEvent(event)
        owed, self._pose_owed = self._pose_owed, None
        if owed is not None and self._result is not None and owed < len(self._result.poses):
            self._show_pose(owed)

    def select_pose(self, pose: int) -> None:
        """Show pose ``pose`` (0-based) in the combinations table and the plots."""
        if self._result is None:
            return
        if not 0 <= pose < len(self._result.poses):
            raise IndexError(f"pose {pose + 1} out of range 1..{len(self._result.poses)}")
        if self.summary.currentRow() != pose:
            self.summary.selectionModel().setCurrentIndex(
                self.summary.model().index(pose, 0),
                QItemSelectionModel.SelectionFlag.ClearAndSelect
                | QItemSelectionModel.SelectionFlag.Rows)
        else:
            self._show_pose(pose)

    @property
    def current_pose(self) -> int:
        """The pose shown (0-based), -1 when there is none."""
        return self._pose

    def go_to_worst(self) -> None:
        """Select and scroll to the worst combination of the pose shown."""
        if self._result is None or self._pose < 0:
            return
        row = self.model.row_of_combination(self._result.poses[self._pose].worst_index)
        if row is None:
            return
        index = self.model.index(row, self.model.distance_column)
        self.table.setCurrentIndex(index)
        self.table.scrollTo(index, QAbstractItemView.ScrollHint.PositionAtCenter)

    # ---- Private API

    def _canvases(self) -> tuple[MplCanvas, MplCanvas, MplCanvas]:
        return (self.sphere_canvas, self.histogram_canvas, self.contributions_canvas)

    def _build_layout(self) -> None:
        table_bar = QHBoxLayout()
        title = QLabel("Combinations of the selected pose")
        bold = QFont(title.font())
        bold.setBold(True)
        title.setFont(bold)
        table_bar.addWidget(title)
        table_bar.addStretch(1)
        table_bar.addWidget(self.table_caption)
        table_bar.addWidget(self.outside_only)
        table_bar.addWidget(self.worst_button)
        table_box = QWidget()
        table_layout = QVBoxLayout(table_box)
        table_layout.setContentsMargins(0, 0, 0, 0)
        table_layout.addLayout(table_bar)
        table_layout.addWidget(self.table)

        left = QSplitter(Qt.Orientation.Vertical)
        left.addWidget(self.summary)
        left.addWidget(table_box)
        left.setStretchFactor(0, 1)
        left.setStretchFactor(1, 2)

        # One plot at a time, each with the whole area and its one slim toolbar (fits 1024 x 700).
        right = QTabWidget()
        right.setObjectName("result_plots")
        right.addTab(self.sphere_canvas, "Tool points")
        right.addTab(self.histogram_canvas, "Distances")
        right.addTab(self.contributions_canvas, "Contributions")
        self.plots = right

        main = QSplitter(Qt.Orientation.Horizontal)
        main.addWidget(left)
        main.addWidget(right)
        main.setStretchFactor(0, 5)  # the tables get 5/8
        main.setStretchFactor(1, 3)
        main.setSizes([1000, 600])
        left.setSizes([300, 600])

        layout = QVBoxLayout(self)
        layout.addWidget(self.verdict)
        layout.addWidget(main, 1)

    def _set_enabled(self, enabled: bool) -> None:
        for widget in (self.outside_only, self.worst_button, self.table):
            widget.setEnabled(enabled)

    def _fill_summary(self, study: RobotStudy, result: CheckResult) -> None:
        dof = study.robot.dof
        unit = self._angle_unit
        revolute = [joint.joint_type == "revolute" for joint in study.robot.joints]
        # The answers first (pose, largest distance, outside, verdict), the pose's joints last: the key
        # columns stay in view at 1024 px; the joints are on the Poses sheet with every digit.
        # With an orientation limit its two figures follow the distance.
        oriented = result.angle_limit is not None
        angles = [units.header("max angle", True, unit), "outside angle"] if oriented else []
        first_joint = SUMMARY_JOINTS + len(angles)
        headers = ["pose", "max distance [mm]", *angles, "outside", "outside [%]", "verdict",
                   *(units.header(f"q{j + 1}", revolute[j], unit) for j in range(dof))]
        self.summary.blockSignals(True)
        self.summary.clear()
        self.summary.setColumnCount(len(headers))
        self.summary.setHorizontalHeaderLabels(headers)
        per_pose = result.poses[0].combinations if result.poses else 0
        outside_header = self.summary.horizontalHeaderItem(headers.index("outside"))
        assert outside_header is not None  # setHorizontalHeaderLabels made every header's item
        beyond = " or beyond the angle limit" if oriented else ""
        outside_header.setToolTip(f"Combinations outside r{beyond}, of the {per_pose:,} "
                                  "combinations of each pose")
        self.summary.setRowCount(len(result.poses))
        for row, pose in enumerate(result.poses):
            self.summary.setItem(row, 0, _numeric_item(str(row + 1)))
            self.summary.setItem(row, 1, _numeric_item(f"{pose.max_distance:.6f}", pose.max_distance))
            c = 2
            if oriented:
                largest = units.to_shown(pose.max_angle or 0.0, True, unit)
                self.summary.setItem(row, 2, _numeric_item(units.number(largest, 6), largest))
                self.summary.setItem(row, 3, _numeric_item(f"{pose.outside_angle or 0:,}",
                                                           pose.outside_angle or 0))
                c = 4
            self.summary.setItem(row, c, _numeric_item(f"{pose.outside:,}", pose.outside))
            self.summary.setItem(row, c + 1, _numeric_item(f"{pose.outside_percent:.3f}",
                                                           pose.outside_percent))
            verdict = QTableWidgetItem("pass" if pose.passed else "FAIL")
            verdict.setFlags(Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable)
            verdict.setTextAlignment(Qt.AlignmentFlag.AlignCenter)
            verdict.setForeground(PASS_COLOUR if pose.passed else FAIL_COLOUR)
            verdict.setBackground(PASS_BACKGROUND if pose.passed else FAIL_BACKGROUND)
            self.summary.setItem(row, c + 2, verdict)
            for j, value in enumerate(pose.q):
                shown = units.to_shown(value, revolute[j], unit)
                digits = 2 if revolute[j] and unit == "deg" else 4  # compact: the Poses sheet has every digit
                self.summary.setItem(row, first_joint + j, _numeric_item(f"{shown:.{digits}f}", shown))
            worst = ", ".join(f"{pid} {dev:+.6g}" for pid, dev in pose.worst.items())
            for column in range(len(headers)):
                if (item := self.summary.item(row, column)) is not None:
                    item.setToolTip(f"worst of {pose.combinations:,} combinations: {worst}")
        self.summary.resizeColumnsToContents()
        self.summary.blockSignals(False)
        columns = sum(self.summary.columnWidth(c) for c in range(self.summary.columnCount()))
        scrollbar = self.summary.style().pixelMetric(QStyle.PixelMetric.PM_ScrollBarExtent)
        self.summary.setMinimumWidth(min(columns + scrollbar + 2 * self.summary.frameWidth() + 2,
                                         SUMMARY_MAX_WIDTH))

    def _on_summary_selection(self) -> None:
        rows = {index.row() for index in self.summary.selectionModel().selectedRows()}
        if len(rows) == 1:
            self._show_pose(rows.pop())

    def _show_pose(self, pose: int) -> None:
        if self._result is None or self._study is None or pose == self._pose:
            return
        view = self._views.get(pose)
        if view is None and self.prepare_in_worker:
            if self.isVisible():
                self._request_view(pose)
            else:
                self._pose_owed = pose
            return
        if view is None:
            view = prepare_pose(self._study, self._result, pose, over_poses=self._over_poses is None)
        self._apply_pose(pose, view)

    def _request_view(self, pose: int) -> None:
        """Prepare pose ``pose`` in the worker; :meth:`_on_view_ready` shows it."""
        from robotol.app.gui.workers import JobRunner

        if self._view_runner is None:
            self._view_runner = JobRunner(self)
            self._view_runner.sig_result_ready.connect(self._on_view_ready)
        study, result = self._study, self._result
        assert study is not None
        assert result is not None
        self.table_caption.setText(f"preparing pose {pose + 1}…  ")
        over_poses = self._over_poses is None
        self._view_runner.start("pose_view", f"Preparing pose {pose + 1}", lambda progress: (
            result, prepare_pose(study, result, pose, over_poses=over_poses)))

    def _on_view_ready(self, kind: str, prepared: tuple[CheckResult, PoseView]) -> None:
        result, view = prepared
        if result is not self._result or self.summary.currentRow() != view.pose:
            return
        self._apply_pose(view.pose, view)

    def _apply_pose(self, pose: int, view: PoseView) -> None:
        """Show pose ``pose`` from its prepared ``view``."""
        assert self._result is not None
        assert self._study is not None
        self._views[pose] = view
        if view.over_poses is not None:
            self._over_poses = view.over_poses
        while len(self._views) > CACHED_VIEWS:
            oldest = next(k for k in self._views if k not in (pose, self._result.worst_pose))
            del self._views[oldest]
        self._pose = pose
        check = self._result.poses[pose]
        robot = self._study.robot
        if check.distances is None:
            self.model.clear()
            self._set_enabled(False)
            self.table_caption.setText(
                f"{check.combinations:,} combinations: too many to keep each distance; "
                "check at fewer levels to browse them  ")
            self._update_plots(pose, check, view)
            self.sig_pose_selected.emit(pose)
            return
        self._set_enabled(True)
        self.model.set_pose(robot, check.q, check.distances, check.radius, levels=self._result.levels,
                            points=view.points, order=view.order, angles=check.angles,
                            max_angle=check.angle_limit)
        header = self.table.horizontalHeader()
        header.blockSignals(True)
        header.setSortIndicator(self.model.sort_column, Qt.SortOrder.DescendingOrder
                                if self.model.sort_descending else Qt.SortOrder.AscendingOrder)
        header.blockSignals(False)
        self._fit_columns()
        self._update_plots(pose, check, view)
        self.sig_pose_selected.emit(pose)

    def _fit_columns(self) -> None:
        metrics = self.table.fontMetrics()
        header = self.table.horizontalHeader()
        number = metrics.horizontalAdvance("-0000.000000") + 12
        deviation = metrics.horizontalAdvance("+0.0225172 (nominal)") + 12  # a marked deviation
        n = len(self.model.parameters)
        for column in range(self.model.columnCount()):
            title = str(self.model.headerData(column, Qt.Orientation.Horizontal))
            sample = deviation if column < n else (0 if column == self.model.outside_column else number)
            header.resizeSection(column, max(sample, metrics.horizontalAdvance(title) + 28))
        self._answer_columns_first()

    def _answer_columns_first(self) -> None:
        """Show the answer columns (distance, [angle,] outside) first, before the deviations.

        Only the view's order changes (the model's columns, the workbook's and the sort keep
        theirs), so at 1024 px the answer is in view without scrolling (issue 27 item 3).
        """
        header = self.table.horizontalHeader()
        count = self.model.columnCount()
        for target, logical in enumerate(range(self.model.distance_column, count)):
            if header.visualIndex(logical) != target:
                header.moveSection(header.visualIndex(logical), target)

    def _update_plots(self, pose: int, check: PoseCheck, view: PoseView) -> None:
        points, outside = view.scatter_points, view.scatter_outside
        shown = len(points)
        # Without distances only the worst combination is known point by point.
        distances = check.distances if check.distances is not None else np.array([check.max_distance])
        nominal, radius, worst = check.nominal, check.radius, check.worst_point
        # Each plot is updated and rendered once, in the render thread (the canvases' order);
        # binning the distances and their statistics (and the counts of the titles) happen there too.
        self.sphere_canvas.update_figure(lambda figure: update_sphere_scatter(
            self._sphere, nominal, points, radius, outside, worst=worst,
            title=sphere_title(pose, check, shown, distances)))
        self.histogram_canvas.update_figure(lambda figure: update_distance_histogram(
            self._histogram, distances, radius, title=histogram_title(pose, check, distances)))
        self._draw_contributions(pose, view.contributions)

    def _build_sphere(self, figure: Figure) -> None:
        """The empty sphere scatter (in the render thread)."""
        self._sphere = plot_sphere_scatter(
            figure.add_subplot(projection="3d"), np.zeros(3), np.zeros((0, 3)), 1.0,
            np.zeros(0, dtype=bool), title="tool points (no check yet)")

    def _build_histogram(self, figure: Figure) -> None:
        """The empty histogram (in the render thread)."""
        self._histogram = plot_distance_histogram(figure.add_subplot(), np.zeros(0), 1.0,
                                                  title="distances")

    def _draw_contributions(self, pose: int, contributions: Contributions) -> None:
        """Ranked shares of the worst case at this pose and over all poses (one at a time, linear)."""
        total = contributions.one_at_a_time.sum()
        panels = [(contributions, f"pose {pose + 1}\n(one at a time: Σ {total:.4f} mm)")]
        if self._over_poses is not None and len(self._over_poses.parameters):
            panels.append((self._over_poses, "all poses\n(each parameter's largest)"))

        def build(figure: Figure) -> None:  # in the render thread
            figure.clear()
            for k, (shown, title) in enumerate(panels, start=1):
                if not shown.parameters:
                    continue
                plot_ranked_contributions(figure.add_subplot(len(panels), 1, k), shown.parameters,
                                          shown.one_at_a_time, shown.values, title=title)

        self.contributions_canvas.update_figure(build)

    def _on_outside_only(self, checked: bool) -> None:
        self.model.set_outside_only(checked)

    def _update_caption(self) -> None:
        total = self.model.combinations
        if not total:
            self.table_caption.setText("")
            return
        outside = self._result.poses[self._pose].outside \
            if self._result is not None and self._pose >= 0 else 0
        shown = self.model.rowCount()
        self.table_caption.setText(
            f"{shown:,} of {total:,} shown · {outside:,} outside  ")


def _empty_contributions(figure: Figure) -> None:
    """The contributions plot before a check (in the render thread)."""
    figure.clear()
    figure.add_subplot().set_title("contributions", fontsize="medium")


# ---- Stand-alone demo

#: Serial paper §VI.IV: link half-widths from the GRG before calibration (Table 11 gives the result), mm.
VI_IV_HALF_WIDTHS = {"d1": 0.167, "a1": 0.100, "a2": 0.160, "a3": 0.174, "d4": 0.100, "d6": 0.500}


def sample_result(tolerances: str = "table-2") -> tuple[RobotStudy, CheckResult]:
    """Robot A's study and exact check (``"vi-iv"``: the §VI.IV tolerances, some points outside)."""
    from robotol.core.io.project import load_sample
    from robotol.core.model import Tolerance
    from robotol.core.serial.check import check_study

    study = load_sample("robot-a").main
    if tolerances == "vi-iv":
        study = study.with_robot(study.robot.with_tolerances(
            {pid: Tolerance.symmetric(h) for pid, h in VI_IV_HALF_WIDTHS.items()}))
    elif tolerances != "table-2":
        raise ValueError(f"unknown tolerance set {tolerances!r}: use table-2 or vi-iv")
    return study, check_study(study, keep_distances=True)


def main(argv: list[str] | None = None) -> int:
    """Show robot A's check in a window."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tolerances", choices=("table-2", "vi-iv"), default="table-2")
    args = parser.parse_args(argv)

    def build() -> ResultsPanel:
        panel = ResultsPanel()
        panel.set_check_result(*sample_result(args.tolerances))
        return panel

    return show_standalone(build, "results of robot robot-a")


if __name__ == "__main__":
    sys.exit(main())


__all__ = ["VI_IV_HALF_WIDTHS", "ResultsPanel", "main", "sample_result", "verdict_text"]
