"""Tests that fail on a non-atomic writer or one without its fsync (issue 25, Deliver 4).

*Atomic.* A thread watches the target while another replaces it: every look must see the old
file (its inode, its size) or the new one (another inode, the new size) — never a missing,
truncated or growing file — and the new file must be the very inode the temporary file
was. Copying the temporary file
over the target, writing into the target, or unlinking it first all break that; the
``*_catches_*`` tests run those mutants through the same observer and require that it objects.

*Durable.* No test can see a missing fsync by killing a process: the kernel's page cache
outlives the process, so the file is complete after a kill with or without ``fsync``; only a
power cut or a kernel crash loses unsynced pages. What a test can check is the order of the
system calls that makes a power cut safe: the temporary file's data is synced before the
``os.replace`` (else the rename may reach the disk before the data), and the folder after it
(else the rename itself may be lost). The order is recorded by wrapping ``os.fsync`` and
``os.replace``; removing either fsync fails the test, and a mutant test shows it would.
"""

from __future__ import annotations

import os
import shutil
import threading
from pathlib import Path

import pytest

from robotol.core.io import atomic_file

OLD = b"A" * (8 * 2**20)
NEW = b"B" * (12 * 2**20)


def _observe_a_write(target: Path) -> tuple[set[tuple[int, int] | None], int, int, int]:
    """Replace ``target`` (holding OLD) by NEW while a thread looks at it.

    Returns the (inode, size) pairs seen (None: the target was missing), the old inode, the
    inode of the temporary file the new content was written to, and the number of looks taken
    while the write ran.
    """
    target.write_bytes(OLD)
    old_inode = target.stat().st_ino
    seen: set[tuple[int, int] | None] = set()
    looks = 0
    done = threading.Event()

    def watch() -> None:
        nonlocal looks
        while not done.is_set():
            try:
                info = os.stat(target)
            except FileNotFoundError:
                seen.add(None)
                continue
            seen.add((info.st_ino, info.st_size))
            looks += 1

    watcher = threading.Thread(target=watch)
    watcher.start()
    tmp_inode = -1
    try:
        with atomic_file.replacing(target) as tmp:
            tmp.write_bytes(NEW)
            tmp_inode = tmp.stat().st_ino
    finally:
        done.set()
        watcher.join()
    info = target.stat()
    seen.add((info.st_ino, info.st_size))
    return seen, old_inode, tmp_inode, looks


def _atomic_problems(target: Path) -> list[str]:
    seen, old_inode, tmp_inode, looks = _observe_a_write(target)
    problems = []
    if None in seen:
        problems.append("the target was missing during the write")
    final = target.stat()
    if final.st_ino != tmp_inode:  # deterministic: a copy, in place or not, is another inode
        problems.append("the target is not the temporary file renamed: it was copied or written")
    allowed = {(old_inode, len(OLD)), (final.st_ino, len(NEW))}
    partial = sorted(pair for pair in seen if pair is not None and pair not in allowed)
    if partial:
        problems.append(f"partial files seen (inode, size): {partial[:3]}")
    if target.read_bytes() != NEW:
        problems.append("the final file is not the new content")
    assert looks > 0  # the observer did run while the write was under way
    return problems


def test_the_target_is_always_the_old_or_the_new_file(tmp_path):
    assert _atomic_problems(tmp_path / "out.bin") == []


def _copy_instead_of_replace(src: str | os.PathLike[str], dst: str | os.PathLike[str]) -> None:
    shutil.copyfile(src, dst)
    os.unlink(src)


def _unlink_then_replace(src: str | os.PathLike[str], dst: str | os.PathLike[str]) -> None:
    os.unlink(dst)
    with open(src, "rb") as source, open(dst, "wb") as out:
        while chunk := source.read(2**16):
            out.write(chunk)
    os.unlink(src)


@pytest.mark.parametrize("mutant", [_copy_instead_of_replace, _unlink_then_replace],
                         ids=["copy over the target", "unlink, then write the target"])
def test_the_observer_catches_a_non_atomic_writer(tmp_path, monkeypatch, mutant):
    monkeypatch.setattr(atomic_file.os, "replace", mutant)
    assert _atomic_problems(tmp_path / "out.bin") != []


def _sync_order(target: Path) -> list[str]:
    """The fsyncs and the replace of one write, in order: ``fsync tmp``, ``replace``, ``fsync folder``."""
    events: list[str] = []
    folder_inode = target.parent.stat().st_ino
    real_fsync, real_replace = os.fsync, os.replace
    written: dict[str, int] = {}

    def fsync(fd: int) -> None:
        info = os.fstat(fd)
        if info.st_ino == folder_inode:
            events.append("fsync folder")
        elif info.st_ino == written.get("tmp"):
            events.append("fsync tmp")
        else:
            events.append("fsync other")
        real_fsync(fd)

    def replace(src: str | os.PathLike[str], dst: str | os.PathLike[str]) -> None:
        events.append("replace" if os.stat(src).st_ino == written.get("tmp") else "replace other")
        real_replace(src, dst)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(atomic_file.os, "fsync", fsync)
        patch.setattr(atomic_file.os, "replace", replace)
        with atomic_file.replacing(target) as tmp:
            tmp.write_bytes(b"new content")
            written["tmp"] = tmp.stat().st_ino
    return events


def _durability_problems(target: Path) -> list[str]:
    events = _sync_order(target)
    problems = []
    if "replace" not in events:
        return ["no os.replace of the temporary file"]
    at = events.index("replace")
    if "fsync tmp" not in events[:at]:
        problems.append("the temporary file's data is not synced before the replace")
    if "fsync folder" not in events[at:]:
        problems.append("the folder is not synced after the replace")
    return problems


def test_the_data_is_synced_before_the_replace_and_the_folder_after(tmp_path):
    (tmp_path / "out.txt").write_text("old")
    assert _durability_problems(tmp_path / "out.txt") == []
    assert (tmp_path / "out.txt").read_bytes() == b"new content"


@pytest.mark.parametrize("removed", ["_fsync_file", "_fsync_folder"])
def test_the_sync_order_test_catches_a_writer_without_its_fsync(tmp_path, monkeypatch, removed):
    monkeypatch.setattr(atomic_file, removed, lambda path: None)
    assert _durability_problems(tmp_path / "out.txt") != []
