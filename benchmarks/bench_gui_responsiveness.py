"""How long the GUI's event loop stalls while results arrive and are drawn (issue 15, item 7).

A 10 ms heartbeat ``QTimer`` runs in the window's (GUI) thread; the longest gap
between two of its ticks is the longest freeze a user would feel. Measured:

(a) a live check of robot A after an edit (±a of joint 2 set to 0.5), and the
    edit-to-verdict latency (the edit until the banner shows FAIL);
(b) a workspace search and its accuracy map;
(c) an allocation, then an auto-fix;
(d) selecting each pose in the Results summary in turn;

(e) the live verdict above the live size, without a click: an imported UR5 at 3 levels (its
    corners first, then the full grid in the background) and robot A with 16 toleranced
    parameters, from an edit to the full grid's verdict;
(f) the window while robot A's workspace certificate runs in the live worker;

and, first, (0) the idle window: the gaps a loaded machine causes by itself. ``--hogs 2`` runs
two CPU-bound processes beside it for the whole run; ``--live-only`` measures (0), (a), (e), (f).

Run ``python benchmarks/bench_gui_responsiveness.py`` (``--samples N`` for the
workspace screen); it draws on the X server of ``$DISPLAY`` (xcb) when there is
one, e.g. ``xvfb-run -a -s "-screen 0 1600x1000x24" python benchmarks/...``, else
offscreen; ``QT_QPA_PLATFORM`` overrides. Prints the platform, then one line per scenario.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import statistics
import sys
import tempfile
import time
from collections.abc import Callable

os.environ.setdefault("QT_QPA_PLATFORM", "xcb" if os.environ.get("DISPLAY") else "offscreen")
if "--blas-threads" not in sys.argv:  # as `robotol` sets it for the window (robotol.app.cli)
    for _variable in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_variable, "1")

from PySide6.QtCore import QEventLoop, Qt, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication, QMessageBox  # noqa: E402

HEARTBEAT_MS = 10
#: How often :func:`spin_until` looks whether its condition holds, ms.
POLL_MS = 5
TIMEOUT_S = 300.0


class Heartbeat:
    """Ticks every :data:`HEARTBEAT_MS`; :meth:`longest_gap` since the last :meth:`reset`, s."""

    def __init__(self) -> None:
        self.ticks: list[float] = []
        self.timer = QTimer()
        self.timer.setTimerType(Qt.TimerType.PreciseTimer)
        self.timer.timeout.connect(lambda: self.ticks.append(time.perf_counter()))
        self.timer.start(HEARTBEAT_MS)

    def reset(self) -> None:
        self.ticks = [time.perf_counter()]

    def longest_gap(self) -> float:
        ticks = [*self.ticks, time.perf_counter()]
        return max((b - a for a, b in zip(ticks, ticks[1:], strict=False)), default=0.0)


def spin_until(done: Callable[[], bool], settle_s: float = 0.3) -> float:
    """Run the event loop until ``done()``, then ``settle_s`` more (drawing); returns when done, s.

    A real ``QEventLoop.exec()``, as the application's own loop: Python runs only in
    the slots and in a poll of ``done()`` every :data:`POLL_MS` (a Python loop around
    ``processEvents`` would itself compete for the GIL with the worker threads).
    """
    start = time.perf_counter()
    loop = QEventLoop()
    finished: list[float] = []

    def poll() -> None:
        now = time.perf_counter()
        if not finished and done():
            finished.append(now)
        if finished and now - finished[0] >= settle_s:
            loop.quit()
        elif now - start > TIMEOUT_S:
            loop.quit()

    timer = QTimer()
    timer.timeout.connect(poll)
    timer.start(POLL_MS)
    poll()
    if loop.isRunning() or not (finished and settle_s <= 0):
        loop.exec()
    timer.stop()
    if not finished:
        raise TimeoutError("the job did not finish")
    return finished[0] - start


def _hog() -> None:
    """A CPU-bound process: spins until it is terminated."""
    x = 0
    while True:
        x = (x * 1103515245 + 12345) % 2147483648


def _edit_latencies(window: object, repeats: int) -> tuple[list[float], float, str]:
    """Edit ±a of joint 2 to 0.5 (FAIL) and undo it (PASS), ``repeats`` times: each edit's
    latency to the banner's FAIL, s; the longest heartbeat gap meanwhile, s; the last text."""
    model = window.dh_model  # type: ignore[attr-defined]
    column = next(c for c in range(model.columnCount())
                  if model.headerData(c, Qt.Orientation.Horizontal).startswith("±a"))
    heart = Heartbeat()
    latencies, gaps, text = [], [], ""
    for _ in range(repeats):
        heart.reset()
        model.setData(model.index(1, column), "0.5", Qt.ItemDataRole.EditRole)
        # spin_until's own clock stops when the banner turns (not after its settling time).
        latencies.append(spin_until(lambda: window.live_banner.state == "fail"))  # type: ignore[attr-defined]
        gaps.append(heart.longest_gap())
        text = window.live_banner.label.text()  # type: ignore[attr-defined]
        window.document.undo_stack.undo()  # type: ignore[attr-defined]
        spin_until(lambda: not window.live.pending)  # type: ignore[attr-defined]
    heart.timer.stop()
    return latencies, max(gaps), text


