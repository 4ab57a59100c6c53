"""Crash-safe autosave: a recovery copy of the open project, and the offer to restore it.

:class:`Autosaver` asks a callable every ``interval`` seconds for the current
project — ``None`` when the document is clean (saved) — and writes it
atomically (:func:`robotol.core.io.project.write_json_atomic`: a temporary file, then
``os.replace``) to one recovery file of this session in the recovery folder
(``QStandardPaths.AppDataLocation / "recovery"`` unless a folder is given).
A clean document, :meth:`Autosaver.discard` (after a save) and
:meth:`Autosaver.stop` (a normal close) remove that file, so whatever is left
in the folder at the next start was left by a session that did not end
normally: :func:`find_recovery_files` lists it and :func:`offer_recovery`
asks the user what to do.

A recovery file is an ordinary project file with one extra top-level entry,
``"recovery": {"source", "saved", "pid", "pending"}`` (the project's own path or
``sample:NAME``, the time it was written, the writing process, and the typed
entries the project refused — see :class:`PendingEntry`), which the project
reader ignores.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import stat
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from PySide6.QtCore import QLockFile, QObject, QStandardPaths, QTimer, Signal
from PySide6.QtWidgets import QMessageBox, QWidget

from robotol.core.errors import RoboTolError
from robotol.core.io.bounded_json import read_json
from robotol.core.io.project import load_project, project_from_dict, project_to_dict, write_json_atomic
from robotol.core.model import Project

SUFFIX = ".robotol.json"
#: A window's lock beside its recovery file; a live lock means "not a crash, leave it".
LOCK_SUFFIX = ".lock"
#: Subfolder of the recovery folder for files that could not be read.
UNREADABLE = "unreadable"
DEFAULT_INTERVAL = 60.0
#: Recovery copies looked at in one scan (a folder of thousands is not RoboTol's doing).
MAX_SCANNED_FILES = 200
#: A QLockFile holds ``pid\napp\nhost\n``; a larger "lock" is not one.
MAX_LOCK_BYTES = 4096
#: An empty lock this young (seconds) may be a window's being written: left to QLockFile.
FRESH_LOCK_SECONDS = 10.0
#: At most this many refused entries are kept in a recovery file, each text at most this long.
MAX_PENDING_ENTRIES = 10_000
MAX_PENDING_TEXT = 10_000


@dataclass(frozen=True)
class PendingEntry:
    """A typed entry the project refused (an invalid cell), as the recovery file keeps it.

    ``sheet`` is the tab's name ("Robot", "Poses", …), ``robot`` the index of the
    robot the sheet showed, ``row`` and ``column`` the cell (from 0).
    """

    sheet: str
    robot: int
    row: int
    column: int
    text: str
    message: str

    def to_dict(self) -> dict[str, object]:
        return {"sheet": self.sheet, "robot": self.robot, "row": self.row, "column": self.column,
                "text": self.text, "message": self.message}


def pending_from_list(entries: object) -> tuple[PendingEntry, ...]:
    """The entries of a recovery file's ``"pending"`` list; malformed ones are skipped."""
    if not isinstance(entries, list):
        return ()
    out = []
    for entry in entries[:MAX_PENDING_ENTRIES]:
        if not isinstance(entry, dict):
            continue
        sheet, text, message = entry.get("sheet"), entry.get("text"), entry.get("message")
        numbers = [entry.get(key) for key in ("robot", "row", "column")]
        if not (isinstance(sheet, str) and isinstance(text, str) and isinstance(message, str)
                and all(isinstance(n, int) and not isinstance(n, bool) and 0 <= n < 1_000_000
                        for n in numbers)):
            continue
        out.append(PendingEntry(sheet[:100], numbers[0], numbers[1], numbers[2],  # type: ignore[arg-type]
                                text[:MAX_PENDING_TEXT], message[:MAX_PENDING_TEXT]))
    return tuple(out)


def recovery_folder() -> Path:
    """The default recovery folder: ``<AppDataLocation>/recovery``."""
    base = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.AppDataLocation)
    if not base:
        base = str(Path.home() / ".local" / "share" / "RoboTol")
    return Path(base) / "recovery"


