"""The one worker abstraction of the GUI: a core job in superqt's ``GeneratorWorker``.

Core functions take ``progress(done, total) -> bool`` (see :mod:`robotol.core.progress`).
:class:`CoreWorker` runs such a function on a ``QThreadPool`` thread and bridges
that callback onto superqt's standard signals:

* ``yielded(int)`` — the integer percentage, emitted only when it changes;
* ``returned(result)`` — the job's value, never emitted after a cancel;
* ``aborted()`` — :meth:`CoreWorker.quit` was called: the next progress call
  returns False, the core job raises :class:`core.Cancelled`, and the worker
  reports ``aborted`` instead of an error;
* ``errored(exception)``, ``started()``, ``finished()``;
* ``warned(args)`` — a warning the job raised, which the worker raises again
  on the GUI thread (:func:`warnings.warn_explicit`, same category, message
  and place), where the GUI thread's filters decide what becomes of it: an
  ``error`` filter (pytest's ``filterwarnings = error``) makes it an exception,
  ``pytest.warns`` records it.

superqt's own capture puts an ``always`` filter first in the process-wide
warning filters while any worker runs, which also silences the GUI thread's
``error`` filters. :class:`CoreWorker` replaces it by :class:`_JobWarnings`,
whose filter matches only in a thread that runs a job.

:class:`JobRunner` keeps one job per window (Orange's ``ConcurrentMixin``
semantics): :meth:`JobRunner.start` cancels the previous job, results of a
stale job are dropped, and :meth:`JobRunner.shutdown` stops the running job
before the window closes. Results reach the GUI only through queued signals.
"""

from __future__ import annotations

import ctypes
import gc
import threading
import time
import warnings
from collections.abc import Callable, Generator
from typing import Any, TextIO

from PySide6.QtCore import QCoreApplication, QEventLoop, QObject, QThreadPool, Signal, Slot
from superqt.utils import GeneratorWorker

from robotol.core.progress import Cancelled, ProgressCallback

#: A core job with its inputs bound: it only needs the progress callback.
Job = Callable[[ProgressCallback], object]
#: Wait after the window opens before :func:`freeze_startup_objects` (``run_gui``), ms.
GC_FREEZE_DELAY_MS = 3000


def freeze_startup_objects() -> None:
    """Move every object alive now into the cyclic GC's permanent generation (:func:`gc.freeze`).

    A full collection holds the GIL, so every thread waits, while it scans every
    tracked object: 90–220 ms in a window with its results, the longest stalls left
    (issue 15, item 7). The modules and the window made at startup are not scanned
    again; reference counting still frees them, only their cycles are kept.
    """
    gc.freeze()


_job_thread = threading.local()
"""``sink``: where the job running in this thread sends its warnings (unset in other threads)."""


class _InJobThread(type):
    """Metaclass of :class:`_JobThreadWarning`: every warning is one, but only in a job's thread."""

    def __subclasscheck__(cls, subclass: type) -> bool:
        return getattr(_job_thread, "sink", None) is not None and issubclass(subclass, Warning)


class _JobThreadWarning(Warning, metaclass=_InJobThread):
    """Category of the filter that sends each warning of a job's thread to ``showwarning``."""


#: An ``always`` filter that only a job's thread matches; the GUI thread's filters stay as they are.
_JOB_FILTER = ("always", None, _JobThreadWarning, None, 0)


