"""Run → Monte Carlo…: the dialog of its settings and the text of its result.

The job is :func:`robotol.core.serial.monte_carlo_study.monte_carlo_study` in the window's
worker (:meth:`robotol.app.gui.jobs.JobController.run_monte_carlo`); it answers where
the exact check is over its combination budget, as an estimate with its
confidence interval rather than a proof.
"""

from __future__ import annotations

from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFormLayout,
    QMessageBox,
    QSpinBox,
    QWidget,
)

from robotol.core import units
from robotol.core.serial.monte_carlo_study import MonteCarloSettings, MonteCarloStudy

#: The largest number of samples per pose the dialog offers.
MAX_SAMPLES = 10_000_000


class MonteCarloDialog(QDialog):
    """Distribution, samples per pose and seed of a Monte Carlo check."""

    def __init__(self, settings: MonteCarloSettings | None = None, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Monte Carlo check")
        settings = settings or MonteCarloSettings()
        self.distribution = QComboBox()
        self.distribution.addItems(["uniform", "normal"])
        self.distribution.setCurrentText(settings.distribution)
        self.distribution.setToolTip("uniform over each tolerance, or normal with ±3σ spanning it")
        self.samples = QSpinBox()
        self.samples.setRange(1, MAX_SAMPLES)
        self.samples.setSingleStep(10_000)
        self.samples.setGroupSeparatorShown(True)
        self.samples.setValue(settings.samples)
        self.seed = QSpinBox()
        self.seed.setRange(0, 2**31 - 1)
        self.seed.setValue(settings.seed or 0)
        self.fixed_seed = QCheckBox("repeatable (fixed seed)")
        self.fixed_seed.setChecked(settings.seed is not None)
        self.fixed_seed.toggled.connect(self.seed.setEnabled)
        self.seed.setEnabled(settings.seed is not None)
        standard = QDialogButtonBox.StandardButton
        buttons = QDialogButtonBox(standard.Ok | standard.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        form = QFormLayout(self)
        form.addRow("Distribution:", self.distribution)
        form.addRow("Samples per pose:", self.samples)
        form.addRow(self.fixed_seed, self.seed)
        form.addRow(buttons)

    def settings(self) -> MonteCarloSettings:
        seed = self.seed.value() if self.fixed_seed.isChecked() else None
        return MonteCarloSettings(self.distribution.currentText(),  # type: ignore[arg-type]
                                  self.samples.value(), seed)


def summary_text(result: MonteCarloStudy, angle_unit: str = "deg") -> str:
    """The result in a few lines: % outside with its 95 % interval, the largest distance, per pose;
    with an orientation limit the largest sampled angle too (in ``angle_unit``)."""
    low, high = result.outside_interval
    limit = result.angle_limit
    where = "outside r" if limit is None else "outside r or beyond the orientation limit"
    verdict = (f"no sample {where}" if result.outside == 0
               else f"{result.outside:,} of {result.samples:,} samples {where}")

    def angle(value: float | None) -> str:
        return units.value_text(value or 0.0, True, angle_unit, 4)

    requirement = f"r = {result.radius:g} mm" + ("" if limit is None else f", angle ≤ {angle(limit)}")
    lines = [
        f"Monte Carlo check of robot {result.robot} ({result.settings.distribution}, "
        f"{result.settings.samples:,} samples per pose, {len(result.poses)} poses, {requirement}):",
        f"{verdict}: {100 * result.outside_fraction:.4g} % outside "
        f"(95 % interval {100 * low:.3g} – {100 * high:.3g} %).",
        f"Largest sampled distance {result.max_distance:.6f} mm at pose {result.worst_pose + 1}.",
    ]
    if limit is not None:
        worst = max(range(len(result.poses)), key=lambda k: result.poses[k].max_angle or 0.0, default=0)
        lines.append(f"Largest sampled angle {angle(result.max_angle)} at pose {worst + 1} "
                     f"({result.outside_angle or 0:,} samples beyond {angle(limit)}).")
    lines += [
        "An estimate: the exact check (Run → Check, at 2 levels for the corners) proves a pass.",
        "",
        *(f"pose {k}: {p.outside:,} outside ({100 * p.outside_fraction:.3g} %), "
          f"max {p.max_distance:.6f} mm, mean {p.mean_distance:.6f} mm"
          + ("" if limit is None else f", max angle {angle(p.max_angle)}")
          for k, p in enumerate(result.poses, start=1)),
    ]
    return "\n".join(lines)


def show_result(parent: QWidget, result: MonteCarloStudy, angle_unit: str = "deg") -> QMessageBox:
    """Show the result in a window-modal box (not blocking); returns it."""
    box = QMessageBox(QMessageBox.Icon.Information, "Monte Carlo check", summary_text(result, angle_unit),
                      QMessageBox.StandardButton.Close, parent)
    box.setObjectName("monte_carlo_result")
    box.open()
    return box
