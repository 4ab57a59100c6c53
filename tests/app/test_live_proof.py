"""The proof in the window (issue 24 item 5, issue 23 item 3, issue 27 item 1).

The live verdict follows the project's scope as ``robotol check`` does: the survey verdict first,
then, in workspace scope, the certificate in the background with its boxes, ending CERTIFIED,
FAILS (with its pose) or NOT PROVEN; an edit restarts it. The robots here are a two-link arm
whose certificate decides in a few boxes, so each test takes about a second.
"""

from __future__ import annotations

import contextlib
import io
import json
from dataclasses import replace

import pytest
from PySide6.QtCore import QPoint, Qt
from PySide6.QtWidgets import QMessageBox

from robotol.app.gui import live_check
from robotol.app.gui.live_check import (
    CERTIFIED,
    CERTIFYING,
    CORNERS,
    FAIL,
    NOT_PROVEN,
    STATE_STYLES,
)
from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.settings import AppSettings
from robotol.core.io.project import load_project, save_project
from robotol.core.model import DHJoint, RobotStudy, SerialRobot, Tolerance

LIVE_MS = 60_000

#: q1's tolerance (rad) of the two-link arm: certified, failing at full reach only, and not
#: proven: its worst pose is 0.99965 mm, 0.035 % below r, and its bound 1.00016 mm stays above r
#: however many boxes (the linearisation's remainder, quadratic in the tolerance, is that gap).
ROOMY, REACH_FAILS, TIGHT = 0.0005, 0.0015, 0.001011


def two_link(q1: float, a1: float = 0.05) -> RobotStudy:
    """A planar arm, a1 = a2 = 500 mm, q1 in ±1 rad, q2 in [0.3, 2.5] rad; r = 1 mm; two folded
    survey poses (so the survey passes whatever the reach does)."""
    first = DHJoint(a=500.0, qlim=(-1.0, 1.0), tolerances={"q": Tolerance.symmetric(q1),
                                                            "a": Tolerance.symmetric(a1)})
    second = DHJoint(a=500.0, qlim=(0.3, 2.5))
    return RobotStudy(SerialRobot("two-link", (first, second)), 1.0, ((0.0, 2.5), (0.5, 2.0)))


def project_file(tmp_path, study: RobotStudy | None = None, name: str = "arm", **check) -> str:
    """A project of ``study`` (robot A's by default) with ``check`` settings, saved."""
    project = load_project("sample:robot-a")
    project = replace(project, name=name, studies=(study,) if study is not None else project.studies,
                      check=replace(project.check, **check))
    path = tmp_path / f"{name}.robotol.json"
    save_project(project, path)
    return str(path)


def open_window(qtbot, path: str, budget: int = 2000) -> MainWindow:
    AppSettings().live_check = True
    win = MainWindow(path, AppSettings())
    win.live.certificate_budget = budget
    qtbot.addWidget(win)
    win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    win.show()
    qtbot.waitExposed(win)
    return win


@pytest.fixture
def windows(qtbot):
    opened: list[MainWindow] = []
    yield opened
    for win in opened:
        win.live.shutdown()
        win.runner.shutdown()


def wait_state(qtbot, window, *states):
    qtbot.waitUntil(lambda: not window.live.proving and window.live_banner.state in states,
                    timeout=LIVE_MS)


