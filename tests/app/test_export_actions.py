"""File → Export to Excel / design report, and "Export table as CSV…" on the result tables.

Each export is driven as a user would (the menu action or the table's context
action, a save dialog answered with a temporary path), runs in the window's
worker, and the file it writes is read back and compared with an independent
run of the core (the exact check, the project's own values).
"""

from __future__ import annotations

import csv
import math
from dataclasses import replace

import numpy as np
import pytest
from openpyxl import load_workbook
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QFileDialog, QMessageBox

import robotol.core.serial.check
from robotol.app.gui.exports import CSV_ACTION_TEXT
from robotol.app.gui.main_window import MainWindow
from robotol.app.gui.panels import header_texts
from robotol.app.gui.settings import AppSettings
from robotol.core.io.project import load_project, save_project
from robotol.core.model import Tolerance, is_angular
from robotol.core.serial.check import check_study
from robotol.core.serial.kinematics import tool_position

#: The worker may need this long for robot A's 531,441 combinations (about 10 s here).
LONG_JOB_MS = 120_000


@pytest.fixture
def open_window(qtbot):
    """``open_window(levels)``: the window on robot A with the check at ``levels`` per parameter."""
    windows = []

    def make(levels: int = 2) -> MainWindow:
        project = load_project("sample:robot-a")
        check = replace(project.check, levels=levels, scope="survey")  # the report at the survey poses
        win = MainWindow(replace(project, check=check), AppSettings())
        qtbot.addWidget(win)
        win.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
        win.show()
        qtbot.waitExposed(win)
        windows.append(win)
        return win

    yield make
    for win in windows:
        win.runner.shutdown()


@pytest.fixture
def save_dialog(monkeypatch):
    """``save_dialog(path, chosen_filter)``: the next save dialogs answer ``path``; returns their calls."""
    calls = []

    def answer(path, chosen=""):
        def fake(*args, **kwargs):
            calls.append(args)
            return str(path), chosen

        monkeypatch.setattr(QFileDialog, "getSaveFileName", fake)
        return calls

    return answer


def _sheet(book, name):
    """The first table of a sheet as dicts by header (below any caption, up to an empty row)."""
    rows = list(book[name].iter_rows(values_only=True))
    start = next(k for k, row in enumerate(rows) if len(row) > 1 and all(cell is not None for cell in row))
    header = rows[start]
    table = []
    for row in rows[start + 1:]:
        if not row or row[0] is None:
            break
        table.append(dict(zip(header, row, strict=False)))
    return table


def _file_action(window, text):
    file_menu = window.menuBar().actions()[0].menu()
    return next(a for a in file_menu.actions() if a.text() == text)


def _csv_action(view):
    assert view.contextMenuPolicy() == Qt.ContextMenuPolicy.ActionsContextMenu
    return next(a for a in view.actions() if a.text() == CSV_ACTION_TEXT)


def _run_check(qtbot, window):
    with qtbot.waitSignal(window.sig_check_result_ready, timeout=LONG_JOB_MS) as blocker:
        window.action_check.trigger()
    return blocker.args


def _export(qtbot, window, action, kind):
    with qtbot.waitSignal(window.sig_export_ready, timeout=LONG_JOB_MS) as blocker:
        action.trigger()
    assert blocker.args[0] == kind
    return blocker.args[1]


def test_excel_export_from_the_menu_runs_the_check_first(qtbot, open_window, save_dialog, tmp_path):
    window = open_window(levels=2)
    calls = save_dialog(tmp_path / "robot-a")  # no suffix typed: .xlsx is added
    action = _file_action(window, "&Export to Excel…")
    assert action.shortcut().toString() == "Ctrl+E"
    path = _export(qtbot, window, action, "excel")
    assert path == str(tmp_path / "robot-a.xlsx")
    assert calls[0][2].endswith(".xlsx")  # the suggested name

    study = window.document.project.main
    expected = check_study(study, levels=2)
    book = load_workbook(path, read_only=True)
    robot_rows = _sheet(book, "Robot")
    joint1 = next(r for r in robot_rows if r["joint"] == 1)
    assert joint1["d [mm]"] == pytest.approx(study.robot.nominal("d1"), abs=1e-12)
    assert joint1["d lower [mm]"] == pytest.approx(study.robot.tolerance("d1").lower, abs=1e-12)
    assert joint1["d upper [mm]"] == pytest.approx(study.robot.tolerance("d1").upper, abs=1e-12)
    results = _sheet(book, "Results")
    assert len(results) == len(study.poses)
    assert max(r["max distance [mm]"] for r in results) == pytest.approx(expected.max_distance, abs=1e-9)
    assert all(r["levels"] == 2 and r["combinations"] == 2 ** 12 for r in results)
    combinations = _sheet(book, "Combinations")  # the worst pose's 1,000 worst combinations (issue 18)
    assert len(combinations) == 1000
    assert max(r["distance [mm]"] for r in combinations) == pytest.approx(expected.max_distance, abs=1e-9)
    book.close()
    assert "Wrote" in window.statusBar().currentMessage()