def _full_verdict_after_edit(window: object, heart: Heartbeat) -> tuple[float, float, str]:
    """Widen the first toleranced parameter by 1 % and time the full grid's verdict, s."""
    from robotol.core.model import Tolerance

    project = window.document.project  # type: ignore[attr-defined]
    robot = project.main.robot
    pid, tol = next(iter(robot.tolerances().items()))
    heart.reset()
    window.document.apply(project.replace_study(0, project.main.with_robot(  # type: ignore[attr-defined]
        robot.with_tolerances({pid: Tolerance(tol.lower * 1.01, tol.upper * 1.01)}))), "widen")
    seconds = spin_until(lambda: not window.live.pending  # type: ignore[attr-defined]
                         and window.live_banner.state not in ("checking", "corners"))  # type: ignore[attr-defined]
    return seconds, heart.longest_gap(), window.live_banner.label.text()  # type: ignore[attr-defined]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=20_000, help="workspace screen poses")
    parser.add_argument("--blas-threads", action="store_true",
                        help="leave BLAS its own threads (the window limits it to one)")
    parser.add_argument("--hogs", type=int, default=0, help="CPU-bound processes run beside it")
    parser.add_argument("--repeats", type=int, default=5, help="edits timed in (a)")
    parser.add_argument("--live-only", action="store_true", help="only (0), (a), (e) and (f)")
    parser.add_argument("--ur5", default=None, metavar="PROJECT",
                        help="the imported UR5 (robotol import ur5_robot.urdf --base world --tip tool0); "
                             "default: imported from example-robot-data here")
    args = parser.parse_args(argv)
    hogs = [multiprocessing.Process(target=_hog, daemon=True) for _ in range(args.hogs)]
    for hog in hogs:
        hog.start()
    try:
        return _run(args)
    finally:
        for hog in hogs:
            hog.terminate()
            hog.join()


