"""Recovery that cannot be poisoned: bad files are set aside, live windows' copies are left alone."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

from robotol.app.gui.autosave import UNREADABLE, Autosaver, scan_recovery_folder
from robotol.core.io.project import load_project, project_to_dict

GOOD = project_to_dict(load_project("sample:robot-a"))


def _write(folder, name, content) -> None:
    path = folder / f"{name}.robotol.json"
    path.write_text(content if isinstance(content, str) else json.dumps(content))


def test_malformed_recovery_files_are_set_aside_and_the_good_one_is_offered(tmp_path):
    folder = tmp_path / "recovery"
    folder.mkdir()
    _write(folder, "autosave-good", {**GOOD, "recovery": {"source": "x", "saved": "2026-01-02T03:04"}})
    _write(folder, "autosave-number", {**GOOD, "recovery": 5})  # readable: the info is ignored
    _write(folder, "autosave-bounds", {**GOOD, "allocation": {**GOOD["allocation"], "bounds": None}})
    _write(folder, "autosave-deep", '{"a":' * 50_000 + "1" + "}" * 50_000)
    _write(folder, "autosave-garbage", "\x00\xff not json")
    _write(folder, "autosave-huge", {**GOOD, "check": {"levels": 10**400}}.__repr__())
    scan = scan_recovery_folder(folder)
    assert sorted(f.path.name for f in scan.files) == ["autosave-good.robotol.json",
                                                       "autosave-number.robotol.json"]
    good = next(f for f in scan.files if f.path.name.startswith("autosave-good"))
    assert good.source == "x"
    assert good.saved is not None
    number = next(f for f in scan.files if f.path.name.startswith("autosave-number"))
    assert number.source == ""
    assert number.saved is None
    assert sorted(p.name for p in scan.set_aside) == [
        "autosave-bounds.robotol.json", "autosave-deep.robotol.json",
        "autosave-garbage.robotol.json", "autosave-huge.robotol.json"]
    assert all(p.parent == folder / UNREADABLE and p.exists() for p in scan.set_aside)
    assert "4 unreadable recovery files set aside in" in scan.notice()
    assert scan_recovery_folder(folder).set_aside == []  # moved once, not again


HOLDER = textwrap.dedent("""
    import sys, time
    from PySide6.QtCore import QLockFile
    lock = QLockFile(sys.argv[1] + ".lock")
    lock.setStaleLockTime(0)
    assert lock.tryLock(0)
    print("locked", flush=True)
    time.sleep(120)
""")


def test_a_live_windows_copy_is_never_offered_and_a_dead_ones_is(tmp_path):
    folder = tmp_path / "recovery"
    folder.mkdir()
    copy = folder / "autosave-other.robotol.json"
    copy.write_text(json.dumps(GOOD))
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(copy)], stdout=subprocess.PIPE,
                              text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        assert scan_recovery_folder(folder).files == []  # another live instance's autosave
    finally:
        holder.kill()
        holder.wait()
        holder.stdout.close()
    assert [f.path for f in scan_recovery_folder(folder).files] == [copy]  # its owner died


def test_this_windows_own_copy_is_locked_while_it_lives(qtbot, tmp_path):
    folder = tmp_path / "recovery"
    project = load_project("sample:robot-a")
    saver = Autosaver(lambda: project, folder=folder)
    assert saver.save_now() == saver.path
    assert scan_recovery_folder(folder).files == []  # held by this (live) window
    saver.stop()
    assert not saver.path.exists()
    assert scan_recovery_folder(folder).files == []


def test_the_window_starts_with_malformed_recovery_files_and_says_it_set_them_aside(qtbot, tmp_path):
    """run_gui's start: recover_unsaved_work scans the folder; bad files never stop the window."""
    from robotol.app.gui.main_window import MainWindow
    from robotol.app.gui.settings import AppSettings

    folder = tmp_path / "recovery"
    folder.mkdir()
    _write(folder, "autosave-bounds", {**GOOD, "allocation": {**GOOD["allocation"], "bounds": None}})
    _write(folder, "autosave-deep", "[" * 100_000)
    AppSettings().recovery_folder = folder
    window = MainWindow(None, AppSettings())
    qtbot.addWidget(window)
    assert window.recover_unsaved_work() == []  # nothing readable to offer, no dialog
    assert window.statusBar().currentMessage().startswith("2 unreadable recovery files set aside in")
    assert sorted(p.name for p in (folder / UNREADABLE).iterdir()) == [
        "autosave-bounds.robotol.json", "autosave-deep.robotol.json"]