@dataclass(frozen=True)
class RecoveryFile:
    """One recovery copy left by an earlier session.

    Attributes
    ----------
    path : Path
        The recovery file.
    project_name : str
    source : str
        Path (or ``sample:NAME``) the project was opened from, "" if it was new.
    saved : datetime or None
        When the copy was written.
    pending : tuple of PendingEntry
        The refused entries the cells held.
    """

    path: Path
    project_name: str
    source: str
    saved: _dt.datetime | None
    pending: tuple[PendingEntry, ...] = ()

    def load(self) -> Project:
        """The recovered project (raises ``ProjectFileError`` if it cannot be read)."""
        return load_project(self.path)

    def describe(self) -> str:
        when = f"{self.saved:%Y-%m-%d %H:%M}" if self.saved else "unknown time"
        return f"{self.project_name} ({self.source or 'new project'}, autosaved {when})"


class Autosaver(QObject):
    """Write the current project to a recovery file every ``interval`` seconds.

    Parameters
    ----------
    snapshot : callable
        ``snapshot() -> Project | None``: the project as it is now, or None when
        there is nothing unsaved.
    interval : float
        Seconds between autosaves (> 0).
    folder : path, optional
        Recovery folder (default :func:`recovery_folder`); created when first needed.
    source : str
        Where the project came from, recorded in the recovery file.
    parent : QObject, optional
    """

    sig_autosaved = Signal(str)
    """A recovery copy was written; its path."""
    sig_autosave_failed = Signal(str)
    """A recovery copy could not be written; the reason."""

    def __init__(self, snapshot: Callable[[], Project | None], *, interval: float = DEFAULT_INTERVAL,
                 folder: str | os.PathLike[str] | None = None, source: str = "",
                 parent: QObject | None = None,
                 pending: Callable[[], Sequence[PendingEntry]] = tuple) -> None:
        QObject.__init__(self, parent)
        self._pending = pending
        if not interval > 0:
            raise ValueError(f"autosave interval must be > 0 s, got {interval}")
        self._snapshot = snapshot
        self._folder = Path(folder) if folder is not None else recovery_folder()
        self._source = source
        stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
        self._path = self._folder / f"autosave-{stamp}-{os.getpid()}-{id(self):x}{SUFFIX}"
        self._last_text: str | None = None
        self._lock = _lock_for(self._path)
        self._timer = QTimer(self)
        self._timer.setInterval(max(1, round(interval * 1000)))
        self._timer.timeout.connect(self.save_now)

    # ---- Public API

    @property
    def path(self) -> Path:
        """This session's recovery file (it exists only while there is unsaved work)."""
        return self._path

    @property
    def folder(self) -> Path:
        return self._folder

    @property
    def interval(self) -> float:
        """Seconds between autosaves."""
        return self._timer.interval() / 1000.0

    def is_active(self) -> bool:
        return self._timer.isActive()

    def set_source(self, source: str) -> None:
        """Record where the project now lives (after Open or Save As)."""
        self._source = source
        self._last_text = None

    def start(self) -> None:
        """Start the timer (the first autosave comes after one interval)."""
        self._timer.start()

    def stop(self) -> None:
        """Stop the timer and remove the recovery file: the normal end of a session."""
        self._timer.stop()
        self.discard()
        if self._lock.isLocked():
            self._lock.unlock()

    def save_now(self) -> Path | None:
        """Write the recovery copy now; None (and the copy removed) when the project is clean."""
        try:
            project = self._snapshot()
        except Exception as exc:  # a broken snapshot must not kill the timer
            self.sig_autosave_failed.emit(f"autosave: cannot take the project: {exc}")
            return None
        if project is None:
            self.discard()
            return None
        try:
            doc = project_to_dict(project)
            entries = [entry.to_dict() for entry in self._pending()]
            text = json.dumps([doc, entries], sort_keys=True, allow_nan=False)
        except (TypeError, ValueError) as exc:  # never raise in the timer's slot
            self.sig_autosave_failed.emit(f"autosave: cannot write the project: {exc}")
            return None
        if text == self._last_text and self._path.exists():
            return self._path  # nothing changed since the last copy
        doc["recovery"] = {"source": self._source, "pid": os.getpid(),
                           "saved": _dt.datetime.now().astimezone().isoformat(timespec="seconds")}
        if entries:
            doc["recovery"]["pending"] = entries
        try:
            self._folder.mkdir(parents=True, exist_ok=True)
            if not self._lock.isLocked() and not self._lock.tryLock(0):
                raise OSError(f"cannot lock {self._path.name}{LOCK_SUFFIX}")
            write_json_atomic(doc, self._path)
        except (OSError, ValueError) as exc:
            self.sig_autosave_failed.emit(f"autosave to {self._path} failed: {exc}")
            return None
        self._last_text = text
        self.sig_autosaved.emit(str(self._path))
        return self._path

    def discard(self) -> None:
        """Remove the recovery file (after a clean save, or on close)."""
        self._last_text = None
        try:
            self._path.unlink(missing_ok=True)
        except OSError as exc:
            self.sig_autosave_failed.emit(f"cannot remove {self._path}: {exc}")


