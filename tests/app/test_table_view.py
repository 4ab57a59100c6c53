"""Excel's keys on the window's real tables, each driven with keyClick (issue 17 item 1)."""

from __future__ import annotations

import pytest
from PySide6.QtCore import QItemSelection, QItemSelectionModel, Qt
from PySide6.QtGui import QGuiApplication, QStandardItem, QStandardItemModel
from PySide6.QtWidgets import QAbstractItemView, QLineEdit, QTableView

from robotol.app.gui.table_view import copy_with_headers, install_result_keys
from robotol.core.io.project import load_project

ROLE = Qt.ItemDataRole
KEY = Qt.Key
CTRL = Qt.KeyboardModifier.ControlModifier
SHIFT = Qt.KeyboardModifier.ShiftModifier


def _column(model, title):
    for column in range(model.columnCount()):
        if model.headerData(column, Qt.Orientation.Horizontal).split(" [")[0] == title:
            return column
    raise AssertionError(title)


def _select(view, top, left, bottom, right):
    model = view.model()
    view.setFocus()
    view.setCurrentIndex(model.index(top, left))
    view.selectionModel().select(QItemSelection(model.index(top, left), model.index(bottom, right)),
                                 QItemSelectionModel.SelectionFlag.ClearAndSelect)


def _open_editor(qtbot, view, row, column):
    view.setFocus()
    view.setCurrentIndex(view.model().index(row, column))
    qtbot.keyClick(view, KEY.Key_F2)
    editor = view.focusWidget()
    assert isinstance(editor, QLineEdit)
    return editor


def _editing_done(qtbot, view):
    qtbot.waitUntil(lambda: view.state() != QAbstractItemView.State.EditingState, timeout=2000)


@pytest.mark.parametrize("key", [KEY.Key_Delete, KEY.Key_Backspace])
def test_delete_and_backspace_clear_the_selection_in_one_undo_step(qtbot, window, key):
    view, model = window.dh_view, window.dh_model
    tol_d, tol_a = _column(model, "±d"), _column(model, "±a")
    robot = window.document.project.main.robot
    assert robot.tolerance("d1").upper > 0
    assert robot.tolerance("a2").upper > 0
    _select(view, 0, tol_d, 1, tol_a)
    depth = window.document.undo_stack.count()
    qtbot.keyClick(view, key)
    robot = window.document.project.main.robot
    for name in ("d1", "a1", "d2", "a2"):
        assert robot.tolerance(name).is_zero, name
    assert model.data(model.index(0, tol_d), ROLE.DisplayRole) == ""
    assert window.document.undo_stack.count() == depth + 1
    qtbot.keyClick(view, KEY.Key_Z, CTRL)
    assert window.document.project.main == load_project("sample:robot-a").main


def test_delete_on_a_nominal_value_keeps_it_and_says_why(qtbot, window):
    view, model = window.dh_view, window.dh_model
    d = _column(model, "d")
    before = window.document.project
    _select(view, 0, d, 0, d)
    qtbot.keyClick(view, KEY.Key_Delete)
    assert window.document.project == before
    assert "needs a value" in window.statusBar().currentMessage()


def test_an_empty_tolerance_opens_an_empty_editor(qtbot, window):
    view, model = window.dh_view, window.dh_model
    tol_beta = _column(model, "±β")
    assert model.data(model.index(0, tol_beta), ROLE.DisplayRole) == ""
    editor = _open_editor(qtbot, view, 0, tol_beta)
    assert editor.text() == ""


def test_enter_commits_and_moves_down(qtbot, window):
    view, model = window.dh_view, window.dh_model
    d = _column(model, "d")
    editor = _open_editor(qtbot, view, 0, d)
    editor.selectAll()
    qtbot.keyClicks(editor, "336")
    qtbot.keyClick(editor, KEY.Key_Return)
    _editing_done(qtbot, view)
    assert window.document.project.main.robot.joints[0].d == 336.0
    assert (view.currentIndex().row(), view.currentIndex().column()) == (1, d)
    # Enter outside an editor moves down too.
    qtbot.keyClick(view, KEY.Key_Return)
    assert view.currentIndex().row() == 2


def test_tab_commits_and_moves_right_without_opening_the_next_editor(qtbot, window):
    view, model = window.dh_view, window.dh_model
    d = _column(model, "d")
    editor = _open_editor(qtbot, view, 0, d)
    editor.selectAll()
    qtbot.keyClicks(editor, "337")
    qtbot.keyClick(editor, KEY.Key_Tab)
    _editing_done(qtbot, view)
    assert window.document.project.main.robot.joints[0].d == 337.0
    assert (view.currentIndex().row(), view.currentIndex().column()) == (0, d + 1)
    assert view.state() != QAbstractItemView.State.EditingState


def test_f2_edits_the_current_cell(qtbot, window):
    view, model = window.dh_view, window.dh_model
    editor = _open_editor(qtbot, view, 0, _column(model, "a"))
    assert view.state() == QAbstractItemView.State.EditingState
    assert editor.text() == "75"  # a1 of robot A, full precision