class _JobWarnings:
    """Send the warnings raised in this thread, while the job runs, to ``sink(showwarning args)``.

    The first job to start puts :data:`_JOB_FILTER` first in the filters and a
    ``showwarning`` hook that sends a job thread's warnings to its sink (and
    shows the others as before); the last job to end removes both.
    """

    _lock = threading.Lock()
    _running = 0
    _original_showwarning = staticmethod(warnings.showwarning)

    def __init__(self, sink: Callable[[tuple[Any, ...]], None]) -> None:
        self._sink = sink
        self._previous: Callable[[tuple[Any, ...]], None] | None = None

    def __enter__(self) -> None:
        cls = type(self)
        with cls._lock:
            if cls._running == 0:
                if warnings.showwarning is not _show_warning:
                    cls._original_showwarning = staticmethod(warnings.showwarning)
                warnings.filters.insert(0, _JOB_FILTER)  # type: ignore[attr-defined]  # a list (typeshed: Sequence)
                warnings._filters_mutated()  # type: ignore[attr-defined]
                warnings.showwarning = _show_warning
            cls._running += 1
        self._previous = getattr(_job_thread, "sink", None)
        _job_thread.sink = self._sink

    def __exit__(self, *exc_info: object) -> None:
        cls = type(self)
        _job_thread.sink = self._previous
        with cls._lock:
            cls._running -= 1
            if cls._running == 0:
                if _JOB_FILTER in warnings.filters:  # resetwarnings() may have removed it
                    warnings.filters.remove(_JOB_FILTER)  # type: ignore[attr-defined]  # a list, as above
                warnings._filters_mutated()  # type: ignore[attr-defined]
                if warnings.showwarning is _show_warning:  # keep a hook installed meanwhile
                    warnings.showwarning = cls._original_showwarning


def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: TextIO | None = None, line: str | None = None) -> None:
    """The ``showwarning`` hook of :class:`_JobWarnings`."""
    args = (message, category, filename, lineno, file, line)
    sink = getattr(_job_thread, "sink", None)
    if sink is not None:
        sink(args)
    else:
        _JobWarnings._original_showwarning(*args)


def _warn_again(args: tuple[Any, ...]) -> None:
    """Raise a job's warning (``showwarning`` arguments) again, in this (the GUI) thread."""
    message, category, filename, lineno = args[:4]
    warnings.warn_explicit(message, category, filename, lineno)


def _run_job(job: Job, progress: ProgressCallback) -> Generator[int, None, object]:
    """Generator shell around a plain core call: one yield (the first cancel point), then the job."""
    yield 0
    return job(progress)


#: Held while a job's thread is recorded or forgotten, and while :meth:`CoreWorker.interrupt`
#: raises in it: no exception is raised in a thread after its job has left the core call.
_INTERRUPT_LOCK = threading.Lock()
_set_async_exc = ctypes.pythonapi.PyThreadState_SetAsyncExc
_set_async_exc.argtypes = (ctypes.c_ulong, ctypes.c_void_p)
_set_async_exc.restype = ctypes.c_int


def _raise_in_thread(ident: int, exception: type[BaseException] | None) -> None:
    """Raise ``exception`` in thread ``ident`` at its next Python instruction (None: drop one asked
    for and not yet raised). CPython's ``PyThreadState_SetAsyncExc``; a running C call (a numpy
    product) finishes first."""
    _set_async_exc(ident, None if exception is None else id(exception))