@dataclass(frozen=True)
class RecoveryScan:
    """What :func:`scan_recovery_folder` found.

    Attributes
    ----------
    files : list of RecoveryFile
        Readable recovery copies of sessions that ended abnormally, newest first.
    set_aside : list of Path
        Unreadable files moved to the ``unreadable`` subfolder (kept for inspection).
    """

    files: list[RecoveryFile]
    set_aside: list[Path]

    def notice(self) -> str:
        """One line for the status bar about the files set aside ("" if none)."""
        if not self.set_aside:
            return ""
        count = len(self.set_aside)
        return (f"{count} unreadable recovery file{'s' if count > 1 else ''} set aside in "
                f"{self.set_aside[0].parent}")


def scan_recovery_folder(folder: str | os.PathLike[str] | None = None, *,
                         exclude: Sequence[str | os.PathLike[str]] = ()) -> RecoveryScan:
    """Recovery copies in ``folder`` (default :func:`recovery_folder`) that no live RoboTol owns.

    A copy whose lock is held by a running RoboTol window (this process or another) is
    skipped: it is that window's autosave, not a crash's. A file that cannot be read as a
    project is moved to ``folder/unreadable`` and listed in ``set_aside``; nothing in the
    folder can stop the window from starting.
    """
    root = Path(folder) if folder is not None else recovery_folder()
    try:
        if not root.is_dir():
            return RecoveryScan([], [])
        candidates = sorted(root.glob(f"*{SUFFIX}"))[:MAX_SCANNED_FILES]
    except (OSError, RuntimeError):  # an unreadable or looping folder: nothing to offer
        return RecoveryScan([], [])
    skip = {_resolved(Path(p)) for p in exclude}
    found: list[tuple[float, RecoveryFile]] = []
    set_aside: list[Path] = []
    for path in candidates:
        if path.name.startswith(".") or _resolved(path) in skip:
            continue
        lock = Path(str(path) + LOCK_SUFFIX)
        garbage = _garbage_lock(lock)
        if not garbage and _owned_by_live_window(path):
            continue
        try:
            found.append((path.lstat().st_mtime, _read_recovery_file(path)))
        except (OSError, RuntimeError, RoboTolError):
            moved = _set_aside(path, root / UNREADABLE)
            if moved is not None:
                set_aside.append(moved)
            garbage = garbage or lock.is_symlink() or lock.exists()
        if garbage:  # nothing owns it: out of the way, so the copy is no longer "locked"
            _set_aside(lock, root / UNREADABLE)
    found.sort(key=lambda item: item[0], reverse=True)
    return RecoveryScan([f for _, f in found], set_aside)


def _resolved(path: Path) -> Path:
    """``path`` resolved, or made absolute when it cannot be (a symlink loop)."""
    try:
        return path.resolve()
    except (OSError, RuntimeError):  # Python 3.11 raises RuntimeError for a loop
        return path.absolute()


