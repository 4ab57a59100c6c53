"""What the application sets for the whole process where it starts (:func:`configure_application`).

Process-wide settings belong here, at the one place the GUI starts
(:func:`robotol.app.gui.main_window.run_gui`), not in a module import or a
constructor that happens to run first (issue 23 item 6):

* the application's names and style, and Qt's own file and message dialogs instead of the
  desktop's native ones, so every dialog follows the window's palette (light or dark);
* the interpreter's GIL switch interval, :data:`GIL_SWITCH_INTERVAL_S`. Two kinds of
  thread work beside the GUI thread — the jobs (superqt workers in a ``QThreadPool``,
  :mod:`robotol.app.gui.workers`) and the one matplotlib render thread
  (:class:`robotol.app.gui.canvas.RenderThread`) — and a GUI slot waits up to the switch
  interval for the GIL that either holds. Python's default is 5 ms; 1 ms halves the stalls
  of a pose selection (median 33 -> 20 ms on xcb) and of a live check's delivery, at no
  measurable cost to the jobs (a thread is asked to switch only when another waits).
"""

from __future__ import annotations

import sys

from PySide6.QtCore import Qt
from PySide6.QtGui import QGuiApplication
from PySide6.QtWidgets import QApplication

#: The interpreter's GIL switch interval while the window runs, s (Python's default is 5 ms).
GIL_SWITCH_INTERVAL_S = 0.001


def configure_application(app: QApplication) -> None:
    """Name and style the application, use Qt's dialogs, lower the GIL switch interval (never raise it)."""
    app.setApplicationName("RoboTol")
    app.setOrganizationName("RoboTol")
    app.setStyle("Fusion")
    QApplication.setAttribute(Qt.ApplicationAttribute.AA_DontUseNativeDialogs, True)
    QGuiApplication.setApplicationDisplayName("RoboTol")
    sys.setswitchinterval(min(sys.getswitchinterval(), GIL_SWITCH_INTERVAL_S))
