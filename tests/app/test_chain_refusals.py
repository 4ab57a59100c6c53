"""Robots in chain (URDF) form: the workbook, which shows D-H numbers, refuses them instead of showing zeros.

The window and the design report show chain robots (tests/app/test_chain_window.py,
tests/app/test_report_chain.py)."""

from __future__ import annotations

import pytest

from robotol.core.chain import dh_to_chain
from robotol.core.check import check_study
from robotol.core.errors import RoboTolError
from robotol.core.io.excel import export_workbook
from robotol.core.io.project import load_sample


@pytest.fixture
def chain_project():
    project = load_sample("robot-a")
    return project.replace_study(0, project.main.with_robot(dh_to_chain(project.main.robot)))


def test_the_check_works_and_the_workbook_refuses(chain_project, tmp_path):
    assert check_study(chain_project.main, levels=2).passed  # the numerics take chain robots
    with pytest.raises(RoboTolError, match="the workbook cannot show robots in chain"):
        export_workbook(chain_project, tmp_path / "a.xlsx")
    assert not (tmp_path / "a.xlsx").exists()
