"""Open the main window offscreen on each bundled sample and save a PNG of every tab.

Usage: ``python scripts/screenshots.py [OUT_DIR] [--sample NAME ...] [--tab TAB ...] [--sizes]``
(default ``docs/screenshots``, every sample, every tab; ``--sample robot-a --tab
Workspace`` redoes one picture and runs only the job that tab needs; ``--tab
Welcome`` takes only the start page, ``welcome.png``, which plain ``robotol`` shows,
with two recent projects listed).
The result tabs are filled by running the real jobs through the window's
worker (check, workspace verification, allocation, auto-fix, family transfer,
delta design), exactly as a user would from the Run menu. Files:
``<sample>-<tab>.png``, plus the robot sheet in the dark palette and at a small
window size (when every tab is taken). ``--sizes`` adds every tab at each of
:data:`SCREEN_SIZES` (``<sample>-<tab>-1024x700.png``, …), and for robot A also
in the dark palette (``…-1024x700-dark.png``): the screens the window must fit; at
1024×700 a panel's other plot tabs are taken too (``robot-a-results-distances-1024x700.png``).
``--dark`` takes the dark ones of every sample (to look at them; the README shows robot A's).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from PySide6.QtCore import QEventLoop, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication, QMessageBox, QTabWidget  # noqa: E402

SIZE = (1280, 800)
SMALL = (1024, 640)
#: The screens the window must fit: a small laptop and a large monitor (``--sizes``).
SCREEN_SIZES = ((1024, 700), (1600, 1000))
JOB_TIMEOUT_MS = 120_000


def _settle(app: QApplication, rounds: int = 6) -> None:
    """Let the window lay out, then wait for every shown plot's render thread and show its image."""
    from robotol.app.gui.canvas import MplCanvas

    for _ in range(rounds):
        app.processEvents()
    loop = QEventLoop()  # a pose view may still be prepared in the worker
    QTimer.singleShot(1500, loop.quit)
    loop.exec()
    for widget in app.allWidgets():
        if isinstance(widget, MplCanvas) and widget.isVisible():
            widget.wait_idle()
    for _ in range(rounds):
        app.processEvents()


def _wait(signal, failed, timeout_ms: int = JOB_TIMEOUT_MS) -> bool:
    """Run the event loop until ``signal`` (True) or ``failed`` fires or the timeout passes (False)."""
    loop = QEventLoop()
    fired = []
    signal.connect(lambda *args: (fired.append(True), loop.quit()))
    failed.connect(lambda *args: loop.quit())
    QTimer.singleShot(timeout_ms, loop.quit)
    loop.exec()
    return bool(fired)


def _slug(text: str) -> str:
    return "".join(ch if ch.isalnum() else "-" for ch in text.lower()).strip("-")


def _grab_tabs(app: QApplication, window, prefix: str, out: Path, tabs: set[str] | None = None,
               *, suffix: str = "", plots: bool = False) -> list[Path]:
    saved = []
    for index in range(window.tabs.count()):
        if not window.tabs.isTabVisible(index):
            continue
        if tabs is not None and window.tabs.tabText(index) not in tabs:
            continue
        window.tabs.setCurrentIndex(index)
        _settle(app)
        tab = _slug(window.tabs.tabText(index))
        path = out / f"{prefix}-{tab}{'-' + suffix if suffix else ''}.png"
        window.grab().save(str(path))
        saved.append(path)
        if plots:
            saved += _grab_plot_tabs(app, window, window.tabs.widget(index), f"{prefix}-{tab}", out, suffix)
    return saved


def _grab_plot_tabs(app: QApplication, window, tab, prefix: str, out: Path, suffix: str) -> list[Path]:
    """The panel's other plot tabs (Distances, Contributions, …), one picture each; the first restored."""
    plots = getattr(getattr(tab, "panel", None), "plots", None)
    if not isinstance(plots, QTabWidget) or plots.count() < 2:
        return []
    saved, shown = [], plots.currentIndex()
    for k in range(plots.count()):
        if k == shown:
            continue
        plots.setCurrentIndex(k)
        _settle(app)
        path = out / f"{prefix}-{_slug(plots.tabText(k))}{'-' + suffix if suffix else ''}.png"
        window.grab().save(str(path))
        saved.append(path)
    plots.setCurrentIndex(shown)
    _settle(app)
    return saved


def _grab_sizes(app: QApplication, window, name: str, out: Path, tabs: set[str] | None,
                dark: bool) -> list[Path]:
    """Every tab at each of SCREEN_SIZES (and in the dark palette if ``dark``); the size restored."""
    saved = []
    for palette in ((False, True) if dark else (False,)):
        if palette:
            window.action_dark.trigger()
        for width, height in SCREEN_SIZES:
            window.resize(width, height)
            _settle(app)
            suffix = f"{width}x{height}" + ("-dark" if palette else "")
            saved += _grab_tabs(app, window, name, out, tabs, suffix=suffix,
                                plots=(width, height) == SCREEN_SIZES[0])
        if palette:
            window.action_dark.trigger()
    window.resize(*SIZE)
    _settle(app)
    return saved


def _run(window, action, signal, what: str) -> None:
    if not action.isEnabled():
        return
    action.trigger()
    if not window.runner.busy:
        print(f"  {what}: not run ({window.last_error})")
        return
    if not _wait(signal, window.runner.sig_job_failed):
        window.cancel_job()
        print(f"  {what}: no result ({window.last_error or 'timed out'})")


