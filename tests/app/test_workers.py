"""The worker bridge: a core job's progress callback onto superqt's signals."""

from __future__ import annotations

import threading
import time
import warnings

import pytest

from robotol.app.gui.workers import CoreWorker, JobRunner
from robotol.core.io.project import load_project
from robotol.core.progress import Cancelled, report
from robotol.core.serial.check import check_study


def _counting_job(steps: int, pause: float = 0.0):
    """A job shaped like a core function: reports ``steps`` times through ``report``."""

    def job(progress):
        for k in range(steps + 1):
            report(progress, k, steps)
            if pause:
                time.sleep(pause)
        return "done"

    return job


def test_progress_bridge_synchronously_throttles_to_integer_percent():
    # (a) no thread: drive the callback the core job would call.
    worker = CoreWorker(_counting_job(10))
    emitted = []
    worker.yielded.connect(emitted.append)
    for done in range(0, 10_001):
        assert worker._progress(done, 10_000) is True
    assert emitted == list(range(1, 101))  # once per integer percent, never per step
    worker.quit()
    assert worker._progress(10_000, 10_000) is False
    with pytest.raises(Cancelled):
        report(worker._progress, 1, 2)


def test_worker_returns_result_and_reports_progress(qtbot):
    # (b) one threaded run: progress then the result, on the GUI thread.
    worker = CoreWorker(_counting_job(200))
    progress, returned = [], []
    worker.yielded.connect(progress.append)
    worker.returned.connect(returned.append)
    with qtbot.waitSignals([worker.returned, worker.finished], timeout=5000):
        worker.start()
    assert returned == ["done"]
    assert progress[-1] == 100
    assert progress == sorted(set(progress))


def _spy(progress, calls):
    """``progress``, recording each call's ``done`` in ``calls`` before it is answered."""

    def spied(done, total):
        calls.append(done)
        return progress(done, total)

    return spied


def test_quit_gives_aborted_and_never_returned(qtbot):
    # (c) cancel: the core job sees False, raises Cancelled, the worker says aborted.
    started = threading.Event()
    calls = []

    def job(progress):
        started.set()
        for k in range(100_000):
            report(_spy(progress, calls), k, 100_000)
            time.sleep(0.001)
        return "finished anyway"

    worker = CoreWorker(job)
    returned, errored = [], []
    worker.returned.connect(returned.append)
    worker.errored.connect(errored.append)
    with qtbot.waitSignal(worker.started, timeout=5000):
        worker.start()
    assert started.wait(5)
    with qtbot.waitSignals([worker.aborted, worker.finished], timeout=5000):
        worker.quit()
        asked = len(calls)
    # The job stops at its first progress call after quit() (a call already under way counts).
    assert len(calls) <= asked + 1
    assert calls[-1] < 100_000 - 1
    assert returned == []
    assert errored == []


def test_job_error_is_errored_with_the_exception(qtbot):
    def job(progress):
        raise ValueError("robot 'x' has no survey poses to check")

    worker = CoreWorker(job)
    with qtbot.waitSignal(worker.errored, timeout=5000) as blocker:
        worker.start()
    assert isinstance(blocker.args[0], ValueError)
    assert "no survey poses" in str(blocker.args[0])


def test_real_check_cancelled_at_its_next_progress_call(qtbot):
    # Robot A at 4 levels: 16.7 million combinations per pose, ~4 s for the ten poses.
    study = load_project("sample:robot-a").main
    calls = []
    worker = CoreWorker(lambda progress: check_study(study, levels=4, progress=_spy(progress, calls)))
    percents, returned = [], []
    worker.yielded.connect(percents.append)
    worker.returned.connect(returned.append)
    worker.start()
    qtbot.waitUntil(lambda: bool(percents) and percents[-1] >= 5, timeout=10_000)
    with qtbot.waitSignal(worker.aborted, timeout=5000):
        worker.quit()
        asked = len(calls)
    qtbot.waitUntil(lambda: worker.done, timeout=5000)
    assert len(calls) <= asked + 1  # no block of combinations is computed after the cancel
    assert returned == []
    assert percents[-1] < 100


def test_runner_new_job_cancels_the_old_and_drops_its_result(qtbot):
    runner = JobRunner()
    results, cancelled = [], []
    runner.sig_result_ready.connect(lambda kind, result: results.append((kind, result)))
    runner.sig_job_cancelled.connect(cancelled.append)
    first = runner.start("slow", "slow job", _counting_job(2000, pause=0.001))
    second = runner.start("fast", "fast job", _counting_job(10))
    qtbot.waitUntil(lambda: bool(results), timeout=5000)
    qtbot.waitUntil(lambda: first.done and second.done, timeout=5000)
    assert results == [("fast", "done")]
    assert cancelled == ["slow"]
    assert not runner.busy