def _garbage_lock(lock: Path) -> bool:
    """True for a lock no window can hold: not a regular file, or without a pid on its first line.

    QLockFile writes the owner's pid, application and host on three lines; a lock that is a
    folder, a link, a FIFO, or whose first line is not a pid was made by no RoboTol window and
    never goes stale by itself. Only the first :data:`MAX_LOCK_BYTES` bytes are read. An empty
    lock younger than :data:`FRESH_LOCK_SECONDS` may be one QLockFile is still writing.
    """
    try:
        info = lock.lstat()
    except FileNotFoundError:
        return False
    except OSError:
        return True
    if not stat.S_ISREG(info.st_mode):
        return True
    if info.st_size == 0 and time.time() - info.st_mtime < FRESH_LOCK_SECONDS:
        return False
    try:
        with open(lock, "rb") as handle:
            head = handle.read(MAX_LOCK_BYTES)
    except OSError:
        return True
    first = head.split(b"\n", 1)[0].strip()
    pid_line = first.isdigit() and len(first) <= 10 and 0 < int(first) < 2**31
    return not pid_line or info.st_size > MAX_LOCK_BYTES


def find_recovery_files(folder: str | os.PathLike[str] | None = None, *,
                        exclude: Sequence[str | os.PathLike[str]] = ()) -> list[RecoveryFile]:
    """The readable recovery copies of :func:`scan_recovery_folder`, newest first."""
    return scan_recovery_folder(folder, exclude=exclude).files


def _read_recovery_file(path: Path) -> RecoveryFile:
    doc = read_json(path)
    project = project_from_dict(doc, str(path))
    info = doc.get("recovery") if isinstance(doc, dict) else None
    info = info if isinstance(info, dict) else {}
    saved = None
    if isinstance(info.get("saved"), str):
        try:
            saved = _dt.datetime.fromisoformat(info["saved"])
        except ValueError:
            saved = None
    source = info.get("source")
    return RecoveryFile(path, project.name, source if isinstance(source, str) else "", saved,
                        pending_from_list(info.get("pending")))


def _set_aside(path: Path, folder: Path) -> Path | None:
    """Move an unreadable recovery file (or a garbage lock) out of the way (None if even that fails).

    A folder of that name already set aside gets a numbered name beside it.
    """
    try:
        folder.mkdir(exist_ok=True)
        target = folder / path.name
        for number in range(1, 100):
            if not (target.is_dir() and not target.is_symlink()):
                break
            target = folder / f"{path.name}.{number}"
        os.replace(path, target)
        return target
    except OSError:
        return None


def _lock_for(path: Path) -> QLockFile:
    lock = QLockFile(str(path) + LOCK_SUFFIX)
    lock.setStaleLockTime(0)  # stale only when its process is gone, however long a session lasts
    return lock


def _owned_by_live_window(path: Path) -> bool:
    """True if a running RoboTol holds the lock of this recovery file."""
    if not Path(str(path) + LOCK_SUFFIX).exists():
        return False
    probe = _lock_for(path)
    if probe.tryLock(0):  # the owner is gone: the lock was stale
        probe.unlock()
        return False
    return probe.error() == QLockFile.LockError.LockFailedError


def offer_recovery(parent: QWidget | None, files: Sequence[RecoveryFile]) -> list[RecoveryFile]:
    """Ask whether to restore the recovery copies; return the ones to open.

    *Restore* returns ``files`` (the caller opens them and removes each once it is
    open); *Discard* deletes them and returns ``[]``; *Later* keeps them for the
    next start and returns ``[]``.
    """
    if not files:
        return []
    box = QMessageBox(parent)
    box.setIcon(QMessageBox.Icon.Question)
    box.setWindowTitle("Recover unsaved work")
    count = len(files)
    box.setText(f"RoboTol found {count} project{'s' if count > 1 else ''} with unsaved changes "
                "from a session that did not close normally.")
    box.setInformativeText("\n".join(f.describe() for f in files))
    restore = box.addButton("&Restore", QMessageBox.ButtonRole.AcceptRole)
    discard = box.addButton("&Discard", QMessageBox.ButtonRole.DestructiveRole)
    box.addButton("&Later", QMessageBox.ButtonRole.RejectRole)
    box.setDefaultButton(restore)
    box.exec()
    clicked = box.clickedButton()
    if clicked == restore:
        return list(files)
    if clicked == discard:
        for f in files:
            f.path.unlink(missing_ok=True)
    return []
