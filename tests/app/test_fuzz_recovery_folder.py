"""The recovery folder as a hostile place (issue 25): loops, FIFOs, garbage locks, huge copies.

Whatever the folder holds, the scan returns (quickly, reading little), the window starts, a
readable copy no live window owns is offered, and everything unreadable is set aside.
"""

from __future__ import annotations

import json
import os
import socket
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robotol.app.gui.autosave import LOCK_SUFFIX, UNREADABLE, scan_recovery_folder
from robotol.core import limits
from robotol.core.io.project import load_project, project_to_dict

GOOD = json.dumps({**project_to_dict(load_project("sample:robot-a")),
                   "recovery": {"source": "", "saved": "2026-01-02T03:04:00"}})


def _copy(folder: Path, name: str) -> Path:
    path = folder / f"autosave-{name}.robotol.json"
    path.write_text(GOOD)
    return path


def test_4_a_symlink_loop_in_the_folder_is_set_aside_and_the_good_copy_offered(tmp_path):
    folder = tmp_path / "recovery"
    folder.mkdir()
    good = _copy(folder, "good")
    os.symlink("autosave-self.robotol.json", folder / "autosave-self.robotol.json")
    os.symlink("autosave-b.robotol.json", folder / "autosave-a.robotol.json")
    os.symlink("autosave-a.robotol.json", folder / "autosave-b.robotol.json")
    scan = scan_recovery_folder(folder, exclude=[folder / "autosave-self.robotol.json"])
    assert [f.path for f in scan.files] == [good]
    assert sorted(p.name for p in scan.set_aside) == ["autosave-a.robotol.json", "autosave-b.robotol.json"]


def test_4_a_looping_recovery_folder_offers_nothing(tmp_path):
    folder = tmp_path / "recovery"
    os.symlink(folder.name, folder)
    assert scan_recovery_folder(folder).files == []


def test_4_the_window_starts_with_a_symlink_loop_in_its_recovery_folder(qtbot, tmp_path):
    from robotol.app.gui.main_window import MainWindow
    from robotol.app.gui.settings import AppSettings

    folder = tmp_path / "recovery"
    folder.mkdir()
    os.symlink("autosave-x.robotol.json", folder / "autosave-x.robotol.json")
    AppSettings().recovery_folder = folder
    window = MainWindow(None, AppSettings())
    qtbot.addWidget(window)
    assert window.recover_unsaved_work() == []
    assert window.statusBar().currentMessage().startswith("1 unreadable recovery file set aside")


@pytest.mark.parametrize("lock", ["garbage", "empty", "folder", "fifo", "huge", "link-loop"])
def test_7_a_copy_whose_lock_no_window_can_hold_is_offered_and_the_lock_set_aside(tmp_path, lock):
    folder = tmp_path / "recovery"
    folder.mkdir()
    good = _copy(folder, "g")
    lock_path = Path(str(good) + LOCK_SUFFIX)
    if lock == "garbage":
        lock_path.write_bytes(b"\x00\xffnot a pid\n")
    elif lock == "empty":
        lock_path.write_bytes(b"")
        os.utime(lock_path, (1e9, 1e9))  # an old empty lock (a fresh one may be being written)
    elif lock == "folder":
        lock_path.mkdir()
    elif lock == "fifo":
        os.mkfifo(lock_path)
    elif lock == "huge":
        lock_path.write_bytes(b"123\n" + b"x" * 10_000)
    else:
        os.symlink(lock_path.name, lock_path)
    scan = scan_recovery_folder(folder)
    assert [f.path for f in scan.files] == [good]
    assert not lock_path.exists()
    assert not lock_path.is_symlink()
    aside = folder / UNREADABLE / lock_path.name
    assert aside.is_symlink() or aside.exists()


def test_a_fresh_empty_lock_is_left_to_qlockfile(tmp_path):
    """QLockFile creates the lock, then writes it: an empty lock of a moment ago is not garbage."""
    folder = tmp_path / "recovery"
    folder.mkdir()
    good = _copy(folder, "g")
    lock_path = Path(str(good) + LOCK_SUFFIX)
    lock_path.write_bytes(b"")
    scan_recovery_folder(folder)
    assert lock_path.exists()


