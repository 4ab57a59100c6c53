"""The Results tab and the live banner with an orientation limit: the largest angle beside the
distance, the summary's angle columns in the angle unit, the combinations' angle column."""

from __future__ import annotations

import dataclasses
import math
import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import pytest  # noqa: E402
from PySide6.QtCore import Qt  # noqa: E402

from robotol.app.gui.live_check import FAIL, PASS, live_state_of  # noqa: E402
from robotol.app.gui.panels import header_texts  # noqa: E402
from robotol.app.gui.panels.results_panel import SUMMARY_JOINTS, ResultsPanel, verdict_text  # noqa: E402
from robotol.core.io.project import load_sample  # noqa: E402
from robotol.core.serial.check import check_study  # noqa: E402

VALUE = Qt.ItemDataRole.UserRole
EDIT = Qt.ItemDataRole.EditRole
LIMIT = math.radians(0.08)


@pytest.fixture(scope="module")
def limited():
    study = dataclasses.replace(load_sample("robot-a").main, max_angle=LIMIT)
    check = check_study(study, levels=2, keep_distances=True)
    assert not check.passed
    assert check.max_distance < study.radius
    return study, check


def test_live_banner_shows_the_angle_against_the_limit(limited):
    study, check = limited
    pose = check.worst_angle_pose + 1
    state = live_state_of(check)
    assert state.state == FAIL
    assert check.worst_pose + 1 == pose == 9  # both largest at pose 9: one "at pose"
    assert state.text == (f"FAIL {check.max_distance:.6f} mm, {math.degrees(check.max_angle):.4g}° > "
                          f"0.08° at pose 9 (r = 1 mm, robot-a, at the 10 survey poses)")
    assert f"{check.max_angle:.4g} rad > {LIMIT:.4g} rad" in live_state_of(check, "rad").text
    loose = dataclasses.replace(study, max_angle=math.radians(0.1))
    passed = live_state_of(check_study(loose, levels=2))
    assert passed.state == PASS
    assert f"{math.degrees(check.max_angle):.4g}° ≤ 0.1° at pose {pose}" in passed.text
    plain = live_state_of(check_study(dataclasses.replace(study, max_angle=None), levels=2))
    assert "°" not in plain.text


def test_results_verdict_summary_and_combinations_show_the_angle(qtbot, limited):
    study, check = limited
    panel = ResultsPanel()
    qtbot.addWidget(panel)
    panel.set_check_result(study, check)
    text = panel.verdict.text()
    assert "lie outside r = 1 mm or beyond the orientation limit" in text
    assert (f"largest angle {math.degrees(check.max_angle):.4g}° > 0.08° at pose "
            f"{check.worst_angle_pose + 1}") in text
    assert text == verdict_text(check)
    headers = header_texts(panel.summary)
    assert headers[:4] == ["pose", "max distance [mm]", "max angle [°]", "outside angle"]
    assert headers[SUMMARY_JOINTS + 2] == "q1 [°]"
    for row, pose in enumerate(check.poses):
        assert panel.summary.item(row, 2).data(VALUE) == pytest.approx(math.degrees(pose.max_angle),
                                                                        rel=1e-15)
        assert panel.summary.item(row, 3).data(VALUE) == pose.outside_angle
        assert panel.summary.item(row, headers.index("outside")).data(VALUE) == pose.outside
        assert panel.summary.item(row, headers.index("verdict")).text() == ("pass" if pose.passed else "FAIL")
    shown = check.poses[panel.current_pose]
    model = panel.model
    assert model.angle_column is not None
    index = model.combination_index(0)
    assert model.data(model.index(0, model.angle_column), EDIT) == pytest.approx(
        math.degrees(shown.angles[index]), rel=1e-15)
    panel.set_angle_unit("rad")
    assert "max angle [rad]" in header_texts(panel.summary)
    assert f"{check.max_angle:.4g} rad > {LIMIT:.4g} rad" in panel.verdict.text()
    assert panel.summary.item(0, 2).data(VALUE) == check.poses[0].max_angle


def test_without_a_limit_the_summary_has_no_angle_columns(qtbot, limited):
    study, _ = limited
    plain = dataclasses.replace(study, max_angle=None)
    panel = ResultsPanel()
    qtbot.addWidget(panel)
    panel.set_check_result(plain, check_study(plain, levels=2, keep_distances=True))
    headers = header_texts(panel.summary)
    assert "max angle [°]" not in headers
    assert headers[SUMMARY_JOINTS] == "q1 [°]"
    assert panel.model.angle_column is None
    assert "angle" not in panel.verdict.text()


def test_live_banner_names_both_poses_when_they_differ(limited):
    _, check = limited
    poses = list(check.poses)
    poses[0] = dataclasses.replace(poses[0], max_angle=math.radians(0.09))  # the largest angle at pose 1
    moved = dataclasses.replace(check, poses=tuple(poses))
    assert moved.worst_angle_pose == 0
    assert moved.worst_pose == 8
    assert live_state_of(moved).text.startswith(
        f"FAIL {check.max_distance:.6f} mm at pose 9, 0.09° > 0.08° at pose 1 (r = 1 mm")


def test_plot_titles_count_outside_r_apart_from_beyond_the_limit(limited):
    from robotol.app.gui.panels.results_panel import histogram_title, sphere_title

    _, check = limited
    pose = check.poses[check.worst_angle_pose]
    assert pose.outside_angle > 0
    assert pose.max_distance < pose.radius
    title = sphere_title(check.worst_angle_pose, pose, 100, pose.distances)
    assert title.endswith(f"0 outside r = 1 mm, {pose.outside_angle:,} beyond the angle limit")
    assert "\n0 % outside r\n" in histogram_title(check.worst_angle_pose, pose, pose.distances)
    unknown = sphere_title(0, pose, 1, pose.distances[:1])  # no distances kept: the total only
    assert unknown.endswith(f"{pose.outside:,} outside r = 1 mm or beyond the angle limit")