def _run(args: argparse.Namespace) -> int:

    app = QApplication.instance() or QApplication(sys.argv[:1])
    from robotol.app.gui.main_window import MainWindow
    from robotol.app.gui.settings import AppSettings, use_settings_folder
    from robotol.app.gui.startup import configure_application

    configure_application(app)  # as run_gui does: the GIL switch interval of the application
    # The benchmark's settings (its 20,000 workspace poses, the live check) never reach the user's.
    use_settings_folder(tempfile.mkdtemp(prefix="robotol-bench-"))
    settings = AppSettings()
    settings.live_check = True
    window = MainWindow("sample:robot-a", settings)
    window.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    window.resize(1400, 900)
    window.show()
    window.show_tab("Results")
    heart = Heartbeat()
    spin_until(lambda: not window.live.pending, settle_s=1.0)  # the verdict of the project as opened
    from robotol.app.gui.workers import freeze_startup_objects

    freeze_startup_objects()  # as run_gui does a few seconds after the window opens
    print(f"platform {app.platformName()}, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}, "
          f"{args.hogs} CPU hog(s) beside it")
    print(f"{'scenario':<44} {'longest gap':>12}  notes")
    heart.reset()
    spin_until(lambda: True, settle_s=2.0)
    print(f"{'(0) idle window, 2 s (the noise floor)':<44} {heart.longest_gap() * 1000:>9.0f} ms")

    # (a) a live check after an edit, typed on the Robot sheet
    window.show_tab("Robot")
    spin_until(lambda: True)
    latencies, gap, text = _edit_latencies(window, args.repeats)
    print(f"{'(a) live check of robot A after an edit':<44} {gap * 1000:>9.0f} ms  edit to verdict "
          f"median {statistics.median(latencies) * 1000:.0f} ms, max {max(latencies) * 1000:.0f} ms "
          f"({len(latencies)} edits: {' '.join(f'{x * 1000:.0f}' for x in latencies)}; {text})")

    # (f) the window while the certificate of robot A runs in the live worker
    heart.reset()
    window.live.check_now()
    spin_until(lambda: window.live_banner.state == "certifying", settle_s=5.0)
    print(f"{'(f) 5 s of the live certificate of robot A':<44} {heart.longest_gap() * 1000:>9.0f} ms  "
          f"({window.live_banner.label.text()})")
    window.live.cancel()

    # (e) above the live size: the corners first, the full grid in the background
    for name, path in (("UR5 (imported), 3 levels", args.ur5 or _ur5_project()),
                       ("robot A, 16 toleranced parameters", _robot_a_16())):
        window.open_path(path)
        spin_until(lambda: not window.live.pending
                   and window.live_banner.state not in ("checking", "corners"))
        seconds, gap, text = _full_verdict_after_edit(window, heart)
        check = window.jobs.results.check[1]
        print(f"{'(e) ' + name:<44} {gap * 1000:>9.0f} ms  edit to the full grid's verdict "
              f"{seconds:.2f} s, {check.combinations:,} combinations ({text})")
        window.live.cancel()
    if args.live_only:
        window.live.shutdown()
        window.runner.shutdown()
        window.autosaver.stop()
        heart.timer.stop()
        window.close()
        return 0
    window.open_path("sample:robot-a")
    spin_until(lambda: not window.live.pending)

    # (b) a workspace search and its map
    window.set_workspace_samples(args.samples)
    maps: list[object] = []
    window.sig_accuracy_map_ready.connect(maps.append)
    heart.reset()
    window.run_workspace()
    seconds = spin_until(lambda: bool(maps) and not window.runner.busy)
    print(f"{'(b) workspace search + map':<44} {heart.longest_gap() * 1000:>9.0f} ms  "
          f"job {seconds:.2f} s, {args.samples:,} poses")

    # (c) an allocation, then an auto-fix
    for name, run, signal in (("allocation", window.run_allocate, window.sig_allocation_ready),
                              ("auto-fix", window.run_autofix, window.sig_autofix_ready)):
        got: list[object] = []
        signal.connect(got.append)
        heart.reset()
        run()
        seconds = spin_until(lambda got=got: bool(got) and not window.runner.busy)
        print(f"{'(c) ' + name:<44} {heart.longest_gap() * 1000:>9.0f} ms  job {seconds:.2f} s")

    # (d) selecting each pose in the Results summary
    window.show_tab("Results")
    panel = window.results_panel.build()
    spin_until(lambda: True)
    gaps = []
    for pose in range(panel.summary.rowCount()):
        heart.reset()
        panel.summary.selectRow(pose)
        spin_until(lambda pose=pose: panel.current_pose == pose, settle_s=0.3)
        gaps.append(heart.longest_gap())
    worst = max(gaps, default=0.0)
    print(f"{'(d) select each pose in the Results summary':<44} {worst * 1000:>9.0f} ms  "
          f"{len(gaps)} poses, median {sorted(gaps)[len(gaps) // 2] * 1000:.0f} ms, each "
          f"{' '.join(f'{g * 1000:.0f}' for g in gaps)}")

    window.live.shutdown()
    window.runner.shutdown()
    window.autosaver.stop()
    heart.timer.stop()
    window.close()
    del app
    return 0


def _ur5_project() -> str:
    """The UR5 of example-robot-data imported as ``robotol import`` does, in a temporary folder."""
    import tempfile

    from robotol.app.cli import main as cli_main

    prefix = os.path.join(sys.prefix, "lib", f"python{sys.version_info[0]}.{sys.version_info[1]}",
                          "site-packages", "cmeel.prefix", "share", "example-robot-data")
    urdf = os.path.join(prefix, "robots", "ur_description", "urdf", "ur5_robot.urdf")
    out = os.path.join(tempfile.mkdtemp(prefix="bench-ur5-"), "ur5.robotol.json")
    cli_main(["import", urdf, "-o", out, "--base", "world", "--tip", "tool0"])
    return out


def _robot_a_16() -> str:
    """Robot A with the twists of joints 1-4 toleranced too (±0.01°): 16 toleranced parameters."""
    import math
    import tempfile

    from robotol.core.io.project import load_project, save_project
    from robotol.core.model import Tolerance

    project = load_project("sample:robot-a")
    robot = project.main.robot.with_tolerances(
        {f"alpha{i}": Tolerance.symmetric(math.radians(0.01)) for i in range(1, 5)})
    out = os.path.join(tempfile.mkdtemp(prefix="bench-a16-"), "robot-a-16.robotol.json")
    save_project(project.replace_study(0, project.main.with_robot(robot)), out)
    return out


if __name__ == "__main__":
    sys.exit(main())