def _grab_welcome(app: QApplication, out: Path, scratch: Path) -> Path:
    """The start page of ``robotol`` without a project, with two recent projects listed."""
    from robotol.app.gui.main_window import MainWindow
    from robotol.app.gui.settings import AppSettings
    from robotol.core.io.project import load_sample, save_project

    settings = AppSettings()
    for sample, file_name in (("puma560", "puma560-cell-3.robotol.json"),
                              ("robot-a", "robot-a-tightened.robotol.json")):
        path = scratch / "projects" / file_name
        path.parent.mkdir(parents=True, exist_ok=True)
        save_project(load_sample(sample), path)
        settings.add_recent_file(str(path))
    print("welcome")
    window = MainWindow(None, settings)
    window.resize(*SIZE)
    window.show()
    _settle(app)
    path = out / "welcome.png"
    window.grab().save(str(path))
    window.close()
    window.deleteLater()
    _settle(app)
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", type=Path, default=ROOT / "docs" / "screenshots")
    parser.add_argument("--sample", action="append", help="only this sample (repeatable)")
    parser.add_argument("--tab", action="append", help="only this tab, e.g. Workspace (repeatable)")
    parser.add_argument("--sizes", action="store_true",
                        help="also every tab at 1024x700 and 1600x1000 (robot A also dark)")
    parser.add_argument("--dark", action="store_true",
                        help="with --sizes, every sample also in the dark palette")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    tabs = set(args.tab) if args.tab else None

    def wanted(tab: str) -> bool:
        return tabs is None or tab in tabs
    # Keep the user's own settings (recent files, geometry) and recovery copies untouched.
    scratch = Path(tempfile.mkdtemp())

    from robotol.app.gui.main_window import MainWindow
    from robotol.app.gui.settings import AppSettings, use_settings_folder
    from robotol.core.io.project import sample_names

    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setStyle("Fusion")
    use_settings_folder(scratch)
    saved: list[Path] = []
    if wanted("Welcome"):
        saved.append(_grab_welcome(app, out, scratch))
    only_welcome = tabs is not None and not (tabs - {"Welcome"})
    for name in sample_names():
        if only_welcome or (args.sample and name not in args.sample):
            continue
        print(f"sample:{name}")
        window = MainWindow(f"sample:{name}", AppSettings())
        window.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
        window.resize(*SIZE)
        window.show()
        _settle(app)
        project = window.document.project
        if project.studies:
            if name == "robot-a" and (wanted("Family") or wanted("Transfer")):
                window.add_robots_from("sample:robot-family")
                window.document.undo_stack.clear()
            if wanted("Results"):
                _run(window, window.action_check, window.sig_check_result_ready, "check")
            if name == "robot-a" and wanted("Workspace"):
                # The default 100,000 screened poses, the map of q2 × q3 at the worst pose found.
                _run(window, window.action_workspace, window.sig_accuracy_map_ready, "workspace")
            if (project.main.robot.tolerances() or name == "robot-a") and wanted("Allocation"):
                _run(window, window.action_allocate, window.sig_allocation_ready, "allocate")
                if name == "robot-a":  # both results: the allocation stays beside the auto-fix
                    _run(window, window.action_autofix, window.sig_autofix_ready, "auto-fix")
            if name == "robot-a" and wanted("Monte Carlo"):
                from robotol.core.serial.monte_carlo_study import MonteCarloSettings

                window.run_monte_carlo(MonteCarloSettings(samples=100_000, seed=0))
                if not _wait(window.jobs.sig_monte_carlo_ready, window.runner.sig_job_failed):
                    print(f"  Monte Carlo: no result ({window.last_error or 'timed out'})")
            if len(window.document.project.studies) > 1 and wanted("Transfer"):
                _run(window, window.action_transfer, window.sig_transfer_ready, "transfer")
        if project.delta is not None and wanted("Delta design"):
            _run(window, window.action_delta, window.sig_delta_design_ready, "delta design")
        if window.error_box is not None:
            window.error_box.close()
        saved += _grab_tabs(app, window, name, out, tabs)
        if args.sizes:
            saved += _grab_sizes(app, window, name, out, tabs, dark=args.dark or name == "robot-a")
        if name == "robot-a" and tabs is None:
            window.show_tab("Robot")
            window.action_split.trigger()
            _settle(app)
            saved.append(out / "robot-a-robot-split-tolerances.png")
            window.grab().save(str(saved[-1]))
            window.action_split.trigger()
            window.action_dark.trigger()
            _settle(app)
            for tab in ("Robot", "Results"):
                window.show_tab(tab)
                _settle(app)
                saved.append(out / f"robot-a-{tab.lower()}-dark.png")
                window.grab().save(str(saved[-1]))
            window.action_dark.trigger()
            window.resize(*SMALL)
            window.show_tab("Robot")
            _settle(app)
            saved.append(out / "robot-a-robot-small.png")
            window.grab().save(str(saved[-1]))
        window.runner.shutdown()
        window.close()
        window.deleteLater()
        _settle(app)
    for path in saved:
        print(path.relative_to(ROOT) if path.is_relative_to(ROOT) else path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