def test_runner_shutdown_stops_a_running_job(qtbot):
    runner = JobRunner()
    worker = runner.start("slow", "slow job", _counting_job(100_000, pause=0.001))
    qtbot.waitUntil(lambda: worker.is_running, timeout=5000)
    assert runner.shutdown(timeout=5.0)
    assert worker.done
    with pytest.raises(RuntimeError, match="shut down"):
        runner.start("late", "late job", _counting_job(1))


def _warning_job(progress):
    warnings.warn("the tolerance of d1 looks odd", UserWarning, stacklevel=1)
    return "done"


#: The line of the warning in :func:`_warning_job`.
WARNING_LINE = _warning_job.__code__.co_firstlineno + 1


def test_a_jobs_warning_is_raised_again_on_the_gui_thread(qtbot):
    worker = CoreWorker(_warning_job)
    returned = []
    worker.returned.connect(returned.append)
    with pytest.warns(UserWarning, match="tolerance of d1 looks odd") as record:
        with qtbot.waitSignal(worker.finished, timeout=5000):
            worker.start()
    assert len(record) == 1
    assert (record[0].filename, record[0].lineno) == (__file__, WARNING_LINE)  # the job's own place
    assert returned == ["done"]  # a warning does not stop the job

    shown_in = []
    worker = CoreWorker(_warning_job)
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = lambda *args: shown_in.append(threading.current_thread())
        with qtbot.waitSignal(worker.finished, timeout=5000):
            worker.start()
    assert shown_in == [threading.main_thread()]


def test_a_jobs_warning_fails_under_an_error_filter(qtbot):
    worker = CoreWorker(_warning_job)
    returned = []
    worker.returned.connect(returned.append)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # what pytest's filterwarnings = error does
        with qtbot.capture_exceptions() as exceptions:
            with qtbot.waitSignal(worker.finished, timeout=5000):
                worker.start()
    assert [type(exc) for _, exc, _ in exceptions] == [UserWarning]
    assert "tolerance of d1 looks odd" in str(exceptions[0][1])
    assert returned == ["done"]


def test_gui_thread_warning_filters_hold_while_a_job_runs(qtbot):
    # superqt's own capture put an "always" filter first while any worker ran.
    started, release = threading.Event(), threading.Event()

    def job(progress):
        started.set()
        release.wait(10)
        return "done"

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        before = list(warnings.filters)
        worker = CoreWorker(job)
        worker.start()
        try:
            qtbot.waitUntil(started.is_set, timeout=5000)
            with pytest.raises(UserWarning, match="on the GUI thread"):
                warnings.warn("on the GUI thread", UserWarning, stacklevel=1)
        finally:
            release.set()
        qtbot.waitUntil(lambda: worker.done, timeout=5000)
        assert warnings.filters == before


def _silent_job(started: threading.Event, spins: list[int]):
    """A pure-Python loop that never asks its progress (as the certificate's polish), for 10 s."""

    def job(progress):
        started.set()
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:
            spins[0] += 1
        return "ran to its end"

    return job


def test_an_interruptible_job_stops_between_its_progress_calls(qtbot):
    """A cancel interrupts a job that never asks its progress: aborted within a second (not 10 s),
    and the thread runs the next job unharmed (no exception left pending in it)."""
    runner = JobRunner(threads=1)  # one thread: the next job runs in the interrupted one
    started, spins = threading.Event(), [0]
    results, cancelled = [], []
    runner.sig_result_ready.connect(lambda kind, result: results.append((kind, result)))
    runner.sig_job_cancelled.connect(cancelled.append)
    worker = runner.start("silent", "a loop", _silent_job(started, spins), interruptible=True)
    qtbot.waitUntil(started.is_set, timeout=5000)
    aborted = []
    worker.aborted.connect(lambda: aborted.append(True))
    begun = time.monotonic()
    runner.cancel()
    assert worker.wait_done(5.0)
    assert time.monotonic() - begun < 1.0
    qtbot.waitUntil(lambda: bool(aborted), timeout=5000)
    after = spins[0]
    runner.start("next", "after it", _counting_job(50))
    qtbot.waitUntil(lambda: bool(results), timeout=5000)
    assert results == [("next", "done")]
    assert spins[0] == after                                # the loop did not go on
    assert cancelled == ["silent"]
    assert runner.shutdown()


def test_a_job_not_marked_interruptible_is_only_asked_to_stop(qtbot):
    """Without ``interruptible`` a cancel only asks (the next progress call answers False)."""
    runner = JobRunner(threads=2)
    started, spins = threading.Event(), [0]
    worker = runner.start("silent", "a loop", _silent_job(started, spins))
    qtbot.waitUntil(started.is_set, timeout=5000)
    runner.cancel()
    assert not worker.wait_done(0.3)                        # still looping: nothing interrupts it
    results = []
    runner.sig_result_ready.connect(lambda kind, result: results.append(result))
    runner.start("next", "beside it", _counting_job(20))    # its own pool's second thread
    qtbot.waitUntil(lambda: bool(results), timeout=2000)
    assert results == ["done"]
    worker.interrupt()                                      # the test's own clean-up: stop the loop
    assert worker.wait_done(5.0)
    assert runner.shutdown()
