"""The one matplotlib canvas of the GUI: a figure rendered off the GUI thread, shown as an image.

A render costs 40–150 ms of matplotlib (issue 15, item 7), too long for the
GUI thread. :class:`MplCanvas` therefore keeps a plain :class:`~matplotlib.figure.Figure`
on a :class:`~matplotlib.backends.backend_agg.FigureCanvasAgg` that only the
render thread (:class:`RenderThread`, one for the process, one figure at a time)
touches once the canvas is built:

* :meth:`MplCanvas.update_figure` queues ``build(figure)`` — panels create and
  update their artists there, with the Qt-free builders of
  :mod:`robotol.app.figures.draw`; the builds run in order, then the figure is
  rendered once (builds queued meanwhile coalesce into one render); they are
  handed to the render thread by a posted event below the window's repaint
  (:data:`SUBMIT_PRIORITY`): a model reset repaints its table before matplotlib
  competes with it for the GIL (each cell's ``data()`` needs it);
* :meth:`MplCanvas.draw_idle` renders again without a change (the palette changed);
* the RGBA buffer comes back as a ``QImage``, painted scaled to the widget; a
  resize re-renders at the new size after :data:`RESIZE_DEBOUNCE_MS`;
* a hidden canvas applies its builds but renders only once it is shown.

"Zoom…" opens the figure on a Qt canvas with matplotlib's navigation toolbar
(pan, zoom, rotate; the render thread leaves the figure alone meanwhile);
"Save…" and :meth:`MplCanvas.export` write PNG, SVG or PDF.
"""

from __future__ import annotations

import os
import queue
import threading
import traceback
import weakref
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import shiboken6
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PySide6.QtCore import QCoreApplication, QEvent, QObject, QRect, QSize, Qt, QTimer, Signal, Slot
from PySide6.QtGui import QImage, QPainter, QPaintEvent, QPalette, QResizeEvent, QShowEvent
from PySide6.QtWidgets import (
    QDialog,
    QFileDialog,
    QHBoxLayout,
    QPushButton,
    QSizePolicy,
    QVBoxLayout,
    QWidget,
)

from robotol.app.figures.figure_style import theme_figure
from robotol.app.gui.palette import is_dark
from robotol.core.io import atomic_file

#: Formats :meth:`MplCanvas.export` writes.
EXPORT_FORMATS = ("png", "svg", "pdf")
#: Quiet time after a resize before the figure is rendered at the new size, ms.
RESIZE_DEBOUNCE_MS = 120
#: Longest wait of :meth:`MplCanvas.wait_idle` by default, s.
WAIT_TIMEOUT_S = 30.0
#: The posted event that hands a canvas's queued builds to the render thread.
SUBMIT_EVENT = QEvent.Type(QEvent.registerEventType())
#: Its priority: below ``Qt.LowEventPriority``, the window's repaint (``UpdateRequest``), so
#: the GUI thread paints what changed before the render thread competes with it for the GIL.
SUBMIT_PRIORITY = int(Qt.EventPriority.LowEventPriority.value) - 1
#: The GIL switch interval is set where the application starts, for every thread alike
#: (:func:`robotol.app.gui.startup.configure_application`), not by the render thread.

Build = Callable[[Figure], Any]


