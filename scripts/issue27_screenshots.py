"""The out-of-date Allocation tab and the family transfer at 1024x700, light and dark (issue 27).

Usage: ``python scripts/issue27_screenshots.py [OUT_DIR]`` (offscreen; settings in a scratch
folder, never the user's). The other tabs come from ``scripts/screenshots.py --sizes``.
"""

from __future__ import annotations

import os
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from PySide6.QtCore import QEventLoop, Qt, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication, QMessageBox  # noqa: E402

JOB_TIMEOUT_MS = 180_000


def _settle(app: QApplication, window) -> None:
    from robotol.app.gui.canvas import MplCanvas

    for _ in range(8):
        app.processEvents()
    for canvas in window.findChildren(MplCanvas):
        if canvas.isVisible():
            canvas.wait_idle()
    for _ in range(8):
        app.processEvents()


def _wait(signal) -> None:
    loop = QEventLoop()
    signal.connect(lambda *args: loop.quit())
    QTimer.singleShot(JOB_TIMEOUT_MS, loop.quit)
    loop.exec()


def _window(name: str, dark: bool):
    from robotol.app.gui.main_window import MainWindow
    from robotol.app.gui.settings import AppSettings

    window = MainWindow(f"sample:{name}", AppSettings())
    window.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    window.resize(1024, 700)
    window.show()
    if dark:
        window.action_dark.trigger()
    return window


def _close(window) -> None:
    window.live.shutdown()
    window.runner.shutdown()
    window.autosaver.stop()
    window.close()


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0]) if args else ROOT / "docs" / "screenshots"
    out.mkdir(parents=True, exist_ok=True)
    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setStyle("Fusion")
    from robotol.app.gui.settings import use_settings_folder
    from robotol.core.model import CheckSettings

    use_settings_folder(tempfile.mkdtemp())
    for dark in (False, True):
        suffix = "-dark" if dark else ""
        window = _window("robot-a", dark)
        window.action_allocate.trigger()
        _wait(window.sig_allocation_ready)
        window.show_tab("Results")  # the tab shown before: it must not show through
        _settle(app, window)
        window.show_tab("Allocation")
        model = window.dh_model
        column = next(c for c in range(model.columnCount())
                      if model.headerData(c, Qt.Orientation.Horizontal).split(" [")[0] == "±d")
        model.setData(model.index(0, column), "0.3", Qt.ItemDataRole.EditRole)  # the result goes stale
        _settle(app, window)
        window.grab().save(str(out / f"robot-a-allocation-stale-1024x700{suffix}.png"))
        _close(window)

        window = _window("robot-family", dark)
        project = window.document.project
        window.document.apply(replace(project, check=CheckSettings(
            levels=2, max_combinations=project.check.max_combinations)), "corners")
        window.ask_transfer_sample = lambda first, offered: True
        window.action_transfer.trigger()
        _wait(window.sig_transfer_ready)
        _settle(app, window)
        window.grab().save(str(out / f"robot-family-transfer-1024x700{suffix}.png"))
        _close(window)
        if dark:
            app.setPalette(app.style().standardPalette())
    return 0


if __name__ == "__main__":
    sys.exit(main())