@pytest.mark.parametrize("keys", [(KEY.Key_Y, CTRL), (KEY.Key_Z, CTRL | SHIFT)])
def test_ctrl_y_and_ctrl_shift_z_redo(qtbot, window, keys):
    view, model = window.dh_view, window.dh_model
    tol_d = _column(model, "±d")
    _select(view, 0, tol_d, 0, tol_d)
    qtbot.keyClick(view, KEY.Key_Delete)
    cleared = window.document.project
    qtbot.keyClick(view, KEY.Key_Z, CTRL)
    assert window.document.project != cleared
    qtbot.keyClick(view, *keys)
    assert window.document.project == cleared


def test_ctrl_a_selects_every_cell_and_ctrl_c_copies_it_as_tab_separated_text(qtbot, window):
    view, model = window.poses_view, window.poses_model
    window.show_tab("Poses")
    view.setFocus()
    view.setCurrentIndex(model.index(0, 0))
    qtbot.keyClick(view, KEY.Key_A, CTRL)
    assert len(view.selectionModel().selectedIndexes()) == model.rowCount() * model.columnCount()
    QGuiApplication.clipboard().clear()
    qtbot.keyClick(view, KEY.Key_C, CTRL)
    rows = QGuiApplication.clipboard().text().split("\r\n")[:-1]
    assert len(rows) == model.rowCount()
    assert all(len(r.split("\t")) == model.columnCount() for r in rows)


def test_letters_typed_into_a_number_cell_are_refused_with_a_message(qtbot, window):
    view, model = window.dh_view, window.dh_model
    d = _column(model, "d")
    editor = _open_editor(qtbot, view, 1, d)
    editor.selectAll()
    qtbot.keyClicks(editor, "x")
    assert "x" not in editor.text()
    message = window.statusBar().currentMessage()
    assert "'x' refused" in message
    assert "takes a number" in message


def test_typing_on_a_read_only_cell_says_so(qtbot, window):
    window.show_tab("Family")
    view, model = window.family_view, window.family_model
    view.setFocus()
    view.setCurrentIndex(model.index(0, _column(model, "Joints")))
    qtbot.keyClick(view, KEY.Key_7)
    assert "read-only" in window.statusBar().currentMessage()
    qtbot.keyClick(view, KEY.Key_F2)
    assert view.state() != QAbstractItemView.State.EditingState


def test_result_table_copies_its_selection_with_headers(qtbot):
    model = QStandardItemModel(3, 2)
    model.setHorizontalHeaderLabels(["pose", "max error [mm]"])
    for row in range(3):
        model.setItem(row, 0, QStandardItem(str(row + 1)))
        model.setItem(row, 1, QStandardItem(f"0.{row}5"))
    view = QTableView()
    qtbot.addWidget(view)
    view.setModel(model)
    view.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
    keys = install_result_keys(view)
    view.show()
    view.setFocus()
    view.setCurrentIndex(model.index(0, 0))
    qtbot.keyClick(view, KEY.Key_A, CTRL)  # the single-row table now selects everything
    assert len(view.selectionModel().selectedIndexes()) == 6
    qtbot.keyClick(view, KEY.Key_C, CTRL)
    assert QGuiApplication.clipboard().text() == ("pose\tmax error [mm]\r\n1\t0.05\r\n"
                                                  "2\t0.15\r\n3\t0.25\r\n")
    view.clearSelection()
    view.selectRow(1)
    assert copy_with_headers(view) == "pose\tmax error [mm]\r\n2\t0.15\r\n"
    with qtbot.waitSignal(keys.sig_message) as blocker:
        qtbot.keyClick(view, KEY.Key_Delete)
    assert "read-only" in blocker.args[0]


# ---- Fits the screens (issue 17 item 4)


@pytest.fixture(scope="module")
def results():
    """A check, a workspace verification, an allocation and a family transfer of robot A, small but real."""

    from robotol.core.allocation.first_allocation import allocate
    from robotol.core.serial.check import check_study
    from robotol.core.similarity.transfer import transfer_family
    from robotol.core.workspace.search import verify_workspace

    project = load_project("sample:robot-a")
    study = project.main  # ten poses: more than the summary shows at 1024 x 700
    verified = verify_workspace(study, samples=200, levels=2, map_steps=9)
    family = transfer_family(study, load_project("sample:robot-family").studies, levels=2)
    return (study, check_study(study, levels=2, keep_distances=True), verified,
            allocate(study, project.allocation, levels=2), family)


#: The columns that must be in view without scrolling, per tab and table (issue 17 item 4).
KEY_COLUMNS = {
    "Results": {"summary": ("pose", "max distance [mm]", "outside", "outside [%]", "verdict",
                            *(f"q{j} [°]" for j in range(1, 7)))},
    "Allocation": {"tolerances": ("parameter", "unit", "after", "lower", "upper")},
    "Transfer": {"family": ("robot", "verdict", "max distance [mm]"),
                 "working": ("quantity", "value"),
                 "tolerances": ("parameter", "sample", "final")},
    "Workspace": {"summary": ("quantity", "value"),
                  "candidates": ("rank", "max distance [mm]", "verdict", "linear bound [mm]")},
}


