"""Similarity transfer: the working of serial paper Problems 1–3 and the family summary.

Shows ``TransferResult.working`` (a ``TransferWorking``) the way §VI.II–III write it out:
the similarity ratio k (Eq. 8) and accuracy ratio k_r (Eq. 9), the
intermediate robot (B of Problem 2, C of Problem 3 with r_C found by the exact
check, Table 10, and the r_C chosen), the common divisor m with i1 and i2
(Eqs. 13, 18), and every tolerance from the sample through the intermediate
robot to the target with the rule applied (Eqs. 11, 15–17, 20–21), then the
exact check of the result. For a ``FamilyResult`` a summary row per target
comes first; selecting one shows its working.

Run ``python -m robotol.app.gui.panels.transfer_panel`` for robot A's transfer to the
bundled family (robots B, B', B'' and D).
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QHBoxLayout, QLabel, QPushButton, QSplitter, QVBoxLayout, QWidget

from robotol.app.figures.draw import plot_grouped_bars
from robotol.app.gui.canvas import MplCanvas
from robotol.app.gui.panels import FAIL_STYLE, PASS_STYLE, fill_table, make_table, show_standalone
from robotol.app.gui.panels.stale_banner import add_banner
from robotol.core import units
from robotol.core.model import Tolerance, is_angular
from robotol.core.similarity.transfer import FamilyResult, TransferResult

if TYPE_CHECKING:
    from matplotlib.figure import Figure

PROBLEM_SECTIONS = {1: "Problem 1 (§IV.II, k = k_r)", 2: "Problem 2 (§IV.II, k ≠ k_r)",
                    3: "Problem 3 (§V, same structure, not similar)"}


def _number(value: object, digits: int = 6) -> str | tuple[str, float]:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return "—" if value is None else str(value)
    return (f"{value:.{digits}g}", value)


def working_rows(result: TransferResult) -> list[list[object]]:
    """(quantity, value, where from) rows of one transfer's working, in the paper's order."""
    w = result.working
    rows: list[list[object]] = [
        ["problem", PROBLEM_SECTIONS.get(w.problem, str(w.problem)), ""],
        ["sample robot", f"{w.sample}, r = {w.sample_radius} mm", ""],
        ["target robot", f"{w.target}, r = {w.target_radius} mm", ""],
        ["similar", "yes" if w.similar else "no", f"all length ratios equal within "
                                                  f"{100 * w.rtol:g} %"],
        ["k", _number(w.k), "dimensional similarity ratio, Eq. 8"],
        ["k_r", _number(w.kr), "accuracy ratio r_sample / r_target, Eq. 9"],
    ]
    if w.ratios:
        rows.append(["length ratios", ", ".join(f"{p} {v:.5g}" for p, v in w.ratios.items()),
                     "sample / target, per length"])
    inter = w.intermediate
    if inter is not None:
        name = inter.name
        search = inter.radius_search
        if search is not None:
            rows.append([f"r_{name} found", _number(search.found),
                         f"largest distance of robot {name} over the survey poses "
                         f"({search.levels} levels), Table 10"])
            rows.append([f"r_{name} chosen", _number(search.chosen),
                         f"rounded up to a multiple of {search.step} mm"])
        else:
            rows.append([f"r_{name}", _number(inter.radius),
                         f"intermediate robot {name} = r_sample / k (Problem 1)"])
    if w.m is not None:
        eq = "Eq. 18" if w.problem == 3 else "Eq. 13"
        from_name = inter.name if inter is not None else "B"
        rows += [
            ["m", _number(w.m), f"common divisor of the two radii, {eq}"],
            ["i1", _number(w.i1), f"r_{from_name} / m"],
            ["i2", _number(w.i2), "r_target / m"],
        ]
    rows.append(["scale factor", _number(w.factor),
                 "i2 / i1" if w.m is not None else "1 / k on lengths (Eq. 11)"])
    rows.append(["joint tolerances", w.joint_rule,
                 "scaled when the accuracy tightens, else kept (§VI.II.II case 2)"])
    first = w.first_approximation.check
    rows.append(["first approximation", f"{'pass' if first.passed else 'FAIL'}, largest "
                 f"distance {first.max_distance:.6f} mm", "exact check of the scaled tolerances"])
    fix = w.autofix
    rows.append(["auto-fix", "applied" if fix.applied else
                 ("needed" if fix.needed else "not needed"), ""])
    check = result.check
    rows.append(["verdict", w.verdict,
                 f"exact check, {check.levels} levels, largest distance "
                 f"{check.max_distance:.6f} mm"])
    rows.append(["cost", _number(w.cost), w.cost_model])
    if w.failing_poses:
        rows.append(["failing poses", ", ".join(map(str, w.failing_poses)), ""])
    return rows


def tolerance_rows(result: TransferResult, angle_unit: str = "deg") -> tuple[list[str], list[list[object]]]:
    """Headers and one row per parameter: sample → intermediate → first approximation → final.

    Tolerances show in mm or in ``angle_unit``; the last column names each row's unit.
    """
    w = result.working
    sample = w.sample_tolerances
    inter = w.intermediate
    inter_tol = inter.tolerances if inter is not None else {}
    inter_rule = {r.parameter: r.rule for r in inter.rows} if inter is not None else {}
    first = w.first_approximation.tolerances
    rule = {r.parameter: r.rule for r in w.rows}
    final = result.tolerances
    pids = list(final) + [p for p in first if p not in final]
    headers = ["parameter", "sample"]
    if inter is not None and inter_tol:
        headers += [f"robot {inter.name}", f"rule ({inter.name})"]
    headers += ["first approximation", "rule", "final", "changed by auto-fix", "unit"]
    rows = []
    for pid in pids:
        angular = is_angular(result.study.robot, pid)

        def text(tolerance: Tolerance | None, angular: bool = angular) -> str:
            if tolerance is None:
                return "—"
            return units.tolerance_text(tolerance.lower, tolerance.upper, angular, angle_unit)

        row: list[object] = [pid, text(sample.get(pid))]
        if inter_tol:
            row += [text(inter_tol.get(pid)), inter_rule.get(pid, "")]
        f = first.get(pid)
        g = final.get(pid)
        row += [text(f), rule.get(pid, ""), text(g),
                "yes" if f is not None and g is not None and (
                    abs(f.lower - g.lower) > 1e-15 or abs(f.upper - g.upper) > 1e-15) else "",
                units.unit_symbol(angular, angle_unit)]
        rows.append(row)
    return headers, rows


class TransferPanel(QWidget):
    """The working of a similarity transfer, or of a family of them."""

    sig_rerun_requested = Signal()
    """The result is out of date and the user asks for it again."""
    sig_apply_requested = Signal(str)
    """Put the tolerances transferred to this target robot (by name) into the project."""
    sig_apply_all_requested = Signal()
    """Put the tolerances transferred to every target robot into the project (one undo step)."""

    def __init__(self, parent: QWidget | None = None) -> None:
        QWidget.__init__(self, parent)
        self.summary = QLabel("No transfer yet.")
        self.summary.setWordWrap(True)
        self.family_title = QLabel("Family: one row per target robot (select one to see its working)")
        self.family_title.setWordWrap(True)
        self.family = make_table()
        self.working = make_table()
        self.tolerances = make_table()
        self.canvas = MplCanvas(figsize=(6.0, 3.5))
        self._robots: list[TransferResult] = []
        self._shown: TransferResult | None = None
        self._angle_unit = "deg"

        family_box = QWidget()
        family_layout = QVBoxLayout(family_box)
        family_layout.setContentsMargins(0, 0, 0, 0)
        family_bar = QHBoxLayout()
        family_bar.addWidget(self.family_title, 1)
        self.apply_all = QPushButton("Apply to all targets")
        self.apply_all.setObjectName("apply_all_targets")
        self.apply_all.setToolTip("Put every target robot's transferred tolerances into the project "
                                  "(one undo step)")
        self.apply_all.clicked.connect(self.sig_apply_all_requested)
        family_bar.addWidget(self.apply_all)
        family_layout.addLayout(family_bar)
        family_layout.addWidget(self.family)
        self.family_box = family_box

        def titled(title: str, widget: QWidget) -> QWidget:
            box = QWidget()
            box_layout = QVBoxLayout(box)
            box_layout.setContentsMargins(0, 0, 0, 0)
            box_layout.addWidget(QLabel(title))
            box_layout.addWidget(widget)
            return box

        upper = QSplitter(Qt.Orientation.Horizontal)
        upper.addWidget(titled("Working", self.working))
        upper.addWidget(self.canvas)
        upper.setSizes([800, 700])
        main = QSplitter(Qt.Orientation.Vertical)
        main.addWidget(family_box)
        main.addWidget(upper)
        main.addWidget(titled("Tolerances: sample → intermediate → target", self.tolerances))
        main.setSizes([215, 390, 295])  # room for a family of four without scrolling
        layout = QVBoxLayout(self)
        layout.addWidget(self.summary)
        layout.addWidget(main, 1)
        self.banner = add_banner(layout, "Re-run transfer", "Apply to the target robot")
        self.banner.dims(main, self.summary)
        self.banner.sig_rerun_requested.connect(self.sig_rerun_requested)
        self.banner.sig_apply_requested.connect(self._on_apply)
        self._shown = None
        self.family.itemSelectionChanged.connect(self._on_family_selection)
        family_box.setVisible(False)

    # ---- Public API

    def set_angle_unit(self, unit: str) -> None:
        """Show angular tolerances in ``"deg"`` or ``"rad"`` (the project's unit)."""
        units.check_angle_unit(unit)
        if unit != self._angle_unit:
            self._angle_unit = unit
            if self._shown is not None:
                fill_table(self.tolerances, *tolerance_rows(self._shown, unit))

    def set_transfer(self, result: TransferResult | FamilyResult) -> None:
        """Show a ``TransferResult`` or a ``FamilyResult``."""
        self.banner.set_has_result(True)
        if isinstance(result, FamilyResult):
            self._robots = list(result.results)
            rows = [[  # one verdict column: "pass", "pass after auto-fix" or "FAIL"
                row.get("robot", ""), _number(row.get("radius")), _number(row.get("problem")),
                _number(row.get("k")), _number(row.get("kr")),
                str(row.get("verdict", "")) or ("pass" if row.get("passed") else "FAIL"),
                (f"{row['max_distance']:.6f}", row["max_distance"]) if "max_distance" in row else "",
                _number(row.get("cost")),
            ] for row in result.summary]
            fill_table(self.family, ["robot", "r [mm]", "problem", "k", "k_r", "verdict",
                                     "max distance [mm]", "cost"], rows)
            self.family_box.setVisible(True)
            passed = result.passed
            self.summary.setText(
                f"{'PASS' if passed else 'FAIL'} — family of sample robot {result.sample}: "
                f"{sum(1 for r in self._robots if r.check.passed)} of {len(self._robots)} "
                "target robots pass the exact check.")
            self.summary.setStyleSheet(PASS_STYLE if passed else FAIL_STYLE)
            if self._robots:
                self.family.selectRow(0)
                self._show_robot(self._robots[0], update_summary=False)
        else:
            self._robots = []
            self.family_box.setVisible(False)
            self._show_robot(result, update_summary=True)

    def set_stale(self, stale: bool) -> None:
        """Mark the result out of date (the project no longer matches its inputs)."""
        self.banner.set_stale(stale)

    @property
    def shown_target(self) -> TransferResult | None:
        """The target robot's transfer shown (the selected row of a family)."""
        return self._shown

    def clear(self) -> None:
        """Show nothing."""
        self.banner.set_has_result(False)
        self._shown = None
        self._robots = []
        self._shown = None
        self.summary.setText("No transfer yet.")
        self.summary.setStyleSheet("")
        for table in (self.family, self.working, self.tolerances):
            fill_table(table, [], [])
        self.family_box.setVisible(False)
        self.canvas.update_figure(lambda figure: figure.clear())

    # ---- Private API

    def _on_family_selection(self) -> None:
        rows = {index.row() for index in self.family.selectionModel().selectedRows()}
        if len(rows) == 1 and rows <= set(range(len(self._robots))):
            self._show_robot(self._robots[rows.pop()], update_summary=False)

    def _on_apply(self) -> None:
        if self._shown is not None:
            self.sig_apply_requested.emit(self._shown.name)

    def _show_robot(self, result: TransferResult, *, update_summary: bool) -> None:
        self._shown = result
        self.banner.apply.setText(f"Apply to {result.name}")
        w = result.working
        check = result.check
        if update_summary:
            passed = check.passed
            self.summary.setText(
                f"{'PASS' if passed else 'FAIL'} — {PROBLEM_SECTIONS.get(w.problem, '')}: "
                f"{w.sample} → {result.name} "
                f"(r = {result.study.radius:g} mm): {w.verdict}, largest "
                f"distance {check.max_distance:.6f} mm.")
            self.summary.setStyleSheet(PASS_STYLE if passed else FAIL_STYLE)
        fill_table(self.working, ["quantity", "value", "from"], working_rows(result))
        self._shown = result
        headers, rows = tolerance_rows(result, self._angle_unit)
        fill_table(self.tolerances, headers, rows)
        self._draw(result)

    def _draw(self, result: TransferResult) -> None:
        check = result.check
        labels = [str(k) for k in range(1, len(check.poses) + 1)]
        series = {f"{result.name}: final": [p.max_distance for p in check.poses]}
        limits = {f"r = {check.radius:g} mm": check.radius}
        inter = result.working.intermediate
        search = None if inter is None else inter.radius_search
        if inter is not None and search is not None and len(search.per_pose) == len(labels):
            series = {f"robot {inter.name} ({search.levels} levels)": list(search.per_pose), **series}
            limits[f"r_{inter.name} chosen = {search.chosen:g} mm"] = search.chosen
        title = f"{result.name}: exact check per survey pose"

        def build(figure: Figure) -> None:  # in the render thread
            figure.clear()
            plot_grouped_bars(figure.add_subplot(), labels, series, limits=limits,
                              ylabel="largest distance [mm]", xlabel="survey pose", title=title)

        self.canvas.update_figure(build)


# ---- Stand-alone demo


def sample_family() -> FamilyResult:
    """Robot A's tolerances transferred to the bundled family (real ``robotol.core.similarity.transfer``)."""
    from robotol.core.io.project import load_sample
    from robotol.core.similarity.transfer import transfer_family

    return transfer_family(load_sample("robot-a").main, load_sample("robot-family").studies)


def sample_transfer(target: str = "robot-d") -> TransferResult:
    """Robot A's tolerances transferred to one bundled target (default robot D, Problem 3)."""
    from robotol.core.io.project import load_sample
    from robotol.core.similarity.transfer import transfer

    return transfer(load_sample("robot-a").main, load_sample(target).main)


def main() -> int:
    """Show robot A's transfer to the bundled family."""
    def build() -> TransferPanel:
        panel = TransferPanel()
        panel.set_transfer(sample_family())
        return panel

    return show_standalone(build, "similarity transfer from robot A")


if __name__ == "__main__":
    sys.exit(main())
