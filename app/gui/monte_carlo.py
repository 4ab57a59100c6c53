"""Run → Monte Carlo…: the dialog of its settings, the text of its result, and its place in the window.

The job is :func:`robotol.core.serial.monte_carlo_study.monte_carlo_study` in the window's
worker (:meth:`robotol.app.gui.jobs.JobController.run_monte_carlo`); it answers where
the exact check is over its combination budget, as an estimate with its
confidence interval rather than a proof. The result is shown in the Monte Carlo tab
(:class:`~robotol.app.gui.panels.monte_carlo_panel.MonteCarloPanel`);
:class:`MonteCarloHolder` keeps the study it was computed from, marks the tab out of
date when the project no longer matches, and stores it with the project
(kind ``"monte-carlo"`` of :mod:`robotol.core.io.stored_results`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFormLayout,
    QSpinBox,
    QWidget,
)

from robotol.core import units
from robotol.core.io.stored_results import StoredResult, monte_carlo_inputs_hash
from robotol.core.model import RobotStudy
from robotol.core.serial.monte_carlo_study import (
    MonteCarloSettings,
    MonteCarloStudy,
    monte_carlo_study_from_dict,
)

if TYPE_CHECKING:
    from robotol.app.gui.main_window import MainWindow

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
    from robotol.app.gui.panels.monte_carlo_panel import outside_text

    limit = result.angle_limit
    bound = outside_text(result.outside, result.samples, result.outside_interval, result.outside_upper_bound)
    where = "outside r" if limit is None else "outside r or beyond the orientation limit"
    verdict = (f"no sample {where}" if result.outside == 0
               else f"{result.outside:,} of {result.samples:,} samples {where}")

    def angle(value: float | None) -> str:
        return units.value_text(value or 0.0, True, angle_unit, 4)

    requirement = f"r = {result.radius:g} mm" + ("" if limit is None else f", angle ≤ {angle(limit)}")
    lines = [
        f"Monte Carlo check of robot {result.robot} ({result.settings.distribution}, "
        f"{result.settings.samples:,} samples per pose, {len(result.poses)} poses, {requirement}):",
        f"{verdict}: {bound}.",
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


class MonteCarloHolder:
    """The window's Monte Carlo estimate: the study it sampled, its staleness, storing and restoring."""

    KIND = "monte-carlo"

    def __init__(self, window: MainWindow) -> None:
        self._window = window
        self.result: MonteCarloStudy | None = None
        #: The study the shown result sampled (None for a restored, out-of-date one).
        self.study: RobotStudy | None = None
        self._inputs = ""
        self._running: RobotStudy | None = None

    def connect(self) -> None:
        """Connect to the window's jobs, document and Monte Carlo tab (once the window is built)."""
        window = self._window
        window.jobs.sig_monte_carlo_ready.connect(self.show)
        window.document.sig_project_changed.connect(lambda project: self.update_staleness())
        window.sig_results_cleared.connect(self.clear)
        window.sig_angle_unit_changed.connect(lambda unit: self._show_view())
        window.monte_carlo_panel.call_when_built(self._on_panel_built)

    def started(self, study: RobotStudy | None) -> None:
        """A Monte Carlo job of ``study`` starts (its result will be of that study)."""
        self._running = study

    def show(self, result: MonteCarloStudy) -> None:
        """A finished check: shown current in its tab."""
        study = self._running
        self.result, self.study = result, study
        self._inputs = "" if study is None else monte_carlo_inputs_hash(study, result.to_dict()["settings"])
        self._window.monte_carlo_panel.build()
        self._show_view()
        self.update_staleness()
        self._window.show_tab("Monte Carlo")

    def stale(self) -> bool:
        """True when the project no longer holds the study the shown result sampled."""
        if self.result is None:
            return False
        if self.study is None:
            return True
        current = next((s for s in self._window.document.project.studies
                        if s.robot.name == self.study.robot.name), None)
        return current != self.study

    def update_staleness(self) -> None:
        """Mark the tab out of date, or current again (after an undo), as the project now stands."""
        panel = self._window.monte_carlo_panel.panel
        if panel is not None:
            panel.set_stale(self.stale())

    def clear(self) -> None:
        """Another project: nothing held, the tab empty."""
        self.result, self.study, self._inputs = None, None, ""
        self._show_view()

    def stored(self) -> list[StoredResult]:
        """The shown result as the project file stores it (with the hash of the inputs it sampled)."""
        if self.result is None or not self._inputs:
            return []
        return [StoredResult(self.KIND, self.result.robot, self._inputs, self.result.to_dict())]

    def restore(self, stored: Sequence[StoredResult]) -> None:
        """Show the Monte Carlo result a project file held, current or out of date."""
        project = self._window.document.project
        for item in stored:
            if item.kind != self.KIND:
                continue
            study = next((s for s in project.studies if s.robot.name == item.robot), None)
            if study is None:
                continue
            self.result = monte_carlo_study_from_dict(item.result)
            self.study = study if item.is_current(project) else None
            self._inputs = item.inputs
            self._window.monte_carlo_panel.build()
            self._show_view()
            self.update_staleness()

    def rerun(self) -> None:
        """Re-run with the settings of the shown result."""
        settings = self.result.settings if self.result is not None else None
        self._window.run_monte_carlo(settings)

    # ---- Private API

    def _on_panel_built(self, panel: QWidget) -> None:
        panel.sig_rerun_requested.connect(self.rerun)  # type: ignore[attr-defined]
        self._show_view()

    def _show_view(self) -> None:
        from robotol.app.gui.panels.monte_carlo_panel import view_of_monte_carlo

        panel = self._window.monte_carlo_panel.panel
        if panel is None:
            return
        if self.result is None:
            panel.clear()
            return
        panel.set_result(view_of_monte_carlo(self.result, self._window.angle_unit))
        panel.set_stale(self.stale())