class CoreWorker(GeneratorWorker):
    """Run ``job(progress)`` in a worker thread with cooperative cancel.

    Parameters
    ----------
    job : callable
        ``job(progress) -> result``; a core function with its inputs bound,
        e.g. ``lambda progress: check_study(study, progress=progress)``.
    """

    def __init__(self, job: Job) -> None:
        self._last_percent = 0  # the generator shell yields 0 % first
        self._done_event = threading.Event()
        self._job = job
        self._job_thread: int | None = None  # the thread in the core call, while it runs
        self._interrupted = False
        super().__init__(_run_job, self._call, self._progress)
        self.warned.connect(_warn_again)  # queued: runs on the GUI thread

    # ---- Public API

    @property
    def done(self) -> bool:
        """True once the worker thread has left :meth:`run` (or the job was never run)."""
        return self._done_event.is_set()

    def wait_done(self, timeout: float) -> bool:
        """Block up to ``timeout`` seconds until the thread has finished; True if it has."""
        return self._done_event.wait(timeout)

    def interrupt(self) -> None:
        """Stop a cancelled job that does not ask its progress callback: raise :class:`Cancelled`
        in its thread at its next Python instruction (once; after :meth:`quit`).

        For core work with long stretches between progress calls (the workspace certificate's
        polish: up to 0.8 s here) whose result is dropped anyway; the job ends as ``aborted``.
        """
        with _INTERRUPT_LOCK:
            if self._job_thread is not None and not self._interrupted and self.abort_requested:
                self._interrupted = True
                _raise_in_thread(self._job_thread, Cancelled)

    def start_in(self, pool: QThreadPool) -> None:
        """Start in ``pool`` now (superqt's :meth:`start` queues the start behind a 1 ms timer on
        the GUI thread, so after every event already waiting there, and uses the global pool)."""
        if self in self._worker_set:
            raise RuntimeError("This worker is already started!")
        self._worker_set.add(self)  # superqt's own bookkeeping: the worker lives until it finishes
        self._finished.connect(self._set_discard)
        pool.start(self)

    # ---- superqt hooks

    def work(self) -> object:
        try:
            return super().work()
        except Cancelled:
            # The core job honoured a False from the progress callback.
            self._abort_requested = True
            self.aborted.emit()
            return None

    def run(self) -> None:
        """superqt's ``WorkerBase.run``, with :class:`_JobWarnings` in place of superqt's capture."""
        try:
            self.started.emit()
            self._running = True
            try:
                with _JobWarnings(self.warned.emit):
                    result = self.work()
                    if isinstance(result, RuntimeError):
                        # superqt's sign that the worker was deleted under it: say so, emit nothing.
                        warnings.warn(f"RuntimeError in aborted thread: {result}", RuntimeWarning,
                                      stacklevel=2)
                        return
                if isinstance(result, Exception):
                    raise result
                if not self.abort_requested:
                    self.returned.emit(result)
            except Exception as exc:  # noqa: BLE001 - reported through ``errored``, as superqt does
                self.errored.emit(exc)
            self._running = False
            self.finished.emit()
            self._finished.emit(self)
        finally:
            self._done_event.set()

    # ---- Private API

    def _call(self, progress: ProgressCallback) -> object:
        """The job, in the worker thread, with the thread recorded for :meth:`interrupt`."""
        ident = threading.get_ident()
        with _INTERRUPT_LOCK:
            self._job_thread = ident
        try:
            return self._job(progress)
        finally:
            with _INTERRUPT_LOCK:
                self._job_thread = None
                _raise_in_thread(ident, None)  # asked for as the job returned: not raised later

    def _progress(self, done: int, total: int) -> bool:
        """The callback handed to the core job; runs in the worker thread."""
        if self.abort_requested:
            return False
        percent = int(100 * done / total) if total > 0 else 100
        percent = max(0, min(100, percent))
        if percent != self._last_percent:
            self._last_percent = percent
            self.yielded.emit(percent)
        return True


