"""A result tab whose panel is built the first time it is shown or fed.

:func:`build_one_per_turn` builds several ahead of their result (a job has
started) without a freeze: their modules are imported in a background thread
(:func:`import_in_background`), then one panel is built per event-loop turn.
"""

from __future__ import annotations

import importlib
import sys
import threading
from collections.abc import Callable, Iterable, Sequence
from functools import partial
from typing import Generic, TypeVar

from PySide6.QtCore import QTimer, SignalInstance
from PySide6.QtWidgets import QVBoxLayout, QWidget

#: Modules asked of :func:`import_in_background`, each with "its import has ended".
_imports: dict[str, threading.Event] = {}
#: Wait between two looks at a module still being imported, ms.
IMPORT_POLL_MS = 20

#: The class of the panel a :class:`LazyPanel` builds (covariant: a ``LazyPanel[ResultsPanel]`` is a
#: ``LazyPanel[QWidget]``).
P = TypeVar("P", bound=QWidget, covariant=True)


class LazyPanel(QWidget, Generic[P]):
    """A result tab whose panel (a ``P``) is built the first time it is shown or fed.

    The panels hold matplotlib canvases that cost a draw each; building them on
    first use (importing ``module`` then) keeps the window quick to open. ``P``
    is known to the type checker only (``LazyPanel[ResultsPanel]``): the class
    itself is looked up by name at the first :meth:`build`.
    """

    def __init__(self, module: str, class_name: str, parent: QWidget) -> None:
        super().__init__(parent)
        self._module, self._class_name = module, class_name
        self._connections: list[tuple[SignalInstance, str]] = []
        self._on_built: list[Callable[[P], object]] = []
        self._layout = QVBoxLayout(self)
        self._layout.setContentsMargins(0, 0, 0, 0)
        self.panel: P | None = None

    def connect_when_built(self, *connections: tuple[SignalInstance, str]) -> None:
        """``(signal, method name)`` pairs to connect to the panel once it exists."""
        self._connections.extend(connections)
        if self.panel is not None:
            self._connect(connections)

    def call_when_built(self, callback: Callable[[P], object]) -> None:
        """Call ``callback(panel)`` once the panel exists."""
        self._on_built.append(callback)
        if self.panel is not None:
            callback(self.panel)

    @property
    def module(self) -> str:
        """The module that defines the panel's class."""
        return self._module

    def build(self) -> P:
        """The panel, created (its module imported) on the first call."""
        if self.panel is not None:
            return self.panel
        panel_class = getattr(importlib.import_module(self._module), self._class_name)
        panel: P = panel_class(self)
        self.panel = panel
        self._layout.addWidget(panel)
        self._connect(self._connections)
        for callback in self._on_built:
            callback(panel)
        return panel

    def _connect(self, connections: Iterable[tuple[SignalInstance, str]]) -> None:
        for signal, method in connections:
            signal.connect(getattr(self.panel, method))


def import_in_background(modules: Iterable[str]) -> None:
    """Import ``modules`` in a daemon thread (each once), so the GUI thread later finds them imported."""
    todo = [m for m in dict.fromkeys(modules) if m not in _imports and m not in sys.modules]
    if not todo:
        return
    for module in todo:
        _imports[module] = threading.Event()

    def run() -> None:
        for module in todo:
            try:
                importlib.import_module(module)
            except Exception:  # noqa: BLE001, S110 - the GUI thread's own import reports it
                pass
            finally:
                _imports[module].set()

    threading.Thread(target=run, name="robotol-import", daemon=True).start()


def being_imported(module: str) -> bool:
    """True while :func:`import_in_background` has not finished importing ``module``."""
    event = _imports.get(module)
    return event is not None and not event.is_set()


def build_one_per_turn(panels: Sequence[LazyPanel]) -> None:
    """Build the panels not built yet, one per event-loop turn, their modules imported off the GUI thread."""
    pending = [panel for panel in panels if panel.panel is None]
    if not pending:
        return
    import_in_background(panel.module for panel in pending)
    QTimer.singleShot(0, partial(_build_next, pending))


def _build_next(pending: list[LazyPanel]) -> None:
    pending = [panel for panel in pending if panel.panel is None]
    if not pending:
        return
    if being_imported(pending[0].module):
        QTimer.singleShot(IMPORT_POLL_MS, partial(_build_next, pending))
        return
    pending[0].build()
    QTimer.singleShot(0, partial(_build_next, pending[1:]))
