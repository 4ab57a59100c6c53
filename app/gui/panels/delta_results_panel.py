"""Delta-robot tolerance design: the seven tolerances, σ and f per pose, and Fig. 8 as bars.

Shows the outcome of ``robotol.core.delta.design_tolerances`` (parallel paper Eqs.
20–21) checked by ``robotol.core.delta.check_design``: each tolerance t_i with its
C_Pd and its share of f² at the most loaded pose, the standard deviations
(σx, σy, σz) of both σ models (the centroid of Eq. 19 and the closed loop) and
f = |σ| at every survey pose against f_max — the check's governing model (the
closed loop by default) decides pass/FAIL and is named; the other is labelled
"not used for the verdict" with its ratio to the governing f — and as bars the designed widths
(the paper's Fig. 8), their shares, and f per pose.

The panel reads the JSON document of ``robotol delta-design --json``; a design
result object is turned into that document by :func:`design_document`.

Run ``python -m robotol.app.gui.panels.delta_results_panel`` for the bundled delta robot.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping
from functools import partial
from typing import TYPE_CHECKING, Any

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QLabel, QSplitter, QVBoxLayout, QWidget

from robotol.app.figures.draw import mark_comparison, plot_grouped_bars
from robotol.app.gui.canvas import MplCanvas
from robotol.app.gui.panels import FAIL_STYLE, PASS_STYLE, fill_table, make_table, show_standalone
from robotol.app.gui.panels.stale_banner import add_banner
from robotol.core.delta.design import MODEL_LABELS

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from robotol.core.delta import DeltaDesignResult
    from robotol.core.io.documents import ResultLike

#: Short names of the seven tolerances t1…t7 (parallel paper Table 2) for axis labels.
ITEM_SYMBOLS = {"radial_axis": "t1", "radial_bearing": "t2", "thrust_bearing": "t3", "ball": "t4",
                "socket": "t5", "link1_length": "t6", "link2_length": "t7"}


def design_document(result: ResultLike) -> dict[str, Any]:
    """The ``robotol delta-design --json`` document of a design result.

    Parameters
    ----------
    result : mapping or ``robotol.core.delta.DeltaDesignResult``
        A mapping is taken as the document itself; a result gives its ``to_dict()``.
    """
    if isinstance(result, Mapping):
        return dict(result)
    return dict(result.to_dict())


class DeltaResultsPanel(QWidget):
    """A delta robot's designed tolerances and their σ check."""

    sig_rerun_requested = Signal()
    """The result is out of date and the user asks for it again."""
    sig_apply_requested = Signal()
    """Put the designed tolerances into the project's delta robot."""

    def __init__(self, parent: QWidget | None = None) -> None:
        QWidget.__init__(self, parent)
        self.summary = QLabel("No delta design yet.")
        self.summary.setWordWrap(True)
        self.tolerances = make_table()
        self.poses = make_table()
        self.canvas = MplCanvas(figsize=(6.0, 7.0))

        def titled(title: str, widget: QWidget) -> QWidget:
            box = QWidget()
            box_layout = QVBoxLayout(box)
            box_layout.setContentsMargins(0, 0, 0, 0)
            box_layout.addWidget(QLabel(title))
            box_layout.addWidget(widget)
            return box

        left = QSplitter(Qt.Orientation.Vertical)
        left.addWidget(titled("Tolerances (Eq. 20 optimum)", self.tolerances))
        left.addWidget(titled("Standard deviations of the end-effector per survey pose (Eqs. 19, 21)",
                              self.poses))
        left.setSizes([300, 500])
        main = QSplitter(Qt.Orientation.Horizontal)
        main.addWidget(left)
        main.addWidget(self.canvas)
        main.setSizes([950, 550])  # the tables' key columns fit 1024 px; the bars need less
        layout = QVBoxLayout(self)
        layout.addWidget(self.summary)
        layout.addWidget(main, 1)
        self.banner = add_banner(layout, "Re-run design", "Apply designed tolerances")
        self.banner.dims(main, self.summary)
        self.banner.sig_rerun_requested.connect(self.sig_rerun_requested)
        self.banner.sig_apply_requested.connect(self.sig_apply_requested)

    # ---- Public API

    def set_stale(self, stale: bool) -> None:
        """Mark the result out of date (the project no longer matches its inputs)."""
        self.banner.set_stale(stale)

    def set_design(self, result: ResultLike) -> None:
        """Show a delta design (a ``DeltaDesignResult``, an object with ``to_dict()``, or the CLI JSON)."""
        doc = design_document(result)
        self.banner.set_has_result(True)
        check = doc["check"]
        items = list(doc["tolerances"])
        shares = doc.get("shares", {})
        share_pose = shares.get("pose")
        active_poses = {a["index"] for a in doc.get("active", {}).get("poses", [])}
        bounds = doc.get("active", {}).get("bounds", {})
        solver = doc.get("solver", {})
        passed = bool(check["passed"])
        model = check.get("governing_model", check.get("model", doc.get("model", "")))
        f_key = "closed_loop" if model == "closed_loop" else "centroid"
        other_key = "centroid" if f_key == "closed_loop" else "closed_loop"
        worst = max((p["f"][f_key] for p in check["poses"]), default=float("nan"))
        other_max = max((p["f"][other_key] for p in check["poses"]), default=float("nan"))
        ratio = f", ratio {other_max / worst:.2f}" if worst > 0 else ""
        self.summary.setText(
            f"{'PASS' if passed else 'FAIL'} by the {MODEL_LABELS.get(model, model)} (governs) — "
            f"delta robot {doc.get('robot', '?')}: largest f = {worst:.6f} mm against "
            f"f_max = {check['f_max']:g} mm (Eq. 21) at the {len(check['poses'])} survey poses; "
            f"{MODEL_LABELS.get(other_key, other_key)} — not used for the verdict{ratio}. "
            f"Cost g = {doc['cost']:.4f} (Eq. 20); solver {solver.get('name', '?')} "
            f"{'converged' if solver.get('success') else 'did NOT converge'} in "
            f"{solver.get('iterations', '?')} iterations; binding at pose(s) "
            f"{', '.join(str(i + 1) for i in sorted(active_poses)) or 'none'}.")
        self.summary.setStyleSheet(PASS_STYLE if passed else FAIL_STYLE)

        rows = []
        for item in items:
            lo, hi = doc["tolerances"][item]
            width = doc.get("widths", {}).get(item, hi - lo)
            share = shares.get(item)
            rows.append([
                f"{ITEM_SYMBOLS.get(item, '')} {item}".strip(), (f"{width:.6f}", width),
                (f"{lo:+.6f}", lo), (f"{hi:+.6f}", hi),
                (f"{doc['c_pd'][item]:.4f}", doc["c_pd"][item]) if item in doc.get("c_pd", {}) else "",
                (f"{100 * share:.2f}", 100 * share) if share is not None else "",
                bounds.get(item, ""),
            ])
        share_header = (f"share of f² at pose {share_pose + 1} [%]" if share_pose is not None
                        else "share of f² [%]")
        fill_table(self.tolerances, ["tolerance", "t [mm]", "lower [mm]", "upper [mm]", "C_Pd",
                                     share_header, "at bound"], rows)

        # The verdict's columns first (f of both models, pass), the pose and its σ after: they fit 1024 px.
        pose_rows = []
        for k, pose in enumerate(check["poses"]):
            f_gov, f_other = pose["f"][f_key], pose["f"][other_key]
            ratio_k = f_other / f_gov if f_gov > 0 else float("nan")
            passed_k = pose.get("passed", f_gov <= check["f_max"] * (1 + 1e-9))
            row: list[object] = [str(k + 1),
                              (f"{pose['f']['centroid']:.6f}", pose["f"]["centroid"]),
                              (f"{pose['f']['closed_loop']:.6f}", pose["f"]["closed_loop"]),
                              (f"{ratio_k:.2f}", ratio_k),
                              "pass" if passed_k else "FAIL",
                              "binding" if k in active_poses else ""]
            row += [(f"{v:.2f}", v) for v in pose["xyz"]]
            for model_name in ("centroid", "closed_loop"):
                row += [(f"{v:.6f}", v) for v in pose["sigma"][model_name]]
            pose_rows.append(row)
        fill_table(self.poses, ["pose", "f centroid [mm]", "f closed loop [mm]",
                                f"ratio {'Eq. 19' if other_key == 'centroid' else 'loop'} / governing",
                                f"pass ({'closed loop' if f_key == 'closed_loop' else 'Eq. 19'})",
                                "binding", "x [mm]", "y [mm]", "z [mm]",
                                "σx centroid [mm]", "σy centroid [mm]", "σz centroid [mm]",
                                "σx closed loop [mm]", "σy closed loop [mm]", "σz closed loop [mm]"],
                   pose_rows)
        self.poses.horizontalHeader().setStretchLastSection(False)
        self.poses.setToolTip(f"The {MODEL_LABELS.get(model, model)} decides pass/FAIL; the "
                              f"{MODEL_LABELS.get(other_key, other_key)} is not used for the verdict.")
        self._draw(doc, items, share_pose)

    def clear(self) -> None:
        self.banner.set_has_result(False)
        """Show nothing."""
        self.summary.setText("No delta design yet.")
        self.summary.setStyleSheet("")
        fill_table(self.tolerances, [], [])
        fill_table(self.poses, [], [])
        self.canvas.update_figure(lambda figure: figure.clear())

    # ---- Private API

    def _draw(self, doc: dict[str, Any], items: list[str], share_pose: int | None) -> None:
        self.canvas.update_figure(partial(_draw_design, doc, items, share_pose))


