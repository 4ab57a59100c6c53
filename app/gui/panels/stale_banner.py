"""The "out of date" banner of a result panel, its Re-run and Apply buttons, the dimming, and
drawing a hidden plot only once it is shown.

A result panel shows a result computed from some inputs (a robot study, the
settings). When the project no longer matches them the window calls the
panel's ``set_stale(True)``: :class:`ResultBanner` then says so with a Re-run
button, the panel's content is dimmed (a :class:`QGraphicsOpacityEffect`),
and its Apply button is disabled.
"""

from __future__ import annotations

from PySide6.QtCore import Signal
from PySide6.QtWidgets import (
    QBoxLayout,
    QGraphicsOpacityEffect,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QWidget,
)

#: Opacity of the content of an out-of-date result.
STALE_OPACITY = 0.35
STALE_TEXT = "Out of date — the robot changed since this result"
STALE_STYLE = "background: #ffe8a3; color: black; padding: 3px 6px; font-weight: bold;"


class ResultBanner(QWidget):
    """A strip over a result: "Out of date … Re-run" when stale, and an optional Apply button."""

    sig_rerun_requested = Signal()
    sig_apply_requested = Signal()

    def __init__(self, rerun_text: str, apply_text: str | None = None,
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("result_banner")
        self.label = QLabel(STALE_TEXT, self)
        self.label.setObjectName("stale_label")
        self.label.setStyleSheet(STALE_STYLE)
        self.rerun = QPushButton(rerun_text, self)
        self.rerun.setObjectName("rerun")
        self.rerun.clicked.connect(self.sig_rerun_requested)
        self.apply = QPushButton(apply_text or "Apply", self)
        self.apply.setObjectName("apply_result")
        self.apply.setToolTip("Put this result's tolerances into the project (one undo step)")
        self.apply.clicked.connect(self.sig_apply_requested)
        self._has_apply = apply_text is not None
        self.apply.setVisible(self._has_apply)
        self.apply.setEnabled(False)
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.label, 1)
        layout.addWidget(self.rerun)
        layout.addStretch(0)
        layout.addWidget(self.apply)
        self._stale = False
        self._has_result = False
        self._content: list[QWidget] = []
        self._update()

    # ---- Public API

    @property
    def stale(self) -> bool:
        return self._stale

    def dims(self, *widgets: QWidget) -> None:
        """Dim ``widgets`` while the result is out of date."""
        self._content.extend(widgets)
        self._update()

    def set_has_result(self, has_result: bool) -> None:
        """A (fresh) result is shown, or none: no longer stale either way."""
        self._has_result = bool(has_result)
        self._stale = False
        self._update()

    def set_stale(self, stale: bool) -> None:
        self._stale = bool(stale) and self._has_result
        self._update()

    # ---- Private API

    def _update(self) -> None:
        stale = self._stale
        self.label.setVisible(stale)
        self.rerun.setVisible(stale)
        self.apply.setEnabled(self._has_result and not stale)
        self.setVisible(stale or self._has_apply)
        for widget in self._content:
            if stale:
                effect = QGraphicsOpacityEffect(widget)
                effect.setOpacity(STALE_OPACITY)
                widget.setGraphicsEffect(effect)
            else:
                widget.setGraphicsEffect(None)  # type: ignore[arg-type]


def add_banner(layout: QBoxLayout, rerun_text: str, apply_text: str | None = None) -> ResultBanner:
    """A :class:`ResultBanner` at the top of ``layout``."""
    banner = ResultBanner(rerun_text, apply_text)
    layout.insertWidget(0, banner)
    return banner


def draw_when_visible(canvas: QWidget) -> None:
    """Render ``canvas`` (a :class:`~robotol.app.gui.canvas.MplCanvas`) in the render thread.

    A hidden tab's figure is rendered only once it is shown (the canvas waits by itself).
    """
    canvas.draw_idle()  # type: ignore[attr-defined]


def keep_layout_between_resizes(canvas: QWidget) -> None:
    """Lay ``canvas``'s figure out (constrained layout) on its first render and after a resize only.

    The layout is about half of a render; a plot whose artists are updated in
    place (the Results tab's, pose after pose) keeps the positions it had.
    """
    canvas.set_relayout_on_resize(True)  # type: ignore[attr-defined]
