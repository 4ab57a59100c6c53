"""Qt tests run offscreen, and no test may leave a worker thread running."""

from __future__ import annotations

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import pytest  # noqa: E402
from PySide6.QtCore import QCoreApplication, QSettings, QThreadPool  # noqa: E402
from superqt.utils import WorkerBase  # noqa: E402

#: Time a finished worker's thread may still need to leave ``run()``, ms.
THREAD_EXIT_GRACE_MS = 1000


@pytest.fixture(autouse=True)
def _dangling_threads():
    """Fail a test that leaves a QThreadPool thread (a superqt worker) running."""
    yield
    pool = QThreadPool.globalInstance()
    finished = pool.waitForDone(THREAD_EXIT_GRACE_MS)
    app = QCoreApplication.instance()
    if app is not None:
        app.processEvents()  # deliver the queued "finished" bookkeeping of superqt
    if finished and not WorkerBase._worker_set:
        return
    running = pool.activeThreadCount()
    workers = list(WorkerBase._worker_set)
    for worker in workers:
        worker.quit()
    pool.waitForDone(10_000)
    WorkerBase._worker_set.clear()
    pytest.fail(f"test left {running} QThreadPool thread(s) running ({len(workers)} superqt workers)")


@pytest.fixture(autouse=True)
def _isolated_settings(tmp_path_factory):
    """QSettings and autosave copies of the tests go to a temporary folder, never to the user's
    (nor into the test's own ``tmp_path``, which tests list)."""
    folder = tmp_path_factory.mktemp("user")
    QSettings.setDefaultFormat(QSettings.Format.IniFormat)
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, str(folder / "settings"))
    from robotol.app.gui.settings import AppSettings

    settings = AppSettings()
    settings.recovery_folder = folder / "recovery"
    # The live verdict (on for users) would add checks to tests that count them; its own
    # tests (test_live_workbench.py) turn it on.
    settings.live_check = False


@pytest.fixture
def window(qtbot):
    """The main window on robot A, shown and active (a test file may define its own)."""
    from PySide6.QtWidgets import QMessageBox

    from robotol.app.gui.main_window import MainWindow
    from robotol.app.gui.settings import AppSettings

    win = MainWindow("sample:robot-a", AppSettings())
    qtbot.addWidget(win)
    win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    win.show()
    qtbot.waitExposed(win)
    win.activateWindow()
    yield win
    win.runner.shutdown()
