"""Render ``resources/icons/robotol.svg`` to a square PNG with Qt's SVG renderer (offscreen).

    .venv/bin/python packaging/render_icon.py [SVG] [PNG] [SIZE]

Defaults: the RoboTol icon, ``resources/icons/robotol.png``, 256 px.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

from PySide6.QtCore import Qt  # noqa: E402
from PySide6.QtGui import QGuiApplication, QImage, QPainter  # noqa: E402
from PySide6.QtSvg import QSvgRenderer  # noqa: E402

ICONS = Path(__file__).resolve().parents[1] / "resources" / "icons"


def render(svg: Path, png: Path, size: int) -> None:
    """Draw ``svg`` onto a transparent ``size`` × ``size`` image and save it as ``png``."""
    renderer = QSvgRenderer(str(svg))
    if not renderer.isValid():
        raise SystemExit(f"{svg}: not a valid SVG")
    image = QImage(size, size, QImage.Format.Format_ARGB32)
    image.fill(Qt.GlobalColor.transparent)
    painter = QPainter(image)
    painter.setRenderHint(QPainter.RenderHint.Antialiasing)
    renderer.render(painter)
    painter.end()
    if not image.save(str(png)):
        raise SystemExit(f"{png}: cannot write")


if __name__ == "__main__":
    args = sys.argv[1:]
    svg = Path(args[0]) if args else ICONS / "robotol.svg"
    png = Path(args[1]) if len(args) > 1 else ICONS / "robotol.png"
    size = int(args[2]) if len(args) > 2 else 256
    app = QGuiApplication([])
    render(svg, png, size)
    sys.stdout.write(f"wrote {png} ({size}x{size})\n")