def test_excel_export_uses_this_projects_results_only(qtbot, open_window, save_dialog, tmp_path,
                                                      monkeypatch):
    window = open_window(levels=2)
    real_check, checks_run = robotol.core.serial.check.check_study, []

    def counting_check(study, **kwargs):
        checks_run.append(study.robot.name)
        return real_check(study, **kwargs)

    monkeypatch.setattr(robotol.core.serial.check, "check_study", counting_check)
    _run_check(qtbot, window)
    with qtbot.waitSignal(window.sig_allocation_ready, timeout=LONG_JOB_MS) as blocker:
        window.action_allocate.trigger()
    allocation = blocker.args[0]
    checks_run.clear()

    save_dialog(tmp_path / "held.xlsx")
    book = load_workbook(_export(qtbot, window, window.action_export_excel, "excel"), read_only=True)
    assert checks_run == []  # the window's check of robot A as it stands is reused
    assert "Allocation" in book.sheetnames
    allocated = {r["parameter"]: r for r in _sheet(book, "Allocation")}
    assert allocated["d1"]["upper [°|mm]"] == pytest.approx(allocation.tolerances["d1"].upper, abs=1e-12)
    assert allocated["a2"]["lower [°|mm]"] == pytest.approx(allocation.tolerances["a2"].lower, abs=1e-12)
    book.close()

    # An edit makes the held check stale: the export checks the robot as it now stands.
    project = window.document.project
    edited = project.replace_study(0, project.main.with_robot(
        project.main.robot.with_tolerances({"d1": Tolerance.symmetric(0.4)})))
    window.document.apply(edited, "widen d1")
    save_dialog(tmp_path / "edited.xlsx")
    book = load_workbook(_export(qtbot, window, window.action_export_excel, "excel"), read_only=True)
    assert checks_run == ["robot-a"]
    expected = real_check(edited.main, levels=2)
    assert max(r["max distance [mm]"] for r in _sheet(book, "Results")) == pytest.approx(
        expected.max_distance, abs=1e-9)
    book.close()

    # Another project (a robot of the same name): nothing of the first one's results is exported.
    other = tmp_path / "other.robotol.json"
    save_project(replace(project, name="other"), other)
    assert window.open_path(str(other))
    save_dialog(tmp_path / "other.xlsx")
    book = load_workbook(_export(qtbot, window, window.action_export_excel, "excel"), read_only=True)
    assert "Allocation" not in book.sheetnames
    assert "Autofix" not in book.sheetnames
    assert checks_run == ["robot-a", "robot-a"]
    book.close()


def test_cancelled_excel_export_leaves_no_file(qtbot, open_window, save_dialog, tmp_path):
    window = open_window(levels=3)  # 531,441 combinations: about 10 s of writing
    folder = tmp_path / "out"
    folder.mkdir()
    save_dialog(folder / "robot-a.xlsx")
    exported = []
    window.sig_export_ready.connect(lambda kind, path: exported.append(path))
    window.action_export_excel.trigger()
    worker = window.runner.worker
    assert worker is not None
    assert window.cancel_button.isVisible()
    qtbot.waitUntil(lambda: window.progress_bar.value() >= 20, timeout=LONG_JOB_MS)  # writing rows
    with qtbot.waitSignal(worker.aborted, timeout=10_000):
        window.cancel_button.click()
    qtbot.waitUntil(lambda: worker.done, timeout=10_000)
    assert not window.cancel_button.isVisible()
    assert list(folder.iterdir()) == []  # neither the workbook nor a temporary file
    assert exported == []
    assert window.statusBar().currentMessage() == "Cancelled"


def test_export_error_is_shown_in_a_dialog(qtbot, open_window, tmp_path):
    window = open_window(levels=2)
    missing = tmp_path / "no such folder" / "robot-a.xlsx"
    window.export_excel(str(missing))
    qtbot.waitUntil(lambda: window.error_box is not None and window.error_box.isVisible(),
                    timeout=LONG_JOB_MS)
    assert window.error_box.windowTitle() == "Excel export failed"
    assert window.last_error
    assert not missing.parent.exists()


