"""Run → Allocate for a yield target…: the goal and the laws, and the result with its chart.

The dialog chooses the allocation's goal, the worst case (the papers' procedure) or a yield target
(issue 28), with the law of the link parameters and of the joints (normal with the band = ±k σ
and a Cpk, uniform, triangular) and the robots per pose of the verification. Its settings are
the project's :class:`robotol.core.distributions.StatisticalSettings`. The job runs
:func:`robotol.core.allocation.yield_allocation.allocate_for_yield` in the window's worker
(:meth:`robotol.app.gui.jobs.JobController.run_yield_allocation`); the result box shows the same
text as ``robotol allocate --yield`` and the yield per pose as a chart.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from PySide6.QtWidgets import (
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFormLayout,
    QLabel,
    QPlainTextEdit,
    QRadioButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from robotol.core.distributions import SHAPES, StatisticalSettings, ToleranceDistribution

#: Default target when the project has none.
DEFAULT_TARGET = 0.9973


class _LawEditor(QWidget):
    """Shape, k (σ per half-width) and Cpk of one kind's law."""

    def __init__(self, law: ToleranceDistribution, parent: QWidget | None = None) -> None:
        QWidget.__init__(self, parent)
        self.shape = QComboBox()
        self.shape.addItems(list(SHAPES))
        self.shape.setCurrentText(law.shape)
        self.sigmas = QDoubleSpinBox()
        self.sigmas.setRange(0.5, 12.0)
        self.sigmas.setDecimals(2)
        self.sigmas.setValue(law.sigmas)
        self.sigmas.setToolTip("normal: the tolerance band is ±k σ (k = 3: Cp = 1)")
        self.cpk = QDoubleSpinBox()
        self.cpk.setRange(0.05, 4.0)
        self.cpk.setDecimals(3)
        self.cpk.setValue(law.cpk if law.cpk is not None else 1.0)
        self.cpk.setToolTip("normal: Cpk = Cp·(1 − |mean shift|); Cpk = Cp is a centred process")
        form = QFormLayout(self)
        form.setContentsMargins(0, 0, 0, 0)
        form.addRow("law:", self.shape)
        form.addRow("band = ± k σ, k:", self.sigmas)
        form.addRow("Cpk:", self.cpk)
        self.shape.currentTextChanged.connect(self._enable)
        self._enable(law.shape)

    def _enable(self, shape: str) -> None:
        self.sigmas.setEnabled(shape == "normal")
        self.cpk.setEnabled(shape == "normal")

    def law(self) -> ToleranceDistribution:
        """The law edited (ValueError for an impossible Cpk)."""
        if self.shape.currentText() != "normal":
            return ToleranceDistribution(self.shape.currentText())
        cp = self.sigmas.value() / 3.0
        return ToleranceDistribution.from_capability(cp, min(self.cpk.value(), cp))


class YieldDialog(QDialog):
    """Goal of the allocation (worst case or a yield target) and the statistical settings."""

    def __init__(self, statistics: StatisticalSettings, parent: QWidget | None = None) -> None:
        QDialog.__init__(self, parent)
        self.setWindowTitle("Allocate for a yield target")
        self._overrides = dict(statistics.parameters)
        self.worst_case = QRadioButton("worst case (every combination inside r)")
        self.yield_goal = QRadioButton("yield target (a fraction of robots inside r at every pose)")
        self.yield_goal.setChecked(True)
        self.target = QDoubleSpinBox()
        self.target.setDecimals(6)
        self.target.setRange(0.5, 0.999999)
        self.target.setSingleStep(0.001)
        self.target.setValue(statistics.target if statistics.target is not None else DEFAULT_TARGET)
        self.links = _LawEditor(statistics.link)
        self.joints = _LawEditor(statistics.joint)
        self.samples = QSpinBox()
        self.samples.setRange(1000, 5_000_000)
        self.samples.setSingleStep(50_000)
        self.samples.setGroupSeparatorShown(True)
        self.samples.setValue(200_000)
        self.yield_goal.toggled.connect(self._enable)
        standard = QDialogButtonBox.StandardButton
        buttons = QDialogButtonBox(standard.Ok | standard.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        form = QFormLayout(self)
        form.addRow(self.worst_case)
        form.addRow(self.yield_goal)
        form.addRow("Target yield:", self.target)
        form.addRow("Link parameters:", self.links)
        form.addRow("Joints:", self.joints)
        form.addRow("Robots per pose (verification):", self.samples)
        form.addRow(QLabel("Deviations are independent (no correlations are modelled)."))
        form.addRow(buttons)
        self._enable(self.yield_goal.isChecked())

    def _enable(self, on: bool) -> None:
        for widget in (self.target, self.links, self.joints, self.samples):
            widget.setEnabled(on)

    def statistics(self) -> StatisticalSettings:
        """The settings edited; ``target`` None when the goal is the worst case."""
        target = self.target.value() if self.yield_goal.isChecked() else None
        return StatisticalSettings(self.links.law(), self.joints.law(), self._overrides, target)


class YieldResultDialog(QDialog):
    """The result's text and its chart (not modal)."""

    def __init__(self, result: Any, angle_unit: str = "deg", parent: QWidget | None = None) -> None:
        QDialog.__init__(self, parent)
        from robotol.app.figures.yield_chart import draw_yield_per_pose
        from robotol.app.gui.canvas import MplCanvas
        from robotol.core.allocation.yield_text import format_yield_report

        self.setObjectName("yield_result")
        self.setWindowTitle("Allocation to a yield target")
        self.text = QPlainTextEdit(format_yield_report(result, angle_unit))
        self.text.setReadOnly(True)
        self.chart = MplCanvas(self, figsize=(6.0, 3.0))
        poses = result.verification.poses
        outside = [p.outside for p in poses]
        intervals = [p.outside_interval for p in poses]
        target = result.target

        def build(figure: Any) -> None:
            figure.clear()
            draw_yield_per_pose(figure.add_subplot(), outside, intervals, target,
                                title="Verification: fraction of robots outside r per pose")

        self.chart.update_figure(build)
        layout = QVBoxLayout(self)
        layout.addWidget(self.chart, 1)
        layout.addWidget(self.text, 1)
        self.resize(820, 720)


def ask_and_run(window: Any) -> None:
    """Run → Allocate for a yield target… in ``window`` (the main window): the dialog, the project's
    statistical settings (an undoable edit when changed), then the job (or the worst-case allocation)."""
    if window.refuse_invalid("allocate"):
        return
    project = window.document.project
    dialog = YieldDialog(project.statistics, window)
    if dialog.exec() != YieldDialog.DialogCode.Accepted:
        return
    try:
        statistics = dialog.statistics()
    except ValueError as exc:
        window.show_error("Yield settings", str(exc))
        return
    if statistics != project.statistics:
        window.document.apply(dataclasses.replace(project, statistics=statistics), "Yield settings")
    if statistics.target is None:
        window.run_allocate()
    else:
        window.jobs.run_yield_allocation(statistics, dialog.samples.value())


def show_result(window: QWidget, result: Any) -> YieldResultDialog:
    """Show a finished allocation to a yield target beside ``window`` (not modal); returns the box."""
    box = YieldResultDialog(result, getattr(window, "angle_unit", "deg"), window)
    box.show()
    return box
