"""The first-run / start page: bundled samples, recent files, New and Open.

:class:`WelcomeWidget` only *asks*: it emits ``sig_sample_requested("sample:NAME")``,
``sig_open_requested(path)`` (a recent file, or the path chosen in the Open
dialog), ``sig_new_requested()`` and, when the page is shown over an open
project, ``sig_back_requested()``; the main window decides what to do.
A list item is chosen by activating it (double click, or Enter), which Qt
reports once per choice.
The samples come from :func:`robotol.core.io.project.sample_names` with their titles
read by :func:`robotol.core.io.project.load_sample`; recent files are given by the
caller (most recent first) and the ones that no longer exist are shown
disabled.

Run ``python -m robotol.app.gui.welcome`` to see it on its own.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Sequence
from importlib.resources import files
from pathlib import Path

from PySide6.QtCore import QSize, Qt, Signal
from PySide6.QtGui import QFont, QIcon
from PySide6.QtWidgets import (
    QFileDialog,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from robotol.core.io.project import ProjectFileError, load_sample, sample_names

#: The application icon, inside the installed package robotol.resources (a wheel, an editable
#: install and a frozen app alike).
ICON_PATH = files("robotol.resources") / "icons" / "robotol.png"
#: What the sample list says about each bundled sample (the first sentence of its notes).
SAMPLE_ROLE = Qt.ItemDataRole.UserRole
PROJECT_FILTER = "RoboTol projects (*.robotol.json *.json);;All files (*)"


def application_icon() -> QIcon:
    """The RoboTol icon (an empty icon if the file is missing)."""
    return QIcon(str(ICON_PATH)) if ICON_PATH.is_file() else QIcon()


#: What a sample without notes holds, and what one does with it.
SAMPLE_DESCRIPTIONS = {
    "delta": "Delta robot of the parallel paper: its geometry, the toleranced GD&T features of "
             "Table 2 and survey poses; Run → Delta design (F9) finds cost-minimal tolerances",
}


@functools.cache
def sample_entries() -> tuple[tuple[str, str, str], ...]:
    """``(spec, title, summary)`` of each bundled sample, spec being ``"sample:NAME"``.

    Read once per process: the samples are files of the installed package, and reading all six
    took 35 ms of every window's start.
    """
    entries = []
    for name in sample_names():
        try:
            project = load_sample(name)
        except ProjectFileError as exc:  # a broken sample is listed, with why
            entries.append((f"sample:{name}", name, f"cannot be read: {exc}"))
            continue
        kinds = []
        if project.studies:
            kinds.append(f"{len(project.studies)} serial robot{'s' if len(project.studies) > 1 else ''}")
        if project.delta is not None:
            kinds.append("delta robot")
        summary = ", ".join(kinds)
        note = project.notes.split(". ")[0].strip() if project.notes else SAMPLE_DESCRIPTIONS.get(name, "")
        entries.append((f"sample:{name}", project.name, summary + (f" — {note}" if note else "")))
    return tuple(entries)


class WelcomeWidget(QWidget):
    """Start page: samples, recent files, New and Open.

    Parameters
    ----------
    recent : sequence of str
        Recent project paths, most recent first.
    parent : QWidget, optional
    """

    sig_sample_requested = Signal(str)
    """A bundled sample was chosen; the argument is its ``"sample:NAME"`` spec."""
    sig_open_requested = Signal(str)
    """A project file was chosen (a recent one or through the Open dialog); its path."""
    sig_new_requested = Signal()
    """The user asked for a new, empty project."""
    sig_back_requested = Signal()
    """The user wants the open project back (the "Back to …" button, see :meth:`set_back_target`)."""

    def __init__(self, recent: Sequence[str] = (), parent: QWidget | None = None) -> None:
        QWidget.__init__(self, parent)
        self.setObjectName("welcome")
        title = QLabel("RoboTol")
        font = QFont(title.font())
        font.setPointSizeF(font.pointSizeF() * 2.0)
        font.setBold(True)
        title.setFont(font)
        icon = QLabel()
        icon.setPixmap(application_icon().pixmap(QSize(72, 72)))
        subtitle = QLabel("Allocate robot tolerances and prove them: every combination, every pose.")
        subtitle.setWordWrap(True)
        header = QHBoxLayout()
        header.addWidget(icon)
        heading = QVBoxLayout()
        heading.addWidget(title)
        heading.addWidget(subtitle)
        header.addLayout(heading, 1)

        self.new_button = QPushButton("&New project")
        self.new_button.setToolTip("Start an empty project")
        self.open_button = QPushButton("&Open…")
        self.open_button.setToolTip("Open a *.robotol.json project file or import an .xlsx workbook")
        self.back_button = QPushButton()
        self.back_button.setObjectName("back")
        self.back_button.hide()
        buttons = QHBoxLayout()
        buttons.addWidget(self.new_button)
        buttons.addWidget(self.open_button)
        buttons.addStretch(1)
        buttons.addWidget(self.back_button)

        self.samples_list = QListWidget()
        self.samples_list.setObjectName("samples")
        self.samples_list.setWordWrap(True)
        self.samples_list.setSpacing(2)
        self.samples_list.setAlternatingRowColors(True)
        self.open_sample_button = QPushButton("Open &sample")
        self.open_sample_button.setObjectName("open_sample")
        self.open_sample_button.setToolTip("Open the selected sample (or double-click it)")
        samples_box = QGroupBox("Bundled samples")
        samples_layout = QVBoxLayout(samples_box)
        samples_layout.addWidget(self.samples_list)
        samples_layout.addWidget(self.open_sample_button, 0, Qt.AlignmentFlag.AlignRight)

        self.recent_list = QListWidget()
        self.recent_list.setObjectName("recent")
        self.recent_list.setAlternatingRowColors(True)
        self.recent_empty = QLabel("No recent projects yet.")
        self.recent_empty.setEnabled(False)
        self.open_recent_button = QPushButton("Open &recent")
        self.open_recent_button.setObjectName("open_recent")
        self.open_recent_button.setToolTip("Open the selected recent project (or double-click it)")
        recent_box = QGroupBox("Recent projects")
        recent_layout = QVBoxLayout(recent_box)
        recent_layout.addWidget(self.recent_list)
        recent_layout.addWidget(self.recent_empty)
        recent_layout.addWidget(self.open_recent_button, 0, Qt.AlignmentFlag.AlignRight)

        lists = QHBoxLayout()
        lists.addWidget(samples_box, 3)
        lists.addWidget(recent_box, 2)

        layout = QVBoxLayout(self)
        layout.addLayout(header)
        layout.addLayout(buttons)
        layout.addLayout(lists, 1)

        self.new_button.clicked.connect(self.sig_new_requested)
        self.open_button.clicked.connect(self._open_dialog)
        self.back_button.clicked.connect(self.sig_back_requested)
        # itemActivated covers a double click and Enter (and a single click where the
        # style activates on one); itemDoubleClicked as well would choose twice.
        self.samples_list.itemActivated.connect(self._sample_activated)
        self.recent_list.itemActivated.connect(self._recent_activated)
        self.open_sample_button.clicked.connect(lambda: self._open_current(self.samples_list))
        self.open_recent_button.clicked.connect(lambda: self._open_current(self.recent_list))
        for widget, button in ((self.samples_list, self.open_sample_button),
                               (self.recent_list, self.open_recent_button)):
            widget.currentItemChanged.connect(
                lambda item, _old, button=button: button.setEnabled(
                    item is not None and bool(item.flags() & Qt.ItemFlag.ItemIsEnabled)))
        self._fill_samples()
        self.set_recent(recent)

    # ---- Public API

    def set_recent(self, recent: Sequence[str]) -> None:
        """Show these recent project paths (most recent first); missing files are disabled."""
        self.recent_list.clear()
        seen: set[str] = set()
        for path in recent:
            if not path or path in seen:
                continue
            seen.add(path)
            item = QListWidgetItem(Path(path).name)
            item.setData(SAMPLE_ROLE, path)
            item.setToolTip(path)
            if not os.path.exists(path):
                item.setFlags(item.flags() & ~Qt.ItemFlag.ItemIsEnabled)
                item.setToolTip(f"{path} (not found)")
            self.recent_list.addItem(item)
        self.recent_empty.setVisible(self.recent_list.count() == 0)
        self.open_recent_button.setEnabled(False)

    def set_back_target(self, name: str | None) -> None:
        """Offer a "Back to ``name``" button (the project open behind this page); None hides it."""
        if name:
            self.back_button.setText(f"&Back to {name}")
            self.back_button.setToolTip(f"Return to {name} without opening anything")
        self.back_button.setVisible(bool(name))

    def sample_specs(self) -> list[str]:
        """The ``"sample:NAME"`` specs listed, in order."""
        return [self.samples_list.item(k).data(SAMPLE_ROLE) for k in range(self.samples_list.count())]

    def recent_paths(self) -> list[str]:
        """The recent paths listed, in order."""
        return [self.recent_list.item(k).data(SAMPLE_ROLE) for k in range(self.recent_list.count())]

    def request_sample(self, spec: str) -> None:
        """Emit :attr:`sig_sample_requested` for a listed sample."""
        if spec not in self.sample_specs():
            raise ValueError(f"no bundled sample {spec!r}; listed: {', '.join(self.sample_specs())}")
        self.sig_sample_requested.emit(spec)

    # ---- Private API

    def _fill_samples(self) -> None:
        self.samples_list.clear()
        for spec, title, summary in sample_entries():
            item = QListWidgetItem(f"{title}\n{summary}" if summary else title)
            item.setData(SAMPLE_ROLE, spec)
            item.setToolTip(spec)
            self.samples_list.addItem(item)
        self.open_sample_button.setEnabled(False)

    def _open_current(self, widget: QListWidget) -> None:
        item = widget.currentItem()
        if item is not None:
            (self._sample_activated if widget is self.samples_list else self._recent_activated)(item)

    def _sample_activated(self, item: QListWidgetItem) -> None:
        self.sig_sample_requested.emit(item.data(SAMPLE_ROLE))

    def _recent_activated(self, item: QListWidgetItem) -> None:
        if item.flags() & Qt.ItemFlag.ItemIsEnabled:
            self.sig_open_requested.emit(item.data(SAMPLE_ROLE))

    def _open_dialog(self) -> None:
        path, _ = QFileDialog.getOpenFileName(
            self, "Open project", "", f"Projects and workbooks (*.robotol.json *.json *.xlsx *.xlsm);;"
            f"{PROJECT_FILTER}")
        if path:
            self.sig_open_requested.emit(path)


if __name__ == "__main__":  # pragma: no cover - manual preview
    import sys

    from PySide6.QtWidgets import QApplication

    app = QApplication(sys.argv)
    widget = WelcomeWidget(recent=sys.argv[1:])
    widget.sig_sample_requested.connect(lambda spec: sys.stdout.write(f"sample {spec}\n"))
    widget.sig_open_requested.connect(lambda path: sys.stdout.write(f"open {path}\n"))
    widget.sig_new_requested.connect(lambda: sys.stdout.write("new\n"))
    widget.resize(820, 560)
    widget.show()
    sys.exit(app.exec())