def test_the_window_certifies_by_itself_and_an_edit_restarts_the_certificate(qtbot, tmp_path, windows):
    window = open_window(qtbot, project_file(tmp_path, two_link(ROOMY)))
    windows.append(window)
    seen: list[str] = []
    window.live.sig_state_changed.connect(lambda state: seen.append(state.state))
    proofs: list[object] = []
    window.live.sig_verification_ready.connect(lambda study, v: proofs.append(v))
    wait_state(qtbot, window, CERTIFIED)
    text = window.live_banner.label.text()
    assert text.startswith("CERTIFIED over the workspace: bound ")
    assert text.endswith(f"({proofs[-1].certificate.boxes_examined:,} box)"
                         if proofs[-1].certificate.boxes_examined == 1 else "boxes)")
    assert CERTIFYING in seen  # the survey verdict came first, with the certificate running
    assert proofs[-1].verdict == "certified"

    # An edit cancels the running certificate and starts another of the edited robot.
    window.live.certificate_budget = 200_000
    project = window.document.project
    window.document.apply(project.replace_study(0, two_link(REACH_FAILS)), "loosen q1")
    qtbot.waitUntil(lambda: window.live_banner.state == CERTIFYING and window.live.proving,
                    timeout=LIVE_MS)
    assert window.live_banner.label.text().startswith("PASS ")  # the survey poses hold
    qtbot.waitUntil(lambda: "certifying the workspace: " in
                    window.live_banner.label.text(), timeout=LIVE_MS)  # the certificate runs
    wait_state(qtbot, window, FAIL)
    text = window.live_banner.label.text()
    assert text.startswith("FAILS over the workspace: ")
    assert proofs[-1].verdict == "fails"
    assert proofs[-1].check.passed  # the survey passes: only the workspace fails
    # One click on the chip shows the failing pose (not a survey pose: named in the status bar).
    qtbot.mouseClick(window.live_banner.label, Qt.MouseButton.LeftButton, pos=QPoint(5, 5))
    message = window.statusBar().currentMessage()
    assert message.startswith("Failing pose of the workspace: q = (")
    assert window.live_banner.shown.q == proofs[-1].certificate.worst.q


def test_not_proven_states_its_bound_and_is_never_worded_or_coloured_as_a_failure(qtbot, tmp_path,
                                                                                windows):
    window = open_window(qtbot, project_file(tmp_path, two_link(TIGHT, 0.0)), budget=4)
    windows.append(window)
    wait_state(qtbot, window, NOT_PROVEN)
    text = window.live_banner.label.text()
    assert text.startswith("NOT PROVEN: bound ")
    assert "% above r = 1 mm; no pose above r found" in text
    assert "FAIL" not in text.upper().replace("NOT PROVEN", "")
    style = window.live_banner.label.styleSheet()
    assert style == STATE_STYLES[NOT_PROVEN]
    assert "#b00020" not in style  # not the failure's red
    assert "#1a7f37" not in style  # nor the proof's green


def test_a_survey_failure_chip_selects_its_pose_in_the_results(qtbot, tmp_path, windows):
    study = two_link(0.004)  # the survey poses fail: no certificate is needed for the verdict
    window = open_window(qtbot, project_file(tmp_path, study))
    windows.append(window)
    wait_state(qtbot, window, FAIL)
    check = window.jobs.results.check[1]
    assert window.live_banner.label.text().startswith(f"FAIL {check.max_distance:.6f} mm at pose "
                                                      f"{check.worst_pose + 1}")
    assert window.live_banner.shown.pose == check.worst_pose
    window.live_banner.label.sig_clicked.emit()
    assert window.tabs.currentWidget() is window.tabs.tab("Results")
    panel = window.results_panel.panel
    assert panel.summary.currentRow() == check.worst_pose
    qtbot.waitUntil(lambda: panel.current_pose == check.worst_pose, timeout=LIVE_MS)


def test_the_windows_check_gives_the_combined_verdict_of_robotol_check(qtbot, tmp_path, windows):
    from robotol.app.cli import main as cli_main

    window = None
    for q1, budget in ((ROOMY, 2000), (TIGHT, 4)):
        study = two_link(q1, 0.0 if q1 == TIGHT else 0.05)
        path = project_file(tmp_path, study, name=f"arm{budget}")
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            code = cli_main(["check", path, "--json", "--budget", str(budget)])
        cli = json.loads(out.getvalue())
        assert cli["scope"] == "workspace"  # automatic: the arm has joint ranges
        if window is None:
            window = open_window(qtbot, path, budget)
            windows.append(window)
            window.set_live_check(False)
        else:
            window.document.apply(window.document.project.replace_study(0, study), "next case")
        window.jobs.certificate_budget = budget
        with qtbot.waitSignal(window.jobs.sig_verification_ready, timeout=LIVE_MS) as blocker:
            window.action_check.trigger()  # F5
        verification = blocker.args[1]
        assert verification.verdict == cli["combined_verdict"]
        assert verification.exit_code == code
        assert verification.scope == "workspace"
        assert window.live_banner.label.toolTip().startswith(window.live_banner.shown.text)


