"""The window's contract (robotol.app.gui.host) matches the window."""

from __future__ import annotations

from PySide6.QtWidgets import QMainWindow

from robotol.app.gui.actions import ACTIONS
from robotol.app.gui.host import WindowHost
from robotol.app.gui.live_workbench import LiveWorkbenchMixin
from robotol.app.gui.project_files import ProjectFilesMixin
from robotol.app.gui.robot_conversion import RobotConversionMixin


def test_the_host_declares_exactly_the_actions_the_window_builds() -> None:
    declared = {name for name in WindowHost.__annotations__ if name.startswith("action_")}
    built = {f"action_{spec.name}" for spec in ACTIONS} | {"action_undo", "action_redo"}
    assert declared == built


def test_at_run_time_the_host_adds_and_hides_nothing() -> None:
    assert WindowHost.__bases__ == (object,)
    assert not issubclass(WindowHost, QMainWindow)
    own = {name for name in vars(WindowHost) if not name.startswith("__")}
    assert own == set(), own  # only annotations: no attribute, no method
    for mixin in (LiveWorkbenchMixin, ProjectFilesMixin, RobotConversionMixin):
        assert issubclass(mixin, WindowHost)


def test_the_window_has_every_declared_part(window) -> None:
    missing = [name for name in WindowHost.__annotations__ if not hasattr(window, name)]
    assert missing == []