def test_design_report_as_html_and_pdf(qtbot, open_window, save_dialog, tmp_path):
    window = open_window(levels=2)
    expected = check_study(window.document.project.main, levels=2)
    action = _file_action(window, "Export design re&port…")

    save_dialog(tmp_path / "report", "HTML report (*.html)")  # the chosen filter gives the suffix
    html_path = _export(qtbot, window, action, "report")
    assert html_path == str(tmp_path / "report.html")
    text = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert text.lstrip().lower().startswith("<!doctype html")
    assert f"{expected.max_distance:.6f}" in text  # the report's own check agrees

    save_dialog(tmp_path / "report.pdf", "HTML report (*.html)")  # a typed suffix wins
    pdf_path = _export(qtbot, window, action, "report")
    assert pdf_path == str(tmp_path / "report.pdf")
    data = (tmp_path / "report.pdf").read_bytes()
    assert data.startswith(b"%PDF")
    assert data.rstrip().endswith(b"%%EOF")


def _forward_oracle(study, q, header, rows):
    """Tool points and distances of the CSV's combinations, from their parameter columns.

    Each row's parameters (angles in degrees; a joint column is the deviation of
    the joint, a D-H column the parameter's value) go through the plain forward
    kinematics, independent of the check's split evaluation.
    """
    robot = study.robot
    columns = {h.split(" [")[0]: k for k, h in enumerate(header)
               if h.split(" [")[0] in robot.tolerances()}
    deviations = {}
    for pid, k in columns.items():
        values = np.array([float(row[k]) for row in rows])
        if pid.startswith("q"):
            deviations[pid] = np.radians(values)
        elif is_angular(robot, pid):
            deviations[pid] = np.radians(values) - robot.nominal(pid)
        else:
            deviations[pid] = values - robot.nominal(pid)
    points = tool_position(robot, q, deviations)
    return deviations, points, np.linalg.norm(points - tool_position(robot, q), axis=-1)


def test_results_tables_as_csv(qtbot, open_window, save_dialog, tmp_path):
    window = open_window(levels=2)  # 4,096 combinations; the full 3^12 file is core I/O's to test
    study, check = _run_check(qtbot, window)
    panel = window.results_panel.panel
    assert panel.current_pose == check.worst_pose
    pose = check.poses[check.worst_pose]

    save_dialog(tmp_path / "combinations.csv")
    _export(qtbot, window, _csv_action(panel.table), "csv")
    with open(tmp_path / "combinations.csv", newline="", encoding="utf-8-sig") as handle:
        rows = list(csv.reader(handle))
    assert len(rows) == 1 + 2 ** 12  # header + every combination
    header, rows = rows[0], rows[1:]
    assert [int(row[0]) for row in rows] == list(range(1, 2 ** 12 + 1))  # in combination order
    deviations, points, expected = _forward_oracle(study, pose.q, header, rows)
    assert len(deviations) == 12
    for pid, values in deviations.items():  # every corner of the tolerance box, each once
        tolerance = study.robot.tolerance(pid)
        assert np.allclose(np.minimum(abs(values - tolerance.lower), abs(values - tolerance.upper)), 0,
                           atol=1e-9)
    corners = {tuple(values[k] > 0 for values in deviations.values()) for k in range(len(rows))}
    assert len(corners) == 2 ** 12
    point = [header.index(f"P{axis} [mm]") for axis in "xyz"]
    assert np.allclose([[float(row[k]) for k in point] for row in rows], points, rtol=0, atol=1e-9)
    distance, outside = header.index("distance [mm]"), header.index("outside")
    distances = np.array([float(row[distance]) for row in rows])
    assert np.allclose(distances, expected, rtol=0, atol=1e-9)
    assert distances.max() == pytest.approx(check.max_distance, abs=1e-9)
    worst = rows[int(np.argmax(distances))]
    assert int(worst[0]) == pose.worst_index + 1  # "#" counts from 1
    assert [row[outside] == "TRUE" for row in rows] == list(expected > study.radius)
    assert sum(row[outside] == "TRUE" for row in rows) == pose.outside

    save_dialog(tmp_path / "summary")
    _export(qtbot, window, _csv_action(panel.summary), "csv")
    with open(tmp_path / "summary.csv", newline="", encoding="utf-8-sig") as handle:
        summary = list(csv.DictReader(handle))
    assert [float(r["max distance [mm]"]) for r in summary] == pytest.approx(
        [p.max_distance for p in check.poses], abs=1e-12)
    assert [int(r["combinations"]) for r in summary] == [2 ** 12] * len(study.poses)