def test_above_the_live_size_the_corners_come_first_then_the_full_grid(qtbot, tmp_path, windows,
                                                                        monkeypatch):
    monkeypatch.setattr(live_check, "LIVE_FAST_COMBINATIONS", 10)
    window = open_window(qtbot, project_file(tmp_path, name="a", scope="survey"))
    windows.append(window)
    seen: list[str] = []
    window.live.sig_state_changed.connect(lambda state: seen.append(state.text))
    checks: list[int] = []
    window.live.sig_check_ready.connect(lambda study, check: checks.append(check.levels))
    qtbot.waitUntil(lambda: 3 in checks, timeout=LIVE_MS)
    corners = [text for text in seen if "corners, 2 levels" in text]
    assert corners, seen
    assert checks[:2] == [2, 3]  # the corners' exact verdict first, then the full grid
    assert window.jobs.results.check[1].levels == 3


def test_over_the_settings_budget_only_the_corners_are_checked_and_labelled(qtbot, tmp_path, windows):
    window = open_window(qtbot, project_file(tmp_path, name="a", max_combinations=100_000, scope="survey"))
    windows.append(window)
    wait_state(qtbot, window, CORNERS)
    text = window.live_banner.label.toolTip()
    assert text.startswith("PASS 0.")
    assert "corners, 2 levels" in text
    assert "over the budget of 100,000 (Settings: Combination budget)" in text
    assert window.jobs.results.check[1].levels == 2


def _full_grid_verdict(qtbot, window):
    """Wait for the full grid's verdict at the survey poses (the certificate may follow)."""
    checks: list[object] = []
    window.live.sig_check_ready.connect(lambda study, check: checks.append(check))
    qtbot.waitUntil(lambda: any(c.levels == 3 for c in checks) and not window.live.pending,
                    timeout=LIVE_MS)
    return checks


def test_an_imported_ur5_at_3_levels_gets_its_full_verdict_without_a_click(qtbot, tmp_path, windows):
    from robotol.core.io.urdf import import_urdf, urdf_project
    from robotol.core.serial.check import check_study
    from tests.core.test_urdf import robots_dir

    imported = import_urdf(robots_dir() / "ur_description/urdf/ur5_robot.urdf", "world", "tool0")
    project = urdf_project(imported, "ur5_robot.urdf")
    path = tmp_path / "ur5.robotol.json"
    save_project(project, path)
    window = open_window(qtbot, str(path), budget=1)
    windows.append(window)
    checks = _full_grid_verdict(qtbot, window)
    assert [c.levels for c in checks] == [2, 3]  # the corners first: 71.7 million combinations
    full = checks[-1]
    assert full.combinations == 3 ** 15 * len(project.main.poses)
    assert full == check_study(project.main, levels=3)  # the incremental check's, exact
    assert window.live_banner.state in (CERTIFYING, CERTIFIED, NOT_PROVEN, FAIL)
    assert window.live_banner.label.text().startswith(f"PASS {full.max_distance:.6f} mm" if full.passed
                                                      else "FAIL")


def test_robot_a_with_16_toleranced_parameters_gets_its_full_verdict_without_a_click(qtbot, tmp_path,
                                                                                   windows):
    import math

    project = load_project("sample:robot-a")
    robot = project.main.robot.with_tolerances(
        {f"alpha{i}": Tolerance.symmetric(math.radians(0.01)) for i in range(1, 5)})
    study = replace(project.main.with_robot(robot), poses=project.main.poses[:2])
    window = open_window(qtbot, project_file(tmp_path, study, name="a16"), budget=1)
    windows.append(window)
    checks = _full_grid_verdict(qtbot, window)
    assert [c.levels for c in checks] == [2, 3]
    assert checks[-1].combinations == 2 * 3 ** 16  # 43 million per pose, within the Settings' budget


def test_nothing_in_the_app_calls_the_certificate_directly():
    """The window, the CLI and the report verify through robotol.core.verification.verify_study."""
    import pathlib

    import robotol.app

    root = pathlib.Path(robotol.app.__file__).parent
    calls = [f"{path.relative_to(root)}" for path in root.rglob("*.py")
             if any(name in path.read_text(encoding="utf-8")
                    for name in ("certify_workspace(", "certify_study("))]
    assert calls == []
    uses = [path.name for path in root.rglob("*.py") if "verify_study(" in path.read_text(encoding="utf-8")]
    assert {"live_check.py", "check.py"} <= set(uses)  # the window (live and F5) and the CLI
    assert "check_then_verify(" in (root / "gui" / "jobs.py").read_text(encoding="utf-8")