def _columns_out_of_view(table, titles):
    """The titles whose column is not wholly inside the table's shown viewport (unscrolled)."""
    from robotol.app.gui.panels import header_texts

    header = table.horizontalHeader()
    shown = table.viewport().visibleRegion().boundingRect()
    hidden = []
    for title in titles:
        column = header_texts(table).index(title)
        left = header.sectionViewportPosition(column)
        right = left + header.sectionSize(column)
        if table.isColumnHidden(column) or left < 0 or right > shown.right() + 1 or shown.width() <= 0:
            hidden.append(f"{title} ({left}..{right} of {shown.width()} px)")
    return hidden


def _fill_every_panel(window, results):
    study, check, verified, allocation, family = results
    window.build_result_panels()
    window.sig_check_result_ready.emit(study, check)
    window.sig_workspace_ready.emit(study, verified.workspace)
    window.sig_accuracy_map_ready.emit(verified.accuracy_map)
    window.sig_allocation_ready.emit(allocation)
    window.sig_transfer_ready.emit(family)


@pytest.mark.parametrize("size", [(1024, 700), (1280, 800)])
def test_the_window_fits_small_screens_with_every_panel_built(qtbot, window, results, size):
    _fill_every_panel(window, results)
    for name in window.tab_names():
        window.show_tab(name)
    assert window.minimumSizeHint().width() <= 1024
    assert window.minimumSizeHint().height() <= 700
    window.resize(*size)
    qtbot.waitUntil(lambda: window.size().width() == size[0], timeout=2000)
    assert window.size().height() == size[1]


@pytest.mark.parametrize("size", [(1024, 700), (1280, 800)])
@pytest.mark.parametrize("dark", [False, True])
def test_key_columns_are_in_view_without_scrolling(qtbot, window, results, size, dark):
    """Each result table's key columns end inside its viewport: no horizontal scroll needed."""
    if dark:
        window.action_dark.trigger()
    try:
        _check_key_columns_in_view(qtbot, window, results, size)
    finally:
        if dark:
            window.set_dark_palette(False)  # the application's palette outlives the window


def _check_key_columns_in_view(qtbot, window, results, size):
    from PySide6.QtWidgets import QApplication

    window.resize(1600, 1000)  # results arrive on a large screen, the window then shrinks
    window.show_tab("Results")
    _fill_every_panel(window, results)
    qtbot.waitUntil(lambda: window.size().width() == 1600, timeout=2000)
    window.resize(*size)
    qtbot.waitUntil(lambda: window.size().width() == size[0], timeout=2000)
    hidden = {}
    for tab, tables in KEY_COLUMNS.items():
        window.show_tab(tab)
        QApplication.processEvents()
        panel = window.sheet_view(tab).panel
        for attribute, titles in tables.items():
            table = getattr(panel, attribute)
            assert table.isVisible(), f"{tab}: {attribute} not shown"
            assert table.horizontalScrollBar().value() == 0
            out = _columns_out_of_view(table, titles)
            if out:
                hidden[f"{tab}.{attribute}"] = out
    assert not hidden, f"at {size[0]}x{size[1]} these key columns need scrolling: {hidden}"
    # The pose shown (the worst) is a row in view of the summary.
    window.show_tab("Results")
    summary = window.results_panel.panel.summary
    worst = results[1].worst_pose
    assert summary.currentRow() == worst

    def in_view() -> bool:
        return summary.viewport().rect().contains(summary.visualRect(summary.model().index(worst, 0)))

    qtbot.waitUntil(in_view, timeout=2000)
    summary.verticalScrollBar().setValue(0)  # scrolled away (at 1024 x 700), then the window is resized
    assert in_view() == (size == (1280, 800))
    window.resize(size[0], size[1] - 20)
    qtbot.waitUntil(in_view, timeout=2000)


def test_delete_in_split_lower_upper_columns_clears_that_side(qtbot, window):
    """With lower/upper columns, Delete empties the deviation of that side (0), one undo step."""
    view, model = window.dh_view, window.dh_model
    model.set_split_tolerances(True)
    lower = _column(model, "d lower")
    assert window.document.project.main.robot.tolerance("d1").lower == -0.15
    _select(view, 0, lower, 0, lower)
    depth = window.document.undo_stack.count()
    qtbot.keyClick(view, KEY.Key_Delete)
    tolerance = window.document.project.main.robot.tolerance("d1")
    assert (tolerance.lower, tolerance.upper) == (0.0, 0.15)
    assert window.document.undo_stack.count() == depth + 1
    qtbot.keyClick(view, KEY.Key_Z, CTRL)
    assert window.document.project.main.robot.tolerance("d1").lower == -0.15