class RenderThread:
    """The process's one matplotlib render thread: renders queued figures one at a time.

    A daemon ``threading.Thread`` started on first use (:func:`render_thread`).

    Why a thread of its own beside the jobs' superqt workers: one figure at a time, in
    order, for the whole process (matplotlib is not thread-safe, and the builds of a figure
    must not interleave with another's), where the worker pool runs jobs side by side and a
    new job cancels the old. Object lifetimes: what a build captured (often a panel's bound
    method, so a Qt widget) is released in the GUI thread, never here (see ``_spent``).
    """

    def __init__(self) -> None:
        self._queue: queue.SimpleQueue[_FigureRenderer] = queue.SimpleQueue()
        self._lock = threading.Lock()
        self._busy = False
        #: What the thread is done with (the builds it ran, their renderers): the GUI thread drops
        #: these references (:meth:`release_spent`), so that when a build's closure held the last
        #: reference of a widget (a panel's bound method), the widget is destroyed in the GUI
        #: thread; destroyed here, it crashed the GUI thread (a segfault in CI).
        self._spent: list[Any] = []
        self._delivery: _Delivery | None = None
        self._thread = threading.Thread(target=self._run, name="robotol-render", daemon=True)
        self._thread.start()

    @property
    def ident(self) -> int | None:
        """The thread's identifier (``threading.get_ident()`` inside it)."""
        return self._thread.ident

    def submit(self, renderer: _FigureRenderer) -> None:
        self._delivery = renderer.delivery
        self._queue.put(renderer)

    def release_spent(self) -> None:
        """Drop, in the calling (GUI) thread, what the render thread is done with; not while it works."""
        with self._lock:
            if self._busy:
                return  # it will ask again when idle (sig_idle)
            spent, self._spent = self._spent, []
        del spent

    def _run(self) -> None:
        while True:
            renderer = self._queue.get()
            with self._lock:
                self._busy = True
            renderer.process(self._spent)
            self._spent.append(renderer)
            del renderer  # never the last reference: _spent holds one until the GUI thread drops it
            with self._lock:
                self._busy = False
            delivery = self._delivery
            if delivery is not None:
                try:
                    delivery.sig_idle.emit()
                except RuntimeError:  # the application is gone (the process exits)
                    pass


_render_thread: RenderThread | None = None
_render_thread_lock = threading.Lock()


def render_thread() -> RenderThread:
    """The :class:`RenderThread`, started on first call."""
    global _render_thread
    with _render_thread_lock:
        if _render_thread is None:
            _render_thread = RenderThread()
        return _render_thread


class _Delivery(QObject):
    """Carries rendered images from the render thread to the GUI thread (a queued signal).

    One for the process, made in the GUI thread and never deleted: the render
    thread holds no Qt object of its own, so dropping a canvas's last reference
    there destroys no QObject in the wrong thread.
    """

    sig_rendered = Signal(object, object, int)
    """``(renderer, QImage, generation)``."""
    sig_idle = Signal()
    """The render thread finished a renderer: release what it is done with (in the GUI thread)."""

    def __init__(self, parent: QObject | None) -> None:
        super().__init__(parent)
        self.sig_rendered.connect(self._deliver, Qt.ConnectionType.QueuedConnection)
        self.sig_idle.connect(self._release, Qt.ConnectionType.QueuedConnection)

    @Slot()
    def _release(self) -> None:
        render_thread().release_spent()

    @Slot(object, object, int)
    def _deliver(self, renderer: _FigureRenderer, image: QImage, generation: int) -> None:
        canvas = renderer.canvas()
        if canvas is not None and shiboken6.isValid(canvas):
            canvas._on_rendered(image, generation)


_delivery: _Delivery | None = None


def _delivery_object() -> _Delivery:
    """The process's :class:`_Delivery` (made by a canvas, in the GUI thread), a child of the
    application so that Qt deletes it with the application, not Python at exit."""
    global _delivery
    if _delivery is None or not shiboken6.isValid(_delivery):
        _delivery = _Delivery(QCoreApplication.instance())
    return _delivery


