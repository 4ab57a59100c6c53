"""The one atomic writer: modes, links, refusals, clean-up and the sweep of stale temporaries."""

from __future__ import annotations

import os
import stat
import subprocess
import sys

import pytest

from robotol.core.io import atomic_file
from robotol.core.io.atomic_file import TEMP_MARK, FileWriteError, replacing, sweep_stale, write_text


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_new_file_gets_the_umasks_mode(tmp_path, umask_022):
    write_text("x", tmp_path / "a.txt")
    assert _mode(tmp_path / "a.txt") == 0o644
    os.umask(0o077)
    write_text("y", tmp_path / "b.txt")
    assert _mode(tmp_path / "b.txt") == 0o600


def test_existing_file_keeps_its_mode(tmp_path, umask_022):
    target = tmp_path / "a.txt"
    target.write_text("old")
    os.chmod(target, 0o640)
    write_text("new", target)
    assert target.read_text() == "new"
    assert _mode(target) == 0o640


def test_read_only_file_is_refused_and_kept(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    os.chmod(target, 0o444)
    with pytest.raises(FileWriteError, match=r"cannot write .*a\.txt: it is read-only"):
        write_text("new", target)
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


def test_a_symlink_stays_a_link_and_its_target_is_written(tmp_path):
    real = tmp_path / "real.txt"
    real.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    write_text("new", link)
    assert link.is_symlink()
    assert real.read_text() == "new"


def test_output_equal_to_the_input_is_refused(tmp_path):
    source = tmp_path / "book.xlsx"
    source.write_bytes(b"workbook")
    with pytest.raises(FileWriteError, match="is the input file too"):
        write_text("{}", source, inputs=[source])
    alias = tmp_path / "alias.xlsx"
    alias.symlink_to(source)
    with pytest.raises(FileWriteError, match="is the input file too"):
        write_text("{}", alias, inputs=[source])
    assert source.read_bytes() == b"workbook"


def test_an_exception_inside_the_block_leaves_the_old_file_and_no_temp(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")

    def half_written() -> None:
        with replacing(target) as tmp:
            tmp.write_text("half")
            (tmp.parent / (tmp.name + ".raw")).write_text("helper file")
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        half_written()
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


def test_errors_name_the_users_file_not_the_temporary(tmp_path, monkeypatch):
    with pytest.raises(FileWriteError, match=r"cannot write .*missing/a\.txt: the folder .* does not exist"):
        write_text("x", tmp_path / "missing" / "a.txt")

    def full(*args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic_file.os, "replace", full)
    with pytest.raises(FileWriteError) as info:
        write_text("x", tmp_path / "a.txt")
    assert str(info.value) == f"cannot write {tmp_path / 'a.txt'}: No space left on device"
    assert TEMP_MARK not in str(info.value)


def _dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_stale_temporaries_of_dead_processes_are_swept_on_the_next_save(tmp_path):
    dead = _dead_pid()
    stale = tmp_path / f".a.txt.{dead}.deadbeef{TEMP_MARK}"
    stale_raw = tmp_path / f".book.xlsx.{dead}.cafe0123{TEMP_MARK}.raw"
    mine = tmp_path / f".b.txt.{os.getpid()}.00000000{TEMP_MARK}"
    foreign = tmp_path / ".someone-elses.tmp"
    for path in (stale, stale_raw, mine, foreign):
        path.write_text("x")
    write_text("new", tmp_path / "a.txt")
    assert not stale.exists()
    assert not stale_raw.exists()
    assert mine.exists()  # a live process (this one) may still be writing it
    assert foreign.exists()  # not RoboTol's
    assert sweep_stale(tmp_path / "no-such-folder") == []


def test_a_sigterm_while_the_registry_is_locked_still_removes_the_file_and_ends(tmp_path):
    """The handler runs in the main thread between two bytecodes, so a SIGTERM can land while the
    main thread holds the lock of the temporary files' registry (adding or dropping one). The
    handler takes that lock too: with a plain lock the process hung for ever (a CI run waited 30 s
    for a SIGTERM-ed child of test_kill_during_save.py)."""
    tmp = tmp_path / f"x{TEMP_MARK}"
    code = f"""
import os, signal
from pathlib import Path
from robotol.core.io import atomic_file
atomic_file.install_signal_cleanup()
tmp = Path({str(tmp)!r})
tmp.write_text("half")
with atomic_file._live_lock:
    atomic_file._live.add(tmp)
    os.kill(os.getpid(), signal.SIGTERM)  # the handler runs here, inside the lock
    sum(range(1000))
print("survived")
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=20)
    assert proc.returncode == -15, proc.stderr
    assert "survived" not in proc.stdout
    assert not tmp.exists()
