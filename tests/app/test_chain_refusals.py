"""Robots in chain (URDF) form go everywhere D-H robots go: the numerics and the workbook.

The window and the design report show chain robots (tests/app/test_chain_window.py,
tests/app/test_report_chain.py); the workbook's Chain robot sheet is tested in
tests/core/test_excel_chain.py. Only the family transfer refuses them (Eq. 8 compares D-H lengths).
"""

from __future__ import annotations

import pytest

from robotol.core.io.excel import export_workbook, read_workbook
from robotol.core.io.project import load_sample
from robotol.core.serial.chain import dh_to_chain
from robotol.core.serial.check import check_study


@pytest.fixture
def chain_project():
    project = load_sample("robot-a")
    return project.replace_study(0, project.main.with_robot(dh_to_chain(project.main.robot)))


def test_the_check_and_the_workbook_work(chain_project, tmp_path):
    assert check_study(chain_project.main, levels=2).passed  # the numerics take chain robots
    export_workbook(chain_project, tmp_path / "a.xlsx")
    assert read_workbook(tmp_path / "a.xlsx") == chain_project
