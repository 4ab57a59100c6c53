"""The window's status bar: the job's progress and Cancel, the invalid-cell count and the verdict chip.

A status message never lies under the chip: while one shows, the chip's text is elided so the
message fits beside it (issue 27 item 3).
"""

from __future__ import annotations

from PySide6.QtWidgets import QLabel, QProgressBar, QPushButton

from robotol.app.gui.host import WindowHost
from robotol.app.gui.live_check import LiveVerdictBanner

__all__ = ["MIN_CHIP_PX", "StatusBarMixin"]

#: Narrowest the verdict chip's text gets while a status message needs the room (its verdict word
#: and value, e.g. "FAIL 2.57…"), px.
MIN_CHIP_PX = 90


class StatusBarMixin(WindowHost):
    """Builds the status bar's permanent widgets (the window calls :meth:`_build_status_bar`)."""

    def _build_status_bar(self) -> None:
        status = self.statusBar()
        self.progress_bar = QProgressBar(status)
        self.progress_bar.setObjectName("job_progress")
        self.progress_bar.setRange(0, 100)
        self.progress_bar.setMaximumWidth(220)
        self.progress_bar.setTextVisible(True)
        self.progress_bar.hide()
        self.cancel_button = QPushButton("Cancel", status)
        self.cancel_button.setObjectName("cancel_job")
        self.cancel_button.setToolTip("Stop the running job (Esc)")
        self.cancel_button.clicked.connect(self.cancel_job)
        self.cancel_button.hide()
        self.job_label = QLabel("", status)
        self.invalid_label = QLabel("", status)
        self.invalid_label.setObjectName("invalid_cells")
        self.invalid_label.setStyleSheet("color: #b00020; font-weight: bold;")
        self.invalid_label.hide()
        status.addPermanentWidget(self.invalid_label)
        self.live_banner = LiveVerdictBanner(status)
        self.live_banner.hide()
        status.addPermanentWidget(self.live_banner)
        status.addPermanentWidget(self.job_label)
        status.addPermanentWidget(self.progress_bar)
        status.addPermanentWidget(self.cancel_button)
        status.messageChanged.connect(self._make_room_for_message)

    def _make_room_for_message(self, message: str) -> None:
        """A status message never lies under the verdict chip: while one shows, the chip's text is
        elided (to no less than :data:`MIN_CHIP_PX`) so the message fits beside it; the whole
        message is also the status bar's tooltip."""
        status = self.statusBar()
        status.setToolTip(message)
        if not message:
            self.live_banner.set_room(None)
            return
        others = sum(w.sizeHint().width() + 4 for w in (self.invalid_label, self.job_label, self.progress_bar,
                                                         self.cancel_button, self.live_banner.corners,
                                                         self.live_banner.monte_carlo) if w.isVisible())
        chip_padding = self.live_banner.label.sizeHint().width() - self.live_banner.label.fontMetrics() \
            .horizontalAdvance(self.live_banner.label.text())
        needed = status.fontMetrics().horizontalAdvance(message)
        # QStatusBar draws a message from x = 6 to 2 px left of the first visible permanent widget,
        # and keeps 12 px at the right; each permanent widget is laid out with a few px of spacing.
        room = status.width() - 6 - 12 - 8 - others - chip_padding - needed - 8
        self.live_banner.set_room(max(room, MIN_CHIP_PX))