def test_a_recovery_copy_that_is_a_fifo_is_set_aside_without_blocking(tmp_path):
    folder = tmp_path / "recovery"
    folder.mkdir()
    os.mkfifo(folder / "autosave-f.robotol.json")
    scan = scan_recovery_folder(folder)
    assert [p.name for p in scan.set_aside] == ["autosave-f.robotol.json"]


def test_a_huge_recovery_copy_is_set_aside_from_its_size(tmp_path):
    """The scan reads what it needs: a copy over the project size limit is never read."""
    folder = tmp_path / "recovery"
    folder.mkdir()
    huge = folder / "autosave-huge.robotol.json"
    with open(huge, "wb") as handle:
        handle.truncate(limits.MAX_PROJECT_BYTES + 1)  # sparse: 32 MB that cost nothing
    start = time.monotonic()
    scan = scan_recovery_folder(folder)
    assert time.monotonic() - start < 1.0
    assert [p.name for p in scan.set_aside] == [huge.name]


ENTRIES = st.sampled_from(["good", "garbage", "loop", "folder", "fifo", "sparse", "empty"])
LOCKS = st.sampled_from(["none", "garbage", "folder", "dead-pid", "empty"])


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(states=st.lists(st.tuples(ENTRIES, LOCKS), min_size=1, max_size=5))
def test_fuzzed_recovery_folders_never_stop_the_scan(tmp_path_factory, states):
    folder = tmp_path_factory.mktemp("fuzzed") / "recovery"
    folder.mkdir()
    good = set()
    for k, (entry, lock) in enumerate(states):
        path = folder / f"autosave-{k}.robotol.json"
        if entry == "good":
            path.write_text(GOOD)
            good.add(path)
        elif entry == "garbage":
            path.write_bytes(b"\xff{not json")
        elif entry == "loop":
            os.symlink(path.name, path)
        elif entry == "folder":
            path.mkdir()
        elif entry == "fifo":
            os.mkfifo(path)
        elif entry == "sparse":
            with open(path, "wb") as handle:
                handle.truncate(limits.MAX_PROJECT_BYTES + 1)
        else:
            path.write_bytes(b"")
        lock_path = Path(str(path) + LOCK_SUFFIX)
        if lock == "garbage":
            lock_path.write_bytes(b"garbage")
        elif lock == "folder":
            lock_path.mkdir()
        elif lock == "dead-pid":
            # no such process on this host: stale (a lock of another host may be live: kept)
            lock_path.write_text(f"999999999\nrobotol\n{socket.gethostname()}\n")
        elif lock == "empty":
            lock_path.write_bytes(b"")
            os.utime(lock_path, (1e9, 1e9))
    scan = scan_recovery_folder(folder)
    assert {f.path for f in scan.files} == good
    assert len(scan.set_aside) == len(states) - len(good)
    remaining = {p for p in folder.iterdir() if p.name != UNREADABLE}
    assert remaining <= good | {Path(str(p) + LOCK_SUFFIX) for p in good}


@pytest.mark.parametrize("kind", ["huge", "fifo", "folder"])
def test_a_settings_file_qt_must_not_read_is_set_aside(kind):
    """QSettings reads its whole INI file at once (and would block on a FIFO): looked at first."""
    from PySide6.QtCore import QSettings

    from robotol.app.gui.settings import APPLICATION, MAX_SETTINGS_BYTES, ORGANIZATION, AppSettings

    path = Path(QSettings(QSettings.Format.IniFormat, QSettings.Scope.UserScope, ORGANIZATION,
                          APPLICATION).fileName())
    path.unlink(missing_ok=True)
    if kind == "huge":
        with open(path, "wb") as handle:
            handle.write(b"[view]\nangle_unit=rad\n")
            handle.truncate(MAX_SETTINGS_BYTES + 1)
    elif kind == "fifo":
        os.mkfifo(path)
    else:
        path.mkdir()
    settings = AppSettings()
    assert settings.angle_unit == "deg"  # started afresh
    assert Path(str(path) + ".unreadable").exists()
