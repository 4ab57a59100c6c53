"""The About box (version, licence and the two papers RoboTol implements) and Help → Keyboard shortcuts."""

from __future__ import annotations

import html
from collections.abc import Iterable

from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QMessageBox, QWidget

#: The sheets' own keys (they are not actions, so no menu shows them).
SHEET_KEYS = (
    ("Delete, Backspace", "clear the selected cells (one undo step)"),
    ("Enter / Shift+Enter", "commit and move down / up"),
    ("Tab / Shift+Tab", "commit and move right / left"),
    ("F2", "edit the current cell (typing also starts an edit)"),
    ("Esc", "leave the cell editor without changing the cell"),
    ("Ctrl+A", "select every cell"),
    ("Ctrl+C", "copy the selection as tab-separated text (result tables: with the headers)"),
    ("Ctrl+V", "paste tab-separated text from Excel or LibreOffice"),
)

#: The papers whose methods RoboTol implements (equations cited by number in the docs).
PAPERS = (
    "Thuy Le Thi Thu and Long Pham Thanh, “Tolerance Calculation for Robot Kinematic Parameters "
    "to Ensure End-Effector Errors within a Predetermined Limit Area” — serial robots: GRG "
    "allocation, exact combination check, auto-fix and similarity transfer.",
    "Ryo Takematsu, Wiroj Thasana, Koji Iwamura, Yoshitaka Tanimizu and Nobuhiro Sugimura, "
    "“A Study on Tolerances Design of Parallel Link Robots Based on Mathematical Models” "
    "(AMM0015, 7th TSME International Conference on Mechanical Engineering, 2016) — delta robots: "
    "GD&T zones, deviation matrices, σ of the end-effector and a cost-minimal design.",
)
LICENCE = "MIT"


def about_text() -> str:
    """The rich text of the About box (Qt's HTML subset)."""
    from robotol.core import __version__

    papers = "".join(f"<li>{p}</li>" for p in PAPERS)
    return (
        f"<h3>RoboTol {__version__}</h3>"
        "<p>A workbench that allocates manufacturing tolerances to a robot's kinematic parameters "
        "and proves them: every combination of ±δ deviations at every survey pose stays inside "
        "the permitted error sphere.</p>"
        f"<p>Licence: {LICENCE}. Built on Python, NumPy, SciPy, matplotlib, openpyxl and Qt for "
        "Python (PySide6).</p>"
        f"<p>Methods from:</p><ul>{papers}</ul>"
        f"<p>See <a href=\"{doc_url('method.md')}\">method.md</a> for the equations and the "
        "corrections found, and Help → User guide (F1) for the window's workflow.</p>"
    )


def doc_url(name: str) -> str:
    """A ``file:`` URL of the guide ``name`` that installs with the package (``robotol.docs``)."""
    from importlib.resources import files

    from PySide6.QtCore import QUrl

    return QUrl.fromLocalFile(str(files("robotol.docs") / name)).toString()


def show_about(parent: QWidget | None = None) -> None:
    """Open the modal About box."""
    QMessageBox.about(parent, "About RoboTol", about_text())


def shortcuts_text(actions: Iterable[QAction]) -> str:
    """Rich text listing every action's keys, then the sheets' own keys."""
    rows = []
    for act in actions:
        keys = ", ".join(k.toString(QKeySequence.SequenceFormat.NativeText) for k in act.shortcuts()
                         if not k.isEmpty())
        if keys:
            rows.append((keys, act.text().replace("&", "").rstrip("…")))
    rows += list(SHEET_KEYS)
    body = "".join(f"<tr><td><b>{html.escape(k)}</b>&nbsp;&nbsp;</td><td>{html.escape(what)}</td></tr>"
                   for k, what in rows)
    return f"<h3>Keyboard shortcuts</h3><table>{body}</table>"


def show_shortcuts(parent: QWidget, actions: Iterable[QAction]) -> QMessageBox:
    """Open (not modal) the list of keyboard shortcuts; returns the box."""
    box = QMessageBox(QMessageBox.Icon.NoIcon, "Keyboard shortcuts — RoboTol", shortcuts_text(actions),
                      QMessageBox.StandardButton.Close, parent)
    box.setObjectName("shortcuts")
    box.open()
    return box
