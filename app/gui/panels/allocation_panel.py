"""Allocation and auto-fix results: the tolerances, the table of steps and their plots.

* :meth:`AllocationPanel.set_allocation` — the first allocation of
  ``robotol.core.allocation.first_allocation.allocate`` (serial paper §III.II, Eqs. 3–4): each group's GRG
  solve, its exact check alone, and the combined exact check;
* :meth:`AllocationPanel.set_autofix` — the auto-fix of
  ``robotol.core.allocation.first_allocation.autofix`` (Eq. 7, Fig. 2, §VI.IV): one row per exact re-check.

Each is a result of its own (:class:`ToleranceResultView`, one tab each in
:class:`AllocationPanel`): an auto-fix never replaces the allocation. Both show
the tolerance intervals as bars titled by what they hold (lengths in mm,
angles in the project's unit, :meth:`AllocationPanel.set_angle_unit`), and the
largest distance per step (auto-fix) or per survey pose (allocation) against r.

Run ``python -m robotol.app.gui.panels.allocation_panel`` for robot A's allocation and the
auto-fix of the §VI.IV tolerances.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Mapping
from functools import partial, wraps
from typing import TYPE_CHECKING, Any, TypeVar, cast

import numpy as np
from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QLabel, QSplitter, QTabWidget, QVBoxLayout, QWidget

from robotol.app.figures.draw import plot_grouped_bars, plot_tolerance_bars
from robotol.app.gui.canvas import MplCanvas
from robotol.app.gui.panels import FAIL_STYLE, PASS_STYLE, fill_table, make_table, show_standalone
from robotol.app.gui.panels.stale_banner import add_banner
from robotol.core import units
from robotol.core.model import RobotStudy, SerialRobot, Tolerance, is_angular
from robotol.core.workspace.scope import survey_phrase

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from robotol.core.allocation.first_allocation import AllocationResult, AutofixResult
    from robotol.core.io.documents import ResultLike


def _document(result: ResultLike) -> dict[str, Any]:
    return dict(result) if isinstance(result, Mapping) else result.to_dict()


def _intervals(tolerances: Mapping[str, Any]) -> dict[str, tuple[float, float]]:
    out = {}
    for pid, tol in tolerances.items():
        out[pid] = (tol.lower, tol.upper) if isinstance(tol, Tolerance) else (float(tol[0]), float(tol[1]))
    return out


_Show = TypeVar("_Show", bound=Callable[..., None])


def _or_cannot_show(show: _Show) -> _Show:
    """``show``, but a result it cannot read clears the view and says why instead of raising."""
    @wraps(show)
    def guarded(view: ToleranceResultView, *args: Any, **kwargs: Any) -> None:
        try:
            show(view, *args, **kwargs)
        except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
            view.clear()
            reason = f"no {exc}" if isinstance(exc, KeyError) else str(exc)
            view.summary.setText(f"This stored result cannot be shown ({reason[:200]}); "
                                 "run the allocation again.")
    return cast(_Show, guarded)


class ToleranceResultView(QWidget):
    """One tolerance result — a first allocation or an auto-fix — with its own tables and charts.

    Each result has a view of its own (:class:`AllocationPanel` holds two), so an auto-fix
    never replaces the allocation it started from, and a chart never shows the other
    result while its own renders (issue 27 item 5).
    """

    def __init__(self, empty_text: str, parent: QWidget | None = None) -> None:
        QWidget.__init__(self, parent)
        self.empty_text = empty_text
        self.summary = QLabel(empty_text)
        self.summary.setWordWrap(True)
        self.tolerances = make_table()
        self.steps = make_table()
        self.steps_title = QLabel("Steps")
        self.steps_title.setWordWrap(True)  # its long text must not widen the window
        self.bars_canvas = MplCanvas(figsize=(6.0, 4.0))
        self.steps_canvas = MplCanvas(figsize=(6.0, 3.0))
        self._angle_unit = "deg"
        self.has_result = False

        left = QSplitter(Qt.Orientation.Vertical)
        box = QWidget()
        box_layout = QVBoxLayout(box)
        box_layout.setContentsMargins(0, 0, 0, 0)
        box_layout.addWidget(QLabel("Tolerances"))
        box_layout.addWidget(self.tolerances)
        left.addWidget(box)
        steps_box = QWidget()
        steps_layout = QVBoxLayout(steps_box)
        steps_layout.setContentsMargins(0, 0, 0, 0)
        steps_layout.addWidget(self.steps_title)
        steps_layout.addWidget(self.steps)
        left.addWidget(steps_box)
        plots = QTabWidget()
        plots.addTab(self.bars_canvas, "Tolerances")
        plots.addTab(self.steps_canvas, "Largest distance")
        self.plots = plots
        main = QSplitter(Qt.Orientation.Horizontal)
        main.addWidget(left)
        main.addWidget(plots)
        main.setSizes([800, 700])
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.summary)
        layout.addWidget(main, 1)

    # ---- Public API

    @_or_cannot_show
    def set_allocation(self, result: ResultLike, *, before: Mapping[str, Any] | None = None,
                       study: RobotStudy | None = None) -> None:
        """Show a ``robotol.core.allocation.first_allocation.AllocationResult`` (or its ``to_dict()``).

        Parameters
        ----------
        result : AllocationResult or dict
        before : mapping of param id to Tolerance or (lower, upper), optional
            The tolerances before the allocation, drawn next to the new ones.
        study : RobotStudy, optional
            Supplies the nominal values and units (default: ``result.robot``).
        """
        doc = _document(result)
        self.has_result = True
        robot = study.robot if study is not None else getattr(result, "robot", None)
        check = doc["check"]
        after = _intervals(doc["tolerances"])
        before_iv = _intervals(before) if before is not None else None
        verdict = "PASS" if check["passed"] else "FAIL"
        self.summary.setText(
            f"{verdict} {survey_phrase(len(check['poses']))} — first allocation of robot "
            f"{check['robot']} (Eqs. 3–4): cost {doc['cost']:.4g}; "
            f"combined exact check {check['levels']} levels: largest distance "
            f"{check['max_distance']:.6f} mm, r = {check['radius']:g} mm.")
        self.summary.setStyleSheet(PASS_STYLE if check["passed"] else FAIL_STYLE)
        self._fill_tolerances(robot, after, before_iv, doc)
        rows = []
        for name, group in doc.get("groups", {}).items():
            solver = group["solver"]
            rows.append([  # the answers first: they stay in view at 1024 px
                f"{name} group", (f"{group['share']:.4f}", group["share"]),
                (f"{group['max_distance']:.6f}", group["max_distance"]),
                "", "pass" if group["max_distance"] <= group["share"] else "FAIL",
                f"GRG {'converged' if solver['success'] else 'FAILED'}, {solver['nit']} iterations",
                ", ".join(group["parameters"]), (f"{group['factor']:.4f}", group["factor"]),
                "; ".join([*(f"{p}: {r}" for p, r in group.get("rounding", {}).items()),
                           *group.get("notes", [])]),
            ])
        outside = sum(p["outside"] for p in check["poses"])
        rows.append(["combined", (f"{check['radius']:.4f}", check["radius"]),
                     (f"{check['max_distance']:.6f}", check["max_distance"]),
                     (f"{outside:,}", outside), "pass" if check["passed"] else "FAIL",
                     "exact check of both groups", ", ".join(check["parameters"]), "", ""])
        self.steps_title.setText("Steps of the allocation (each group alone against its share of r, "
                                 "then both together against r)")
        fill_table(self.steps, ["step", "limit [mm]", "max distance [mm]", "outside", "pass", "action",
                                "changed parameters", "scale factor", "notes"], rows)
        self._draw_bars(robot, before_iv, after, ("before", "allocated"),
                        "Allocated tolerances" if before_iv is None else "Before / after allocation")
        poses = check["poses"]
        self._draw_distances([str(k) for k in range(1, len(poses) + 1)],
                             {"max distance": [p["max_distance"] for p in poses]},
                             check["radius"], "survey pose",
                             "combined exact check: largest distance per pose")

    @_or_cannot_show
    def set_autofix(self, result: ResultLike, *, study: RobotStudy | None = None) -> None:
        """Show an ``AutofixResult`` (or its ``to_dict()``): one row per re-check."""
        doc = _document(result)
        self.has_result = True
        robot = study.robot if study is not None else getattr(result, "robot", None)
        check = doc["check"]
        steps = doc["steps"]
        after = _intervals(doc["tolerances"])
        before_iv = _intervals(steps[0]["tolerances"]) if steps else None
        verdict = "PASS" if doc["passed"] else "FAIL"
        self.summary.setText(
            f"{verdict} {survey_phrase(len(check['poses']))} — auto-fix of robot {check['robot']} "
            f"(Eq. 7): {doc.get('message', '')}; "
            f"{len(steps)} exact checks, cost {doc['cost_before']:.4g} → {doc['cost_after']:.4g}; "
            f"largest distance {check['max_distance']:.6f} mm, r = {check['radius']:g} mm.")
        self.summary.setStyleSheet(PASS_STYLE if doc["passed"] else FAIL_STYLE)
        self._fill_tolerances(robot, after, before_iv, doc)
        rows = [[  # the answers first: they stay in view at 1024 px
            (str(s["index"]), s["index"]), (f"{s['max_distance']:.6f}", s["max_distance"]),
            (f"{s['outside']:,}", s["outside"]), "pass" if s["passed"] else "FAIL",
            (f"{s['cost']:.4g}", s["cost"]) if isinstance(s.get("cost"), (int, float))
            and not math.isnan(s["cost"]) else "",
            s["action"], ", ".join(s["changed"]) or "—", s.get("note", ""),
        ] for s in steps]
        self.steps_title.setText("Steps of the auto-fix (each an exact re-check at every survey pose)")
        fill_table(self.steps, ["step", "max distance [mm]", "outside", "pass", "cost", "action",
                                "changed parameters", "note"], rows)
        self._draw_bars(robot, before_iv, after, ("start", "auto-fixed"),
                        "Auto-fixed tolerances" if before_iv is None else "Before / after auto-fix")
        self._draw_distances([str(s["index"]) for s in steps],
                             {"max distance": [s["max_distance"] for s in steps]},
                             check["radius"], "auto-fix step", "largest distance per step")

    def clear(self) -> None:
        """Show nothing."""
        self.has_result = False
        self.summary.setText(self.empty_text)
        self.summary.setStyleSheet("")
        for table in (self.tolerances, self.steps):
            fill_table(table, [], [])
        for canvas in (self.bars_canvas, self.steps_canvas):
            canvas.update_figure(lambda figure: figure.clear())

    # ---- Private API

    def _fill_tolerances(self, robot: SerialRobot | None, after: dict[str, tuple[float, float]],
                         before: dict[str, tuple[float, float]] | None, doc: dict[str, Any]) -> None:
        groups = {pid: name for name, g in doc.get("groups", {}).items() for pid in g["parameters"]}
        rounding = {pid: r for g in doc.get("groups", {}).values()
                    for pid, r in g.get("rounding", {}).items()}
        pids = list(after) + [p for p in (before or {}) if p not in after]
        unit = self._angle_unit
        rows = []
        for pid in pids:
            angular = _is_angular(robot, pid)
            nominal: str | tuple[str, float]
            if robot is None or pid.startswith("q"):
                nominal = "pose" if pid.startswith("q") else ""
            else:
                value = robot.nominal(pid)
                nominal = (units.number(units.to_shown(value, angular, unit), units.NOMINAL_DIGITS), value)
            lo, hi = after.get(pid, (0.0, 0.0))
            row = [pid, groups.get(pid, "joint" if pid.startswith("q") else "link"), nominal,
                   units.unit_symbol(angular, unit)]
            if before is not None:
                b = before.get(pid, (0.0, 0.0))
                row.append((units.tolerance_text(*b, angular, unit), b[1] - b[0]))
            row += [(units.tolerance_text(lo, hi, angular, unit), hi - lo),
                    (units.deviation_text(lo, angular, unit), lo),
                    (units.deviation_text(hi, angular, unit), hi),
                    units.rounding_text(rounding[pid], hi, angular, unit) if pid in rounding else ""]
            rows.append(row)
        headers = ["parameter", "group", "nominal", "unit"]
        if before is not None:
            headers.append("before")
        headers += ["after", "lower", "upper", "rounding"]
        fill_table(self.tolerances, headers, rows)

    def _draw_bars(self, robot: SerialRobot | None, before: dict[str, tuple[float, float]] | None,
                   after: dict[str, tuple[float, float]], labels: tuple[str, str], title: str) -> None:
        pids = list(after)

        symbol = units.angle_symbol(self._angle_unit)
        scale = units.to_shown(1.0, True, self._angle_unit)
        groups = [([p for p in pids if not _is_angular(robot, p)], units.MILLIMETRE, 1.0, "lengths"),
                  ([p for p in pids if _is_angular(robot, p)], symbol, scale, "angles")]
        groups = [g for g in groups if g[0]]
        charts = [(names, unit, np.array([after[p] for p in names]) * factor,
                   None if before is None else np.array([before.get(p, (0.0, 0.0)) for p in names]) * factor,
                   f"{title}: {what}" if k == 0 else what)
                  for k, (names, unit, factor, what) in enumerate(groups)]

        def build(figure: Figure) -> None:  # in the render thread
            figure.clear()
            for k, (names, unit, a, b, chart_title) in enumerate(charts):
                plot_tolerance_bars(figure.add_subplot(len(charts), 1, k + 1), b, a, names, unit=unit,
                                    labels=labels, title=chart_title)

        self.bars_canvas.update_figure(build)

    def _draw_distances(self, labels: list[str], series: dict[str, list[float]], radius: float,
                        xlabel: str, title: str) -> None:
        def build(figure: Figure) -> None:  # in the render thread
            figure.clear()
            plot_grouped_bars(figure.add_subplot(), labels, series, limits={f"r = {radius:g} mm": radius},
                              ylabel="largest distance [mm]", xlabel=xlabel, title=title)

        self.steps_canvas.update_figure(build)


class AllocationPanel(QWidget):
    """The Allocation tab: the first allocation and the auto-fix, two results side by side in tabs.

    Both stay: an auto-fix no longer replaces the allocation it started from. The
    result computed last is selected, named in the Apply button, and the one the
    banner's staleness and Apply refer to (the job controller's "last tolerances").
    """

    sig_rerun_requested = Signal()
    """The result is out of date and the user asks for it again."""
    sig_apply_requested = Signal()
    """Put the shown tolerances into the project."""

    ALLOCATION_TAB, AUTOFIX_TAB = "First allocation", "Auto-fix"

    def __init__(self, parent: QWidget | None = None) -> None:
        QWidget.__init__(self, parent)
        self.allocation_view = ToleranceResultView("No allocation yet (Run → Allocate).")
        self.autofix_view = ToleranceResultView("No auto-fix yet (Run → Auto-fix).")
        self.results = QTabWidget()
        self.results.setObjectName("tolerance_results")
        self.results.addTab(self.allocation_view, self.ALLOCATION_TAB)
        self.results.addTab(self.autofix_view, self.AUTOFIX_TAB)
        self._latest: ToleranceResultView = self.allocation_view
        self._angle_unit = "deg"
        self._redraw: dict[int, Callable[[], None]] = {}
        layout = QVBoxLayout(self)
        layout.addWidget(self.results, 1)
        self.banner = add_banner(layout, "Re-run", "Apply allocated tolerances")
        self.banner.dims(self.results)
        self.banner.sig_rerun_requested.connect(self.sig_rerun_requested)
        self.banner.sig_apply_requested.connect(self.sig_apply_requested)

    # ---- Public API

    @property
    def latest(self) -> ToleranceResultView:
        """The view of the result computed last (the one Apply puts into the project)."""
        return self._latest

    # The latest result's parts, by the names the panel had when it showed one result.
    summary = property(lambda self: self._latest.summary)
    tolerances = property(lambda self: self._latest.tolerances)
    steps = property(lambda self: self._latest.steps)
    steps_title = property(lambda self: self._latest.steps_title)
    bars_canvas = property(lambda self: self._latest.bars_canvas)
    steps_canvas = property(lambda self: self._latest.steps_canvas)
    plots = property(lambda self: self._latest.plots)

    def set_angle_unit(self, unit: str) -> None:
        """Show angles in ``"deg"`` or ``"rad"`` (the project's unit); redraws what is shown."""
        units.check_angle_unit(unit)
        if unit != self._angle_unit:
            self._angle_unit = unit
            for view in (self.allocation_view, self.autofix_view):
                view._angle_unit = unit
            for redraw in list(self._redraw.values()):
                redraw()

    def set_allocation(self, result: Any, *, before: Mapping[str, Any] | None = None,
                       study: RobotStudy | None = None) -> None:
        """Show a first allocation (see :meth:`ToleranceResultView.set_allocation`) in its own tab."""
        self._redraw[0] = partial(self.allocation_view.set_allocation, result, before=before, study=study)
        self.allocation_view._angle_unit = self._angle_unit
        self.allocation_view.set_allocation(result, before=before, study=study)
        self._became_latest(self.allocation_view, "Apply allocated tolerances")

    def set_autofix(self, result: Any, *, study: RobotStudy | None = None) -> None:
        """Show an auto-fix (see :meth:`ToleranceResultView.set_autofix`) in its own tab."""
        self._redraw[1] = partial(self.autofix_view.set_autofix, result, study=study)
        self.autofix_view._angle_unit = self._angle_unit
        self.autofix_view.set_autofix(result, study=study)
        self._became_latest(self.autofix_view, "Apply auto-fixed tolerances")

    def set_stale(self, stale: bool) -> None:
        """Mark the result out of date (the project no longer matches its inputs)."""
        self.banner.set_stale(stale)

    def clear(self) -> None:
        """Show nothing."""
        self.banner.set_has_result(False)
        for view in (self.allocation_view, self.autofix_view):
            view.clear()
        self._redraw.clear()
        self._latest = self.allocation_view
        self._name_tabs()

    # ---- Private API

    def _became_latest(self, view: ToleranceResultView, apply_text: str) -> None:
        self._latest = view
        self.banner.set_has_result(True)
        self.banner.apply.setText(apply_text)
        self._name_tabs()
        self.results.setCurrentWidget(view)

    def _name_tabs(self) -> None:
        """The tab of the result computed first says "earlier" once the other one is newer."""
        for index, (view, name) in enumerate(((self.allocation_view, self.ALLOCATION_TAB),
                                              (self.autofix_view, self.AUTOFIX_TAB))):
            earlier = view.has_result and view is not self._latest
            self.results.setTabText(index, f"{name} (earlier)" if earlier else name)
            self.results.setTabToolTip(index, "Computed before the other result; Apply puts in the "
                                       "newer one" if earlier else "")


def _is_angular(robot: SerialRobot | None, pid: str) -> bool:
    if robot is not None:
        return is_angular(robot, pid)
    return pid.startswith(("q", "theta", "alpha", "beta"))


# ---- Stand-alone demo


def sample_allocation() -> tuple[RobotStudy, AllocationResult]:
    """Robot A's study and its first allocation (real ``allocation.first_allocation.allocate``)."""
    from robotol.core.allocation.first_allocation import allocate
    from robotol.core.io.project import load_sample

    project = load_sample("robot-a")
    return project.main, allocate(project.main, project.allocation)


def sample_autofix(poses: int | None = None) -> tuple[RobotStudy, AutofixResult]:
    """The auto-fix of robot A with the §VI.IV tolerances (optionally on its first ``poses`` poses)."""
    from dataclasses import replace

    from robotol.app.gui.panels.results_panel import VI_IV_HALF_WIDTHS
    from robotol.core.allocation.first_allocation import autofix
    from robotol.core.io.project import load_sample

    project = load_sample("robot-a")
    study = project.main
    study = study.with_robot(study.robot.with_tolerances(
        {pid: Tolerance.symmetric(h) for pid, h in VI_IV_HALF_WIDTHS.items()}))
    if poses is not None:
        study = replace(study, poses=study.poses[:poses])
    return study, autofix(study, project.allocation)


def main() -> int:
    """Show robot A's allocation and the §VI.IV auto-fix side by side."""
    def build() -> QTabWidget:
        study, allocation = sample_allocation()
        first = AllocationPanel()
        first.set_allocation(allocation, before=study.robot.tolerances(), study=study)
        fixed_study, fixed = sample_autofix()
        second = AllocationPanel()
        second.set_autofix(fixed, study=fixed_study)
        window = QTabWidget()
        window.addTab(first, "allocation")
        window.addTab(second, "auto-fix")
        return window

    return show_standalone(build, "allocation and auto-fix of robot A", (1500, 900))


if __name__ == "__main__":
    sys.exit(main())
