"""An out-of-date result shows its own content, dimmed, never the tab shown before it (issue 27 item 2).

The old dimming was a ``QGraphicsOpacityEffect``: it composites the content over whatever
the window's backing store held under an opaque child (the figure images), so the previous
tab showed through. The test reads the window's own backing store (what the screen shows,
``QScreen.grabWindow``) and compares it, pixel by pixel, with the panel's own fresh
rendering blended with the window colour at the documented alpha.
"""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QPoint
from PySide6.QtGui import QColor, QImage, QPalette
from PySide6.QtWidgets import QLabel, QTabWidget, QVBoxLayout, QWidget

from robotol.app.gui.canvas import FigureImage
from robotol.app.gui.panels.stale_banner import DIM_ALPHA, DimOverlay, add_banner


def _array(image: QImage) -> np.ndarray:
    image = image.convertToFormat(QImage.Format.Format_RGB32)
    buffer = np.frombuffer(image.constBits(), np.uint8, image.sizeInBytes())
    rows = buffer.reshape(image.height(), image.bytesPerLine())[:, : image.width() * 4]
    return rows.reshape(image.height(), image.width(), 4)[:, :, :3].astype(float)


def _solid(colour: QColor) -> QImage:
    image = QImage(64, 48, QImage.Format.Format_RGB32)
    image.fill(colour)
    for x in range(0, 64, 8):  # some structure, so a shifted or scaled copy would not match
        for y in range(48):
            image.setPixelColor(x, y, QColor(255, 255, 0))
    return image


def test_a_stale_panel_shows_its_own_content_dimmed_over_a_previous_tab(qtbot):
    tabs = QTabWidget()
    qtbot.addWidget(tabs)
    previous = FigureImage()
    previous.set_image(_solid(QColor(255, 0, 0)))  # the tab shown before: red
    panel = QWidget()
    layout = QVBoxLayout(panel)
    content = FigureImage()  # opaque, like every figure of a result panel
    content.set_image(_solid(QColor(0, 0, 255)))
    summary = QLabel("Worst pose 3: 0.93 mm")
    layout.addWidget(summary)
    layout.addWidget(content, 1)
    banner = add_banner(layout, "Re-run", "Apply")  # shown always: the content keeps its size
    banner.dims(content, summary)
    banner.set_has_result(True)
    tabs.addTab(previous, "previous")
    tabs.addTab(panel, "stale")
    tabs.resize(480, 360)
    tabs.show()
    qtbot.waitExposed(tabs)
    tabs.setCurrentIndex(1)
    qtbot.wait(20)
    fresh = _array(content.grab().toImage())  # the panel's own rendering, current

    tabs.setCurrentIndex(0)
    qtbot.wait(20)
    banner.set_stale(True)
    tabs.setCurrentIndex(1)
    qtbot.wait(50)
    assert banner.stale
    assert content.graphicsEffect() is None
    screen = tabs.screen().grabWindow(tabs.winId()).toImage()
    ratio = screen.devicePixelRatio() or 1.0
    top_left = content.mapTo(tabs, QPoint(0, 0))
    shown = _array(screen.copy(int(top_left.x() * ratio), int(top_left.y() * ratio),
                               int(content.width() * ratio), int(content.height() * ratio)))
    window = content.palette().color(QPalette.ColorRole.Window)
    alpha = DIM_ALPHA / 255.0
    expected = fresh * (1 - alpha) + np.array([window.blue(), window.green(), window.red()]) * alpha
    assert shown.shape == expected.shape
    assert np.abs(shown - expected).max() <= 3.0  # its own pixels dimmed: no red from the tab before
    # And the panel's own grab (what a screenshot or a test reads) is the same image.
    assert np.abs(_array(content.grab().toImage()) - expected).max() <= 3.0

    banner.set_stale(False)
    qtbot.wait(20)
    assert np.abs(_array(content.grab().toImage()) - fresh).max() == 0  # undimmed exactly


@pytest.mark.parametrize(("module", "name"), [
    ("robotol.app.gui.panels.allocation_panel", "AllocationPanel"),
    ("robotol.app.gui.panels.transfer_panel", "TransferPanel"),
    ("robotol.app.gui.panels.workspace_panel", "WorkspacePanel"),
    ("robotol.app.gui.panels.delta_results_panel", "DeltaResultsPanel"),
])
def test_every_result_panel_dims_with_an_overlay_not_an_opacity_effect(qtbot, module, name):
    import importlib

    panel = getattr(importlib.import_module(module), name)()
    qtbot.addWidget(panel)
    panel.resize(900, 600)
    panel.show()
    panel.banner.set_has_result(True)
    panel.set_stale(True)
    overlays = panel.findChildren(DimOverlay)
    assert overlays
    assert all(o.isVisible() and o.geometry() == o.parentWidget().rect() for o in overlays)
    assert all(w.graphicsEffect() is None for w in panel.findChildren(QWidget))
    panel.set_stale(False)
    assert not any(o.isVisible() for o in overlays)