class _FigureRenderer:
    """The figure of one canvas and what the render thread owes it (shared between the threads).

    ``state`` guards the queued builds and the request; ``figure_lock`` is held
    while the figure is built or rendered.
    """

    def __init__(self, figure: Figure, canvas: MplCanvas) -> None:
        self.figure = figure
        #: The canvas, weakly: the render thread never keeps a widget alive.
        self.canvas = weakref.ref(canvas)
        self.state = threading.Condition()
        self.figure_lock = threading.Lock()
        self.builds: list[Build] = []
        self.queued = False
        self.busy = False
        self.paused = False
        self.render_wanted = False
        self.size = (0, 0)
        self.ratio = 1.0
        self.dpi = figure.dpi
        self.theme: dict[str, str] = {}
        self.relayout_on_resize = False
        self.generation = 0
        self.rendered_size = (0, 0)
        self.error: BaseException | None = None
        self.render_threads: set[int] = set()
        self.renders = 0
        self.delivery = _delivery_object()

    # ---- GUI thread

    def request(self, build: Build | None, *, render: bool) -> bool:
        """Queue ``build`` (and a render); True when the caller must :meth:`submit` this renderer."""
        with self.state:
            if build is not None:
                self.builds.append(build)
            self.render_wanted = self.render_wanted or render
            if self.queued or self.paused:
                return False
            self.queued = True
        return True

    def submit(self) -> None:
        render_thread().submit(self)

    def idle(self) -> bool:
        with self.state:
            return not (self.queued or self.busy or self.builds)

    def wait_idle(self, timeout: float) -> bool:
        with self.state:
            return self.state.wait_for(lambda: not (self.queued or self.busy), timeout)

    # ---- Render thread

    def process(self, spent: list[Any]) -> None:
        """Run the queued builds, then render; ``spent`` keeps the builds (see RenderThread._spent)."""
        with self.state:
            self.queued = False
            if self.paused:
                return
            builds, self.builds = self.builds, []
            spent.append(builds)
            render, self.render_wanted = self.render_wanted, False
            size, ratio, theme = self.size, self.ratio, dict(self.theme)
            self.busy = True
            self.generation += 1
            generation = self.generation
        image = None
        try:
            with self.figure_lock:
                for build in builds:
                    build(self.figure)
                theme_figure(self.figure, **theme)
                if render and size[0] > 0 and size[1] > 0:
                    image = self._render(size, ratio)
        except Exception as exc:  # noqa: BLE001 - kept for wait_idle and printed, never lost
            spent.append(self.error)  # an unread earlier error's frames may hold a panel: not dropped here
            self.error = exc
            traceback.print_exc()
        finally:
            with self.state:
                self.busy = False
                self.state.notify_all()
        if image is not None:
            try:
                self.delivery.sig_rendered.emit(self, image, generation)
            except RuntimeError:  # the application is gone (the process exits)
                pass

    def _render(self, size: tuple[int, int], ratio: float) -> QImage:
        figure = self.figure
        dpi = self.dpi * ratio
        if size != self.rendered_size or figure.dpi != dpi:
            figure.set_dpi(dpi)
            figure.set_size_inches(size[0] / self.dpi, size[1] / self.dpi)
            if self.relayout_on_resize:
                figure.set_layout_engine("constrained")
            self.rendered_size = size
        canvas = figure.canvas
        if type(canvas) is not FigureCanvasAgg:  # the zoom window's Qt canvas (a subclass) came and went
            canvas = FigureCanvasAgg(figure)
        canvas.draw()
        if self.relayout_on_resize and figure.get_layout_engine() is not None:
            figure.set_layout_engine("none")  # keep these positions until the next resize
        buffer = np.asarray(canvas.buffer_rgba())
        height, width = buffer.shape[:2]
        image = QImage(buffer.tobytes(), width, height, 4 * width, QImage.Format.Format_RGBA8888).copy()
        image.setDevicePixelRatio(ratio)
        self.renders += 1
        self.render_threads.add(threading.get_ident())
        return image


class FigureImage(QWidget):
    """Paints the last rendered image of the figure, scaled to the widget until the next render."""

    sig_resized = Signal()

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.image: QImage | None = None
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        self.setMinimumSize(160, 120)
        self.setAttribute(Qt.WidgetAttribute.WA_OpaquePaintEvent)

    def set_image(self, image: QImage) -> None:
        self.image = image
        self.update()

    def paintEvent(self, event: QPaintEvent) -> None:
        painter = QPainter(self)
        painter.fillRect(self.rect(), self.palette().color(QPalette.ColorRole.Base))
        if self.image is not None:
            painter.setRenderHint(QPainter.RenderHint.SmoothPixmapTransform)
            painter.drawImage(QRect(0, 0, self.width(), self.height()), self.image)
        painter.end()

    def resizeEvent(self, event: QResizeEvent) -> None:
        super().resizeEvent(event)
        self.sig_resized.emit()


