"""The dark palette of View → Dark palette, and how to tell whether a palette is dark.

Plots follow the palette through :meth:`robotol.app.gui.canvas.MplCanvas.draw_idle`
(:func:`robotol.app.figures.draw.theme_figure`); coloured table rows set their
text colour with their background so they stay readable in either palette.
"""

from __future__ import annotations

from PySide6.QtGui import QColor, QPalette


def dark_palette() -> QPalette:
    """A dark Fusion palette with enough contrast for tables and disabled text."""
    palette = QPalette()
    window, base, text = QColor(45, 45, 48), QColor(30, 30, 32), QColor(230, 230, 230)
    role = QPalette.ColorRole
    palette.setColor(role.Window, window)
    palette.setColor(role.WindowText, text)
    palette.setColor(role.Base, base)
    palette.setColor(role.AlternateBase, QColor(40, 40, 44))
    palette.setColor(role.ToolTipBase, QColor(60, 60, 64))
    palette.setColor(role.ToolTipText, text)
    palette.setColor(role.Text, text)
    palette.setColor(role.Button, window)
    palette.setColor(role.ButtonText, text)
    palette.setColor(role.BrightText, QColor(255, 80, 80))
    palette.setColor(role.Link, QColor(90, 160, 255))
    palette.setColor(role.Highlight, QColor(42, 110, 200))
    palette.setColor(role.HighlightedText, QColor(255, 255, 255))
    palette.setColor(role.PlaceholderText, QColor(150, 150, 150))
    disabled = QPalette.ColorGroup.Disabled
    for r in (role.WindowText, role.Text, role.ButtonText):
        palette.setColor(disabled, r, QColor(120, 120, 120))
    return palette


def is_dark(palette: QPalette) -> bool:
    """True when the palette's window background is darker than mid-grey."""
    return palette.color(QPalette.ColorRole.Window).lightness() < 128
