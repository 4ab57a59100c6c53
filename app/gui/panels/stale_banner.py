"""The "out of date" banner of a result panel, its Re-run and Apply buttons, the dimming, and
drawing a hidden plot only once it is shown.

A result panel shows a result computed from some inputs (a robot study, the
settings). When the project no longer matches them the window calls the
panel's ``set_stale(True)``: :class:`ResultBanner` then says so with a Re-run
button, the panel's content is dimmed (a :class:`DimOverlay` over each content
widget paints the window colour at :data:`DIM_ALPHA` over the content's own
pixels), and its Apply button is disabled.

The dimming is an overlay, not a ``QGraphicsOpacityEffect``: an opacity effect
composites the content *over whatever the window's backing store last held*
under an opaque child (the figure images are ``WA_OpaquePaintEvent``), so the
previously shown tab showed through ("ghost images", issue 27 item 2). The
overlay paints over the content's own, freshly painted pixels only.
"""

from __future__ import annotations

from PySide6.QtCore import QEvent, QObject, Qt, Signal
from PySide6.QtGui import QColor, QPainter, QPaintEvent, QPalette
from PySide6.QtWidgets import (
    QBoxLayout,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QWidget,
)

#: Opacity of the content of an out-of-date result.
STALE_OPACITY = 0.35
#: Alpha (0-255) of the window colour the overlay paints over stale content.
DIM_ALPHA = round(255 * (1.0 - STALE_OPACITY))
STALE_TEXT = "Out of date — the robot changed since this result"
STALE_STYLE = "background: #ffe8a3; color: black; padding: 3px 6px; font-weight: bold;"


class DimOverlay(QWidget):
    """A child over ``target`` that paints the window colour at :data:`DIM_ALPHA`: the target dimmed.

    It follows the target's size, stays above the target's other children, and lets
    the mouse through (a stale result can still be scrolled and selected).
    """

    def __init__(self, target: QWidget) -> None:
        super().__init__(target)
        self.setObjectName("stale_dim")
        self.setAttribute(Qt.WidgetAttribute.WA_TransparentForMouseEvents)
        self.setAttribute(Qt.WidgetAttribute.WA_NoSystemBackground)
        self.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        target.installEventFilter(self)
        self.hide()

    def cover(self, on: bool) -> None:
        target = self.parentWidget()
        if target is not None:
            self.setGeometry(target.rect())
        self.setVisible(on)
        if on:
            self.raise_()

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:
        if watched is self.parentWidget() and event.type() in (QEvent.Type.Resize, QEvent.Type.ChildAdded):
            target = self.parentWidget()
            if target is not None:
                self.setGeometry(target.rect())
            if self.isVisible():
                self.raise_()
        return False

    def paintEvent(self, event: QPaintEvent) -> None:
        painter = QPainter(self)
        colour = QColor(self.palette().color(QPalette.ColorRole.Window))
        colour.setAlpha(DIM_ALPHA)
        painter.fillRect(self.rect(), colour)
        painter.end()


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
        self._content: list[DimOverlay] = []
        self._update()

    # ---- Public API

    @property
    def stale(self) -> bool:
        return self._stale

    def dims(self, *widgets: QWidget) -> None:
        """Dim ``widgets`` while the result is out of date."""
        self._content.extend(DimOverlay(widget) for widget in widgets)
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
        for overlay in self._content:
            overlay.cover(stale)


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
