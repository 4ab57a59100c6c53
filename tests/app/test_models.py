"""Table models over the core objects: Qt's model contract, round trips, invalid cells, undo."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st
from PySide6.QtCore import Qt

from robotol.app.gui.models.base import from_tsv, full_text, parse_number, to_tsv
from robotol.app.gui.models.family import FamilyModel
from robotol.app.gui.models.poses import PosesModel
from robotol.app.gui.models.robot_table import DHTableModel
from robotol.app.gui.models.settings_model import SettingsModel
from robotol.app.gui.project_document import ProjectDocument
from robotol.core.io.project import load_project
from robotol.core.model import Tolerance

ROLE = Qt.ItemDataRole


@pytest.fixture
def document(qapp):
    return ProjectDocument(load_project("sample:robot-a"), None, source="sample:robot-a")


def _column(model, title):
    for column in range(model.columnCount()):
        if model.headerData(column, Qt.Orientation.Horizontal).split(" [")[0] == title:
            return column
    raise AssertionError(f"no column {title!r} in {model.sheet_name}")


# ---- Text helpers


@pytest.mark.parametrize(("text", "value"), [
    ("0.15", 0.15), ("0,15", 0.15), (" -1,5 ", -1.5), ("\u22120.25", -0.25), ("+3", 3.0),
    ("1.234,5", 1234.5), ("1,234.5", 1234.5), ("2,5e-3", 0.0025), ("1e3", 1000.0),
])
def test_parse_number_accepts_decimal_comma(text, value):
    assert parse_number(text) == value


@pytest.mark.parametrize("text", ["abc", "", "1,2,3", "1e999", "nan", "--1"])
def test_parse_number_refuses_with_the_text_quoted(text):
    with pytest.raises(ValueError, match="not a"):
        parse_number(text)


def test_tsv_parses_excel_and_libreoffice_clipboard_forms():
    # Excel: CRLF rows and a final CRLF; LibreOffice: LF rows; a quoted cell with a tab and a newline.
    assert from_tsv("1\t2\r\n3\t4\r\n") == [["1", "2"], ["3", "4"]]
    assert from_tsv("1\t2\n3\t4") == [["1", "2"], ["3", "4"]]
    assert from_tsv('"a\tb"\t"say ""hi""\nnow"\r\n') == [["a\tb", 'say "hi"\nnow']]
    assert from_tsv("1\t\t3\n") == [["1", "", "3"]]


@given(st.lists(st.lists(st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=8),
                         min_size=1, max_size=4), min_size=1, max_size=4))
def test_tsv_round_trip(rows):
    width = max(len(r) for r in rows)
    rows = [r + [""] * (width - len(r)) for r in rows]
    if width == 1 and any(r == [""] for r in rows):
        rows = [[c or "x" for c in r] for r in rows]  # an empty one-cell row is an empty line
    assert from_tsv(to_tsv(rows)) == rows


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_full_text_round_trips_every_float(value):
    assert parse_number(full_text(value)) == value


# ---- Qt's model contract


@pytest.mark.parametrize("split", [False, True])
def test_dh_model_passes_qt_model_tester(qtmodeltester, document, split):
    model = DHTableModel(document)
    model.set_split_tolerances(split)
    qtmodeltester.check(model)


def test_other_models_pass_qt_model_tester(qtmodeltester, document):
    for model in (PosesModel(document), SettingsModel(document), FamilyModel(document)):
        qtmodeltester.check(model)


def test_models_pass_the_tester_after_edits_and_row_changes(qtmodeltester, document):
    poses = PosesModel(document)
    assert poses.insertRows(1, 2)
    assert poses.removeRows(0, 1)
    assert not poses.setData(poses.index(0, 0), "x")
    qtmodeltester.check(poses)
    dh = DHTableModel(document)
    assert dh.insertRows(6, 1)
    qtmodeltester.check(dh)


# ---- D-H table: round trips


def test_dh_headers_carry_units_in_the_chosen_angle_unit(document):
    model = DHTableModel(document)
    headers = [model.headerData(c, Qt.Orientation.Horizontal) for c in range(model.columnCount())]
    assert "d [mm]" in headers
    assert "α [°]" in headers
    assert "±d [mm]" in headers
    model.set_angle_unit("rad")
    headers = [model.headerData(c, Qt.Orientation.Horizontal) for c in range(model.columnCount())]
    assert "α [rad]" in headers


def test_dh_edit_round_trips_to_the_core_value(qtbot, document):
    model = DHTableModel(document)
    d, alpha = _column(model, "d"), _column(model, "α")
    with qtbot.waitSignal(model.dataChanged, timeout=1000):
        assert model.setData(model.index(0, d), "336,5")
    assert document.project.main.robot.joints[0].d == 336.5
    assert model.setData(model.index(1, alpha), "45")
    assert document.project.main.robot.joints[1].alpha == math.radians(45)
    assert model.data(model.index(1, alpha), ROLE.DisplayRole) == "45"
    model.set_angle_unit("rad")
    assert model.data(model.index(1, alpha), ROLE.EditRole) == math.radians(45)
    assert document.dirty


def test_dh_edit_role_keeps_full_precision_display_is_formatted(document):
    model = DHTableModel(document)
    q_tol = _column(model, "±q")
    # ±0.000393 rad is 0.0225172…°: shown with 6 digits, edited with every digit.
    assert model.data(model.index(0, q_tol), ROLE.DisplayRole) == "±0.0225172"
    assert model.data(model.index(0, q_tol), ROLE.EditRole) == math.degrees(0.000393)
    # Committing the shown text unchanged keeps the exact radians.
    before = document.project
    assert model.setData(model.index(0, q_tol), "±0.0225172")
    assert document.project is before


def test_dh_tolerance_cell_takes_symmetric_and_asymmetric_values(document):
    model = DHTableModel(document)
    d_tol = _column(model, "±d")
    assert model.setData(model.index(0, d_tol), "0,2")
    assert document.project.main.robot.tolerance("d1") == Tolerance(-0.2, 0.2)
    assert model.setData(model.index(0, d_tol), "-0.1/0,3")
    assert document.project.main.robot.tolerance("d1") == Tolerance(-0.1, 0.3)
    assert model.data(model.index(0, d_tol), ROLE.DisplayRole) == "-0.1 / 0.3"
    assert model.setData(model.index(0, d_tol), "")
    assert "d1" not in document.project.main.robot.tolerances()


def test_dh_split_columns_edit_lower_and_upper(document):
    model = DHTableModel(document)
    model.set_split_tolerances(True)
    lower, upper = _column(model, "d lower"), _column(model, "d upper")
    assert model.setData(model.index(0, upper), "0.25")
    assert document.project.main.robot.tolerance("d1") == Tolerance(-0.15, 0.25)
    assert not model.setData(model.index(0, lower), "0.3")  # lower above upper
    assert "exceeds upper deviation" in model.pending(0, lower)[1]


# ---- Invalid cells


def test_invalid_edit_leaves_the_project_and_shows_red_text_with_reason(qtbot, document):
    model = DHTableModel(document)
    qmin = _column(model, "q min")
    before = document.project
    with qtbot.waitSignal(model.sig_edit_rejected, timeout=1000) as blocker:
        assert not model.setData(model.index(0, qmin), "200")
    assert document.project is before
    assert not document.dirty
    message = blocker.args[0]
    assert message.startswith("D-H table, joint 1, q min")
    assert "200 ° exceeds q max 170 °" in message
    index = model.index(0, qmin)
    assert model.data(index, ROLE.DisplayRole) == "200"
    assert model.data(index, ROLE.ToolTipRole) == message
    assert model.data(index, ROLE.ForegroundRole).color().red() > 150
    # Undo removes the red text; redo brings it back; the project never changed.
    document.undo_stack.undo()
    assert model.pending(0, qmin) is None
    assert model.data(index, ROLE.DisplayRole) == "-170"
    document.undo_stack.redo()
    assert model.pending(0, qmin)[0] == "200"
    # Correcting the cell clears it.
    assert model.setData(index, "-160")
    assert model.pending(0, qmin) is None
    assert document.project.main.robot.joints[0].qlim[0] == pytest.approx(math.radians(-160))


@pytest.mark.parametrize(("sheet", "row_title", "text", "reason"), [
    ("settings", "Sphere radius r", "-1", "radius must be > 0"),
    ("settings", "Check levels", "1", "check levels must be between 2 and 1,000"),
    ("settings", "Check levels", "2,5", "not a whole number"),
    ("settings", "Link share of r", "1.5", "link_share must be between 0 and 1"),
    ("settings", "Encoder counts", "16000 -3", "positive whole numbers"),
    ("settings", "D-H convention", "craig", "not one of standard, modified"),
])
def test_settings_rejects_with_a_message_naming_the_setting(document, sheet, row_title, text, reason):
    model = SettingsModel(document)
    row = model.row_of(row_title)
    before = document.project
    messages = []
    model.sig_edit_rejected.connect(messages.append)
    assert not model.setData(model.index(row, 1), text)
    assert document.project is before
    assert messages[0].startswith(f"Settings, {row_title}")
    assert reason in messages[0]


def test_settings_edits_reach_the_project(document):
    model = SettingsModel(document)
    assert model.setData(model.index(model.row_of("Sphere radius r"), 1), "0,75")
    assert model.setData(model.index(model.row_of("Check levels"), 1), "2")
    assert model.setData(model.index(model.row_of("Encoder counts"), 1), "16000; 20000")
    assert model.setData(model.index(model.row_of("ISO 286 grades"), 1), "yes")
    assert model.setData(model.index(model.row_of("Robot name"), 1), "robot-c")
    project = document.project
    assert project.main.radius == 0.75
    assert project.check.levels == 2
    assert project.allocation.encoder_counts == (16000, 20000)
    assert project.allocation.iso_grades is True
    assert project.main.robot.name == "robot-c"


# ---- Rows, paste, undo


def test_dh_insert_and_delete_joint_keep_the_poses_consistent(document):
    model = DHTableModel(document)
    assert model.insertRows(2, 1)
    study = document.project.main
    assert study.robot.dof == 7
    assert all(len(q) == 7 and q[2] == 0.0 for q in study.poses)
    assert model.removeRows(2, 1)
    assert document.project.main == load_project("sample:robot-a").main
    assert not model.removeRows(0, 6)  # a robot keeps one joint
    document.undo_stack.undo()
    assert document.project.main.robot.dof == 7
    document.undo_stack.undo()
    assert document.project.main.robot.dof == 6
    assert not document.dirty


def test_paste_applies_valid_cells_marks_invalid_ones_and_undoes_in_one_step(document):
    model = PosesModel(document)
    original = document.project
    refused = model.paste_block(0, 0, [["10", "20,5", "x"], ["1e999", "-30", "40"]])
    assert refused == 2
    poses = document.project.main.poses
    assert poses[0][:2] == (math.radians(10), math.radians(20.5))
    assert poses[1][1:3] == (math.radians(-30), math.radians(40))
    assert model.pending(0, 2)[0] == "x"
    assert model.pending(1, 0)[0] == "1e999"
    document.undo_stack.undo()
    assert document.project is original
    assert model.pending_cells() == {}


def test_paste_below_the_last_pose_adds_poses(document):
    model = PosesModel(document)
    n = model.rowCount()
    assert model.paste_block(n, 0, [["1", "2", "3", "4", "5", "6"]] * 2) == 0
    assert model.rowCount() == n + 2
    assert document.project.main.poses[-1] == tuple(math.radians(v) for v in (1, 2, 3, 4, 5, 6))


def test_copy_text_pasted_back_leaves_the_project_identical(document):
    model = DHTableModel(document)
    rows = [[full_text(model.data(model.index(r, c), ROLE.EditRole)) for c in range(model.columnCount())]
            for r in range(model.rowCount())]
    before = document.project
    assert model.paste_block(0, 0, from_tsv(to_tsv(rows))) == 0
    assert document.project == before


def test_family_insert_copies_the_robot_and_names_stay_unique(document):
    model = FamilyModel(document)
    assert model.insertRows(1, 1)
    names = [s.robot.name for s in document.project.studies]
    assert names == ["robot-a", "robot-a-2"]
    assert model.data(model.index(1, 0)) == "target"
    assert not model.setData(model.index(1, 1), "robot-a")
    assert "unique" in model.pending(1, 1)[1]
    assert model.setData(model.index(1, 3), "0.5")
    assert document.project.studies[1].radius == 0.5
    assert model.removeRows(1, 1)
    assert not model.removeRows(0, 1)  # the last robot stays


# ---- Delta robot sheets


@pytest.fixture
def delta_document(qapp):
    return ProjectDocument(load_project("sample:delta"), None, source="sample:delta")


def test_delta_models_pass_qt_model_tester(qtmodeltester, delta_document):
    from robotol.app.gui.models.delta import DeltaFeaturesModel, DeltaGeometryModel, DeltaPosesModel

    for model in (DeltaGeometryModel(delta_document), DeltaFeaturesModel(delta_document),
                  DeltaPosesModel(delta_document)):
        assert model.rowCount() > 0
        qtmodeltester.check(model)


def test_delta_geometry_and_feature_edits_build_a_validated_robot(delta_document):
    from robotol.app.gui.models.delta import DeltaFeaturesModel, DeltaGeometryModel

    geometry = DeltaGeometryModel(delta_document)
    assert geometry.setData(geometry.index(geometry.row_of("Allowance f max (Eq. 21)"), 1), "0,04")
    assert delta_document.project.delta.f_max == 0.04
    before = delta_document.project
    assert not geometry.setData(geometry.index(geometry.row_of("L2 active link"), 1), "-5")
    assert delta_document.project is before
    assert "L2" in geometry.pending(geometry.row_of("L2 active link"), 1)[1]
    features = DeltaFeaturesModel(delta_document)
    upper = _column(features, "Upper")
    ball = [features.data(features.index(r, 0)) for r in range(features.rowCount())].index("ball")
    assert features.setData(features.index(ball, upper), "0.005")
    assert delta_document.project.delta.tolerances["ball"] == (-0.004, 0.005)
    assert not features.setData(features.index(ball, upper), "-0.01")  # below the lower deviation
    assert "upper must exceed lower" in features.pending(ball, upper)[1]
    # A sphere has no face width: that cell is read-only.
    assert not features.flags(features.index(ball, _column(features, "Face width"))) & \
        Qt.ItemFlag.ItemIsEditable


def test_delta_pose_outside_the_workspace_is_refused(delta_document):
    from robotol.app.gui.models.delta import DeltaPosesModel

    poses = DeltaPosesModel(delta_document)
    before = delta_document.project
    assert not poses.setData(poses.index(0, 2), "5000")
    assert delta_document.project is before
    assert poses.pending(0, 2)[1].startswith("Delta poses, pose 1, z")
    assert poses.insertRows(1, 1)
    assert len(delta_document.project.delta.poses) == len(before.delta.poses) + 1