class JobRunner(QObject):
    """One background job at a time, reported through signals.

    A new :meth:`start` cancels the job that is running; anything a cancelled
    or superseded worker still sends is ignored.

    ``threads``: run the jobs in a pool of the runner's own with this many threads, started at
    once (the live verdict's: a cancelled job still finishing its step holds a thread, and the
    next job must not wait for it); None: superqt's global pool, as superqt starts a worker.
    """

    sig_job_started = Signal(str, str)
    """``(kind, label)``: a job has started."""
    sig_progress_changed = Signal(int)
    """Integer percentage of the running job."""
    sig_result_ready = Signal(str, object)
    """``(kind, result)``: the job returned."""
    sig_job_failed = Signal(str, object)
    """``(kind, exception)``: the job raised."""
    sig_job_cancelled = Signal(str)
    """``kind``: the job stopped after :meth:`cancel`."""
    sig_busy_changed = Signal(bool)
    """True while a job runs."""

    def __init__(self, parent: QObject | None = None, *, threads: int | None = None) -> None:
        super().__init__(parent)
        self._pool: QThreadPool | None = None
        if threads is not None:
            self._pool = QThreadPool(self)
            self._pool.setMaxThreadCount(max(1, int(threads)))
        self._worker: CoreWorker | None = None
        self._kind = ""
        self._interruptible = False
        self._closing = False
        #: Workers asked to stop whose threads may still be finishing.
        self._stopping: list[CoreWorker] = []

    # ---- Public API

    @property
    def busy(self) -> bool:
        return self._worker is not None

    @property
    def kind(self) -> str:
        """The kind of the running (or last) job."""
        return self._kind

    @property
    def worker(self) -> CoreWorker | None:
        """The current worker (for tests and the status bar), or None."""
        return self._worker

    def start(self, kind: str, label: str, job: Job, *, interruptible: bool = False) -> CoreWorker:
        """Cancel any running job and start ``job`` in a worker thread.

        ``interruptible``: a cancel also stops the job between two of its progress calls
        (:meth:`CoreWorker.interrupt`), for core work that asks them seldom.
        """
        if self._closing:
            raise RuntimeError("the job runner has been shut down")
        self.cancel()
        worker = CoreWorker(job)
        worker.yielded.connect(self._on_yielded)
        worker.returned.connect(self._on_returned)
        worker.errored.connect(self._on_errored)
        # superqt types a signal without arguments as SigInst[None] (a slot taking None)
        worker.aborted.connect(self._on_aborted)  # type: ignore[arg-type]
        worker.finished.connect(self._on_finished)  # type: ignore[arg-type]
        self._worker = worker
        self._kind = kind
        self._interruptible = interruptible
        self.sig_job_started.emit(kind, label)
        self.sig_busy_changed.emit(True)
        if self._pool is None:
            worker.start()
        else:
            worker.start_in(self._pool)
        return worker

    def cancel(self) -> None:
        """Ask the running job to stop; it reports ``sig_job_cancelled`` when it has."""
        worker = self._worker
        if worker is None:
            return
        worker.quit()
        if self._interruptible:
            worker.interrupt()
        self._stopping.append(worker)
        self._worker = None
        self.sig_job_cancelled.emit(self._kind)
        self.sig_busy_changed.emit(False)

    def shutdown(self, timeout: float = 5.0) -> bool:
        """Stop every job and wait for the threads; True if they all ended within ``timeout`` s."""
        self.cancel()
        self._closing = True
        deadline = time.monotonic() + timeout
        for worker in self._stopping:
            # The pool may not have picked the worker up yet (superqt starts it
            # from a zero-delay timer): keep the event loop turning meanwhile.
            while not worker.wait_done(0.02):
                QCoreApplication.processEvents(QEventLoop.ProcessEventsFlag.AllEvents, 20)
                if time.monotonic() > deadline:
                    return False
        self._stopping = [w for w in self._stopping if not w.done]
        return True

    # ---- Private API

    def _is_current(self) -> bool:
        sender = self.sender()
        return (not self._closing and self._worker is not None
                and sender is self._worker.signals)

    @Slot(object)
    def _on_yielded(self, percent: object) -> None:
        if self._is_current():
            self.sig_progress_changed.emit(int(percent))  # type: ignore[call-overload]

    @Slot(object)
    def _on_returned(self, result: object) -> None:
        if self._is_current():
            self._worker = None
            self.sig_busy_changed.emit(False)
            self.sig_result_ready.emit(self._kind, result)

    @Slot(object)
    def _on_errored(self, exc: object) -> None:
        if self._is_current():
            self._worker = None
            self.sig_busy_changed.emit(False)
            self.sig_job_failed.emit(self._kind, exc)

    @Slot()
    def _on_aborted(self) -> None:
        # cancel() already reported the cancellation; nothing else to do.
        pass

    @Slot()
    def _on_finished(self) -> None:
        self._stopping = [w for w in self._stopping if not w.done and w.signals is not self.sender()]
