"""Render each result panel offscreen with real results and save PNGs to docs/screenshots/panels/.

Usage: ``python scripts/panel_screenshots.py [OUT_DIR]``. Every panel is filled
by its module's own sample function (real core computations, nothing stubbed).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from PySide6.QtWidgets import QApplication, QWidget  # noqa: E402


def _settle(app: QApplication, widget: QWidget) -> None:
    """Let ``widget`` lay out, then wait for its plots' render thread and show their images."""
    from robotol.app.gui.canvas import MplCanvas

    for _ in range(5):
        app.processEvents()
    for canvas in widget.findChildren(MplCanvas):
        if canvas.isVisible():
            canvas.wait_idle()
    for _ in range(5):
        app.processEvents()


def _results(tolerances: str) -> Callable[[], QWidget]:
    def build() -> QWidget:
        from robotol.app.gui.panels.results_panel import ResultsPanel, sample_result

        panel = ResultsPanel()
        panel.set_check_result(*sample_result(tolerances))
        return panel
    return build


def _allocation() -> QWidget:
    from robotol.app.gui.panels.allocation_panel import AllocationPanel, sample_allocation

    study, result = sample_allocation()
    panel = AllocationPanel()
    panel.set_allocation(result, before=study.robot.tolerances(), study=study)
    return panel


def _autofix(tab: int) -> Callable[[], QWidget]:
    def build() -> QWidget:
        from robotol.app.gui.panels.allocation_panel import AllocationPanel, sample_autofix

        study, result = sample_autofix()
        panel = AllocationPanel()
        panel.set_autofix(result, study=study)
        panel.plots.setCurrentIndex(tab)
        return panel
    return build


def _transfer_d() -> QWidget:
    from robotol.app.gui.panels.transfer_panel import TransferPanel, sample_transfer

    panel = TransferPanel()
    panel.set_transfer(sample_transfer("robot-d"))
    return panel


def _family() -> QWidget:
    from robotol.app.gui.panels.transfer_panel import TransferPanel, sample_family

    panel = TransferPanel()
    panel.set_transfer(sample_family())
    return panel


def _delta() -> QWidget:
    from robotol.app.gui.panels.delta_results_panel import DeltaResultsPanel, sample_design

    panel = DeltaResultsPanel()
    panel.set_design(sample_design())
    return panel


SHOTS: dict[str, tuple[Callable[[], QWidget], tuple[int, int]]] = {
    "results-robot-a.png": (_results("table-2"), (1600, 1000)),
    "results-robot-a-vi-iv.png": (_results("vi-iv"), (1600, 1000)),
    "allocation-robot-a.png": (_allocation, (1500, 900)),
    "autofix-vi-iv-bars.png": (_autofix(0), (1500, 900)),
    "autofix-vi-iv-steps.png": (_autofix(1), (1500, 900)),
    "transfer-robot-d.png": (_transfer_d, (1500, 950)),
    "transfer-family.png": (_family, (1500, 950)),
    "delta-design.png": (_delta, (1500, 950)),
}


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0]) if args else ROOT / "docs" / "screenshots" / "panels"
    out.mkdir(parents=True, exist_ok=True)
    app = QApplication.instance() or QApplication([])
    for name, (build, (width, height)) in SHOTS.items():
        widget = build()
        widget.resize(width, height)
        widget.show()
        _settle(app, widget)
        path = out / name
        if not widget.grab().save(str(path)):
            print(f"could not write {path}", file=sys.stderr)
            return 1
        print(path)
        widget.close()
        widget.deleteLater()
        app.processEvents()
    return 0


if __name__ == "__main__":
    sys.exit(main())
