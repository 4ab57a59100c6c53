"""Robots in chain (URDF) form: the parts that show D-H numbers refuse them instead of showing zeros."""

from __future__ import annotations

import pytest
from PySide6.QtWidgets import QMessageBox

from robotol.app.main_window import MainWindow
from robotol.app.report import build_report
from robotol.app.settings import AppSettings
from robotol.core.chain import dh_to_chain
from robotol.core.check import check_study
from robotol.core.errors import RoboTolError
from robotol.core.io.excel import export_workbook, read_workbook
from robotol.core.io.project import load_sample, save_project


@pytest.fixture
def chain_project():
    project = load_sample("robot-a")
    return project.replace_study(0, project.main.with_robot(dh_to_chain(project.main.robot)))


def test_the_check_and_the_workbook_work_and_the_report_refuses(chain_project, tmp_path):
    assert check_study(chain_project.main, levels=2).passed  # the numerics take chain robots
    export_workbook(chain_project, tmp_path / "a.xlsx")  # its Chain robot sheet: test_excel_chain.py
    assert read_workbook(tmp_path / "a.xlsx") == chain_project
    with pytest.raises(RoboTolError, match="the design report cannot show robots in chain"):
        build_report(chain_project)


def test_the_window_refuses_to_open_a_chain_project(qtbot, chain_project, tmp_path):
    path = tmp_path / "chain.robotol.json"
    save_project(chain_project, path)
    window = MainWindow("sample:robot-b", AppSettings())
    qtbot.addWidget(window)
    window.ask_save_changes = lambda: QMessageBox.StandardButton.Discard
    shown = []
    window.show_error = lambda title, text: shown.append((title, text))
    before = window.document.project
    assert not window.open_path(str(path))
    assert shown[0][0] == "Cannot open project"
    assert "cannot show robots in chain (URDF) form" in shown[0][1]
    assert window.document.project is before
