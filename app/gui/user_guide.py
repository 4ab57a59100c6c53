"""Help → User guide: the Markdown guide, shown in the window (no browser, no network).

The guides install with the package as ``robotol.docs`` (``docs/`` in the checkout), so a wheel,
an editable install and a frozen app all find them; the screenshots the guide shows are in the
checkout only (a wheel carries the text).
"""

from __future__ import annotations

from importlib.resources import as_file, files

from PySide6.QtCore import QUrl
from PySide6.QtWidgets import QDialog, QDialogButtonBox, QTextBrowser, QVBoxLayout, QWidget

GUIDE = "user-guide.md"


class UserGuide(QDialog):
    """A non-modal window with the user guide; links to the other guides open in it too."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("user_guide")
        self.setWindowTitle("User guide — RoboTol")
        self.resize(820, 700)
        self.browser = QTextBrowser(self)
        self.browser.setOpenExternalLinks(True)
        with as_file(files("robotol.docs") / GUIDE) as path:
            self.browser.setSource(QUrl.fromLocalFile(str(path)))
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close, self)
        buttons.rejected.connect(self.close)
        layout = QVBoxLayout(self)
        layout.addWidget(self.browser)
        layout.addWidget(buttons)


def show_user_guide(parent: QWidget | None = None) -> UserGuide:
    """Open the user guide (not modal) and return its window."""
    guide = UserGuide(parent)
    guide.show()
    return guide