def _draw_design(doc: dict[str, Any], items: list[str], share_pose: int | None, figure: Figure) -> None:
    """The designed widths, their shares of f² and f per pose on ``figure`` (in the render thread)."""
    figure.clear()
    labels = [ITEM_SYMBOLS.get(item, item) for item in items]
    widths = [doc.get("widths", {}).get(i, doc["tolerances"][i][1] - doc["tolerances"][i][0])
              for i in items]
    widths_ax, shares_ax, f_ax = figure.subplots(3, 1)
    plot_grouped_bars(widths_ax, labels, {"designed width t": widths}, ylabel="t [mm]",
                      title="designed tolerances (Fig. 8)")
    shares = doc.get("shares", {})
    if all(i in shares for i in items):
        plot_grouped_bars(
            shares_ax, labels, {"share of f²": [100 * shares[i] for i in items]},
            ylabel="share [%]",
            title=f"each tolerance's share of f² at pose {share_pose + 1}" if share_pose is not None
            else "each tolerance's share of f²")
    else:
        shares_ax.set_visible(False)
    poses = doc["check"]["poses"]
    loop_governs = doc["check"].get("governing_model", doc["check"].get("model")) != "centroid"
    eq19 = "Eq. 19 estimate (not used for the verdict)" if loop_governs else "Eq. 19 (governs)"
    loop = "closed loop (governs)" if loop_governs else "closed loop (not used for the verdict)"
    governing, governing_key = (loop, "closed_loop") if loop_governs else (eq19, "centroid")
    other, other_key = (eq19, "centroid") if loop_governs else (loop, "closed_loop")
    # The governing model's f as bars against f_max (the verdict); the other model set apart as
    # hollow markers, a comparison and not a second answer (issue 27 item 7).
    bars = plot_grouped_bars(
        f_ax, [str(k + 1) for k in range(len(poses))], {governing: [p["f"][governing_key] for p in poses]},
        limits={f"f_max = {doc['check']['f_max']:g} mm": doc["check"]["f_max"]},
        ylabel="f = |σ| [mm]", xlabel="survey pose",
        title=f"f per pose (Eq. 21): {'closed loop' if loop_governs else 'Eq. 19'} governs")
    mark_comparison(bars, [p["f"][other_key] for p in poses], other)


# ---- Stand-alone demo


def sample_design() -> DeltaDesignResult:
    """The bundled delta robot's design (real ``robotol.core.delta.design_tolerances``)."""
    from robotol.core.delta import design_tolerances
    from robotol.core.io.project import load_sample

    project = load_sample("delta")
    assert project.delta is not None
    return design_tolerances(project.delta)


def main() -> int:
    """Show the bundled delta robot's design."""
    def build() -> DeltaResultsPanel:
        panel = DeltaResultsPanel()
        panel.set_design(sample_design())
        return panel

    return show_standalone(build, "delta robot tolerance design")


if __name__ == "__main__":
    sys.exit(main())