def test_allocation_steps_as_csv_from_the_table(qtbot, open_window, save_dialog, tmp_path):
    window = open_window(levels=2)
    with qtbot.waitSignal(window.sig_allocation_ready, timeout=LONG_JOB_MS) as blocker:
        window.action_allocate.trigger()
    result = blocker.args[0]
    steps = window.allocation_panel.panel.steps
    save_dialog(tmp_path / "steps.csv")
    _export(qtbot, window, _csv_action(steps), "csv")
    with open(tmp_path / "steps.csv", newline="", encoding="utf-8-sig") as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == header_texts(steps)
    assert len(rows) == 1 + steps.rowCount()
    combined = next(row for row in rows if row[0] == "combined")
    column = rows[0].index("max distance [mm]")
    # The raw value behind the cell (shown with 6 decimals) at full precision.
    assert float(combined[column]) == result.check.max_distance
    assert not math.isclose(float(f"{result.check.max_distance:.6f}"), result.check.max_distance,
                            rel_tol=0, abs_tol=1e-12)


def test_combinations_csv_filtered_to_the_outside_ones(qtbot, open_window, save_dialog, tmp_path):
    from robotol.app.gui.panels.results_panel import VI_IV_HALF_WIDTHS

    window = open_window(levels=2)
    project = window.document.project
    widened = project.main.robot.with_tolerances(
        {pid: Tolerance.symmetric(h) for pid, h in VI_IV_HALF_WIDTHS.items()})
    window.document.apply(project.replace_study(0, project.main.with_robot(widened)), "§VI.IV")
    study, check = _run_check(qtbot, window)
    panel = window.results_panel.panel
    pose = check.poses[panel.current_pose]
    assert 0 < pose.outside < pose.combinations
    panel.outside_only.setChecked(True)
    calls = save_dialog(tmp_path / "outside.csv")
    _export(qtbot, window, _csv_action(panel.table), "csv")
    assert calls[0][2].endswith(f"-combinations-pose{panel.current_pose + 1}-outside.csv")
    with open(tmp_path / "outside.csv", newline="", encoding="utf-8-sig") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == pose.outside == panel.model.rowCount()
    assert all(r["outside"] == "TRUE" and float(r["distance [mm]"]) > study.radius for r in rows)
    assert max(float(r["distance [mm]"]) for r in rows) == pytest.approx(pose.max_distance, abs=1e-9)


def test_excel_export_carries_the_workspace_search_while_the_robot_is_unchanged(
        qtbot, open_window, save_dialog, tmp_path):
    window = open_window(levels=2)
    window.set_workspace_samples(2000)
    with qtbot.waitSignal(window.sig_accuracy_map_ready, timeout=LONG_JOB_MS):
        window.run_workspace()
    # What the window holds is what the workbook must carry (that the window's search and map
    # equal the core's is test_workspace_panel.py's oracle).
    _, searched = window.jobs.results.workspace
    amap = window.jobs.results.accuracy_map
    save_dialog(tmp_path / "with-workspace.xlsx")
    path = _export(qtbot, window, _file_action(window, "&Export to Excel…"), "excel")
    book = load_workbook(path, read_only=True)
    assert {"Workspace", "Accuracy map"} <= set(book.sheetnames)
    values = [c for row in book["Workspace"].iter_rows(values_only=True) for c in row
              if isinstance(c, float)]
    assert any(v == pytest.approx(searched.max_distance, abs=1e-12) for v in values)
    grid = [c for row in book["Accuracy map"].iter_rows(values_only=True) for c in row
            if isinstance(c, float)]
    assert any(v == pytest.approx(amap.error_grid.max(), abs=1e-12) for v in grid)
    book.close()

    # After an edit of the robot the search no longer describes it, so it stays out.
    project = window.document.project
    window.document.apply(project.replace_study(0, project.main.with_robot(
        project.main.robot.with_tolerances({"d1": (-0.1, 0.1)}))), "tighten d1")
    save_dialog(tmp_path / "edited.xlsx")
    path = _export(qtbot, window, _file_action(window, "&Export to Excel…"), "excel")
    book = load_workbook(path, read_only=True)
    assert "Workspace" not in book.sheetnames
    book.close()