class MplCanvas(QWidget):
    """A matplotlib figure rendered in the render thread, with Zoom… and Save… buttons.

    Parameters
    ----------
    parent : QWidget, optional
    figsize : (float, float)
        Figure size before the widget is shown, inches (the widget resizes it).
    dpi : float
        Dots per inch of the figure at a device pixel ratio of 1.
    toolbar : bool
        Show the Zoom… and Save… buttons above the image.

    Attributes
    ----------
    figure : matplotlib.figure.Figure
        Laid out with ``layout="constrained"`` so labels are never cut off. Once
        shown, build it only through :meth:`update_figure` (the render thread
        owns it); read it after :meth:`wait_idle`.
    canvas : FigureCanvasAgg
        The figure's canvas (``mpl_connect`` works on it; its events fire in the render thread).
    image : FigureImage
        The widget that shows the rendered figure.
    """

    sig_rendered = Signal()
    """A rendered image is on screen."""

    def __init__(self, parent: QWidget | None = None, *, figsize: tuple[float, float] = (5.0, 4.0),
                 dpi: float = 100.0, toolbar: bool = True) -> None:
        QWidget.__init__(self, parent)
        self.figure = Figure(figsize=figsize, dpi=dpi, layout="constrained")
        self.canvas = FigureCanvasAgg(self.figure)
        self._renderer = _FigureRenderer(self.figure, self)
        self._submit_posted = False
        self._shown_generation = 0
        self._render_owed = True
        #: Images put on screen (for tests and the benchmark).
        self.rendered_count = 0
        self.image = FigureImage(self)
        self.image.sig_resized.connect(self._on_resized)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Expanding)
        self._resize_timer = QTimer(self)
        self._resize_timer.setSingleShot(True)
        self._resize_timer.setInterval(RESIZE_DEBOUNCE_MS)
        self._resize_timer.timeout.connect(self.draw_idle)
        self.zoom_button: QPushButton | None = None
        self.save_button: QPushButton | None = None
        self.zoom_dialog: QDialog | None = None
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(0)
        if toolbar:
            bar = QHBoxLayout()
            bar.setContentsMargins(0, 0, 0, 0)
            bar.addStretch(1)
            self.zoom_button = QPushButton("Zoom…", self)
            self.zoom_button.setToolTip("Open the plot in a window that pans, zooms and rotates")
            self.zoom_button.clicked.connect(self.open_zoom)
            self.save_button = QPushButton("Save…", self)
            self.save_button.setToolTip("Save the plot as PNG, SVG or PDF")
            self.save_button.clicked.connect(self._ask_export)
            for button in (self.zoom_button, self.save_button):
                button.setFlat(True)
                button.setMaximumHeight(24)
                bar.addWidget(button)
            layout.addLayout(bar)
        layout.addWidget(self.image, 1)

    # ---- Public API

    def update_figure(self, build: Build) -> None:
        """Run ``build(figure)`` in the render thread, then render the figure (once shown).

        Builds run in the order queued; ``build`` must read the data it draws from
        its own arguments (a closure over values, not over widgets).
        """
        self._request(build)

    def draw_idle(self) -> None:
        """Render the figure again in the render thread (requests coalesce; a hidden canvas waits).

        The figure takes the widget's palette first: dark backgrounds and light
        text in a dark palette, matplotlib's white and black otherwise.
        """
        self._request(None)

    def apply_palette(self) -> None:
        """Take the widget's palette for the next render (see :meth:`draw_idle`)."""
        palette = self.palette()
        theme: dict[str, str] = {}
        if is_dark(palette):
            role = QPalette.ColorRole
            theme = {"background": palette.color(role.Window).name(),
                     "base": palette.color(role.Base).name(),
                     "text": palette.color(role.WindowText).name()}
        with self._renderer.state:
            self._renderer.theme = theme

    def set_relayout_on_resize(self, on: bool) -> None:
        """Lay the figure out (constrained) only on its first render and after a resize.

        The layout is about half of a render; a plot whose artists are updated in
        place keeps the positions it had.
        """
        self._renderer.relayout_on_resize = bool(on)

    def wait_idle(self, timeout: float = WAIT_TIMEOUT_S) -> None:
        """Block until the queued builds and render are done (tests, export); re-raise a build's error."""
        self._submit_now()
        if not self._renderer.wait_idle(timeout):
            raise TimeoutError(f"the figure was not rendered within {timeout:g} s")
        error, self._renderer.error = self._renderer.error, None
        if error is not None:
            raise error

    @property
    def idle(self) -> bool:
        """True when no build or render is queued or running."""
        return self._renderer.idle()

    @property
    def render_threads(self) -> set[int]:
        """Identifiers of the threads that rendered this figure (``threading.get_ident``)."""
        return set(self._renderer.render_threads)

    @property
    def renders(self) -> int:
        """Renders done so far (in the render thread)."""
        return self._renderer.renders

    def export(self, path: str | os.PathLike[str]) -> None:
        """Save the figure atomically; the format follows the suffix (``.png``, ``.svg`` or ``.pdf``)."""
        suffix = Path(path).suffix.lower().lstrip(".")
        if suffix not in EXPORT_FORMATS:
            raise ValueError(f"{os.fspath(path)}: plots export as {', '.join(EXPORT_FORMATS)}, "
                             f"not {suffix or 'a file without suffix'!r}")
        self.wait_idle()
        with self._renderer.figure_lock, atomic_file.replacing(path) as tmp:
            self.figure.savefig(tmp, format=suffix)

    def open_zoom(self) -> QDialog:
        """Show the figure on a Qt canvas with matplotlib's navigation toolbar (pan, zoom, rotate).

        The render thread leaves the figure alone while the window is open; when
        it closes the figure is rendered here again, zoomed as it was left.
        """
        from matplotlib.backends.backend_qt import NavigationToolbar2QT
        from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg

        renderer = self._renderer
        self.wait_idle()
        with renderer.state:
            renderer.paused = True
        with renderer.figure_lock:
            pass  # a render in progress has finished
        dialog = QDialog(self)
        dialog.setWindowTitle("Plot")
        dialog.setAttribute(Qt.WidgetAttribute.WA_DeleteOnClose)
        qt_canvas = FigureCanvasQTAgg(self.figure)
        toolbar = NavigationToolbar2QT(qt_canvas, dialog)
        toolbar.setIconSize(QSize(16, 16))
        layout = QVBoxLayout(dialog)
        layout.addWidget(toolbar)
        layout.addWidget(qt_canvas, 1)
        dialog.resize(max(640, self.width()), max(480, self.height()))
        dialog.finished.connect(self._close_zoom)
        self.zoom_dialog = dialog
        dialog.open()
        return dialog

    # ---- Qt events

    def event(self, event: QEvent) -> bool:
        if event.type() == SUBMIT_EVENT:
            self._submit_now()
            return True
        return super().event(event)

    def changeEvent(self, event: QEvent) -> None:
        if event.type() in (QEvent.Type.PaletteChange, QEvent.Type.ApplicationPaletteChange):
            self.draw_idle()
        super().changeEvent(event)

    def showEvent(self, event: QShowEvent) -> None:
        super().showEvent(event)
        if self._render_owed:
            self._resize_timer.start(0)  # once the layout has given the widget its size

    # ---- Private API

    def _request(self, build: Build | None) -> None:
        self.apply_palette()
        visible = self.isVisible() and self.image.width() > 0 and self.image.height() > 0
        self._render_owed = not visible
        renderer = self._renderer
        if visible and self._resize_timer.isActive():
            visible = False  # the size is settling: the timer renders at the final one
        if visible:
            with renderer.state:
                renderer.size = (self.image.width(), self.image.height())
                renderer.ratio = float(self.image.devicePixelRatioF())
        if renderer.request(build, render=visible) and not self._submit_posted:
            # Submitted once the window has repainted (see SUBMIT_PRIORITY).
            self._submit_posted = True
            QCoreApplication.postEvent(self, QEvent(SUBMIT_EVENT), SUBMIT_PRIORITY)

    def _submit_now(self) -> None:
        if self._submit_posted:
            self._submit_posted = False
            self._renderer.submit()

    def _on_resized(self) -> None:
        if self.isVisible():
            self._resize_timer.start(RESIZE_DEBOUNCE_MS)

    def _on_rendered(self, image: QImage, generation: int) -> None:
        if generation < self._shown_generation:
            return
        self._shown_generation = generation
        self.rendered_count += 1
        self.image.set_image(image)
        self.sig_rendered.emit()

    def _close_zoom(self) -> None:
        self.zoom_dialog = None
        with self._renderer.figure_lock:
            self.canvas = FigureCanvasAgg(self.figure)
            self._renderer.rendered_size = (0, 0)  # the Qt canvas resized the figure
        with self._renderer.state:
            self._renderer.paused = False
        self.draw_idle()

    def _ask_export(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Save plot", "plot.png",
                                              "PNG (*.png);;SVG (*.svg);;PDF (*.pdf)")
        if path:
            self.export(path)
