"""The window's plumbing: result signals straight from the job controller (issue 23 item 4), the
render thread's object lifetimes (item 6), and settings that never reach the user's (issue 27 item 10)."""

from __future__ import annotations

import ast
import gc
import threading
import weakref
from pathlib import Path

from PySide6.QtCore import QObject
from PySide6.QtWidgets import QMessageBox, QWidget

from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.settings import AppSettings, use_settings_folder

ROOT = Path(__file__).resolve().parents[2]
RESULT_SIGNALS = ("sig_check_result_ready", "sig_allocation_ready", "sig_autofix_ready",
                  "sig_transfer_ready", "sig_delta_design_ready", "sig_workspace_ready",
                  "sig_accuracy_map_ready", "sig_export_ready")


def test_the_window_declares_no_result_signal_of_its_own_and_panels_hear_the_controller(qtbot):
    meta = MainWindow.staticMetaObject
    declared = {bytes(meta.method(i).name()).decode() for i in range(meta.methodOffset(), meta.methodCount())}
    assert not declared & set(RESULT_SIGNALS)  # no re-declared, relayed copy
    window = MainWindow("sample:robot-a", AppSettings())
    qtbot.addWidget(window)
    window.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    try:
        heard: list[object] = []
        window.sig_allocation_ready.connect(heard.append)  # the window's name for the same signal
        window.jobs.sig_allocation_ready.emit("allocation")
        assert heard == ["allocation"]
        # A panel is connected to the controller itself: its receivers count grows by the panel's.
        before = window.jobs.receivers("2sig_transfer_ready(PyObject)")
        window.transfer_panel.build()
        assert window.jobs.receivers("2sig_transfer_ready(PyObject)") == before + 1
    finally:
        window.live.shutdown()
        window.runner.shutdown()
        window.autosaver.stop()


def test_what_a_render_build_held_is_released_in_the_gui_thread(qtbot):
    """A build closure holding the last reference to a widget: the widget dies in the GUI thread."""
    from robotol.app.gui.canvas import MplCanvas, render_thread

    canvas = MplCanvas(toolbar=False)
    qtbot.addWidget(canvas)
    died_in: list[int] = []
    holder = QObject()  # stands for a panel whose bound method a build captured
    weakref.finalize(holder, lambda: died_in.append(threading.get_ident()))

    def build(figure, held=holder):
        figure.clear()
        figure.add_subplot().set_title(type(held).__name__)

    canvas.update_figure(build)
    del build, holder
    canvas.wait_idle()
    assert render_thread().ident != threading.get_ident()
    qtbot.waitUntil(lambda: bool(died_in), timeout=5_000)  # the idle signal makes the GUI thread drop it
    gc.collect()
    assert died_in == [threading.get_ident()]


def test_use_settings_folder_keeps_settings_and_recovery_copies_in_their_own_place(tmp_path):
    file_name = use_settings_folder(tmp_path)
    assert Path(file_name).is_relative_to(tmp_path)
    settings = AppSettings()
    settings.workspace_samples = 20_000
    settings.sync()
    assert Path(settings.file_name).is_relative_to(tmp_path)
    assert Path(settings.recovery_folder).is_relative_to(tmp_path)


def test_no_benchmark_or_script_builds_settings_before_choosing_their_place():
    """Every benchmark and screenshot script that makes an AppSettings first calls use_settings_folder."""
    checked = 0
    for path in sorted([*ROOT.glob("benchmarks/*.py"), *ROOT.glob("scripts/*.py")]):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        calls = [node for node in ast.walk(tree) if isinstance(node, ast.Call)]
        names = [(n.lineno, n.func.id if isinstance(n.func, ast.Name) else getattr(n.func, "attr", ""))
                 for n in calls]
        made = [line for line, name in names if name in ("AppSettings", "MainWindow")]
        if not made:
            continue
        checked += 1
        scoped = [line for line, name in names if name == "use_settings_folder"]
        assert scoped, f"{path.name} makes settings without use_settings_folder"
        main = next((n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "main"), None)
        if main is not None:  # in main, the place is chosen before any settings are made
            inside = [(line, name) for line, name in names if main.lineno <= line <= (main.end_lineno or 0)]
            first_made = min((line for line, name in inside if name in ("AppSettings", "MainWindow")),
                             default=None)
            first_scoped = min((line for line, name in inside if name == "use_settings_folder"), default=None)
            if first_made is not None:
                assert first_scoped is not None, f"{path.name}: main makes settings without a place"
                assert first_scoped < first_made, f"{path.name}: main makes settings before choosing a place"
    assert checked >= 2


def test_a_widget_is_a_qobject():  # guards the lifetime test's stand-in (a QObject like a panel)
    assert issubclass(QWidget, QObject)
