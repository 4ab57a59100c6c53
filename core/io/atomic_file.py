"""The one way RoboTol writes a file: all of it or none of it.

:func:`replacing` yields a temporary path in the target's own folder; the caller writes the
whole file there (with any library that wants a file name), and when the block ends without
an exception the temporary file is flushed to disk, given the mode the target should have and
moved over the target in one ``os.replace``, and the folder is flushed too. So a crash, a
full disk or a kill leaves either the old file or the new one, never half of either.

- A symbolic link is followed: its target is replaced, the link stays a link.
- The target keeps its mode; a new file gets the umask's default (0644 under umask 022).
- A read-only target is refused, and so is an output that is one of the inputs.
- Temporary files are removed on any exception and on SIGTERM (:func:`install_signal_cleanup`);
  those a SIGKILL left behind are swept by the next save into the same folder.
- An error names the user's file, never a temporary name.
"""

from __future__ import annotations

import atexit
import contextlib
import errno
import os
import secrets
import signal
import stat
import sys
import threading
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from types import FrameType

from robotol.core.errors import RoboTolError

#: Every temporary file RoboTol makes ends its name in this (plus, for helpers, ".raw" etc.).
TEMP_MARK = ".robotol-tmp"

_live: set[Path] = set()
#: Reentrant: the SIGTERM handler runs in the main thread between two bytecodes, possibly while
#: that thread holds the lock, and takes it again (a plain lock would wait for ever).
_live_lock = threading.RLock()
#: The SIGTERM handler installed before RoboTol's (what :func:`signal.getsignal` gave).
_previous_sigterm: Callable[[int, FrameType | None], object] | int | signal.Handlers | None = None


class FileWriteError(RoboTolError):
    """A file could not be written; the message names the user's file."""


# ---- Public API


@contextlib.contextmanager
def replacing(path: str | os.PathLike[str], *, inputs: Iterable[str | os.PathLike[str]] = ()
              ) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; replace ``path`` by it when the block succeeds.

    Files whose names start with the yielded name (``tmp.name + ".raw"``, say) count as part
    of the same write and are removed with it.

    Raises
    ------
    FileWriteError
        The target is read-only, is one of ``inputs``, or cannot be written (the message
        names ``path`` and the reason).
    """
    shown = os.fspath(path)
    target = _resolve(Path(shown), shown)
    _refuse_inputs(target, shown, inputs)
    mode = _mode_for(target, shown)
    sweep_stale(target.parent)
    tmp = target.parent / f".{target.name}.{os.getpid()}.{secrets.token_hex(4)}{TEMP_MARK}"
    with _live_lock:
        _live.add(tmp)
    try:
        try:
            yield tmp
            if not tmp.exists():
                raise FileWriteError(f"cannot write {shown}: nothing was written")
            os.chmod(tmp, mode)
            _fsync_file(tmp)
            os.replace(tmp, target)
            _fsync_folder(target.parent)
        except OSError as exc:
            raise FileWriteError(f"cannot write {shown}: {exc.strerror or exc}") from None
    finally:
        _remove(tmp)
        with _live_lock:
            _live.discard(tmp)


def check_writable(path: str | os.PathLike[str], *,
                   inputs: Iterable[str | os.PathLike[str]] = ()) -> None:
    """Refuse now what :func:`replacing` would refuse at the end, before any long computation.

    A looping link, a read-only target, a missing folder or one of ``inputs``: raises
    :class:`FileWriteError` naming ``path``; nothing is written.
    """
    shown = os.fspath(path)
    target = _resolve(Path(shown), shown)
    _refuse_inputs(target, shown, inputs)
    _mode_for(target, shown)


def write_bytes(data: bytes, path: str | os.PathLike[str], *,
                inputs: Iterable[str | os.PathLike[str]] = ()) -> None:
    """Replace ``path`` by ``data`` atomically (see :func:`replacing`)."""
    with replacing(path, inputs=inputs) as tmp:
        tmp.write_bytes(data)


def write_text(text: str, path: str | os.PathLike[str], *,
               inputs: Iterable[str | os.PathLike[str]] = ()) -> None:
    """Replace ``path`` by ``text`` (UTF-8) atomically (see :func:`replacing`)."""
    write_bytes(text.encode("utf-8"), path, inputs=inputs)


def sweep_stale(folder: str | os.PathLike[str]) -> list[Path]:
    """Remove the temporary files that killed RoboTol processes left in ``folder``.

    A temporary file names the process that made it; it is stale once that process is gone.
    Returns the paths removed.
    """
    removed: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        if not entry.name.startswith(".") or TEMP_MARK not in entry.name:
            continue
        pid = _owner_pid(entry.name)
        if pid is not None and pid != os.getpid() and not _process_alive(pid):
            with contextlib.suppress(OSError):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
    return removed


def install_signal_cleanup() -> None:
    """On SIGTERM, remove the temporary files being written, then end as SIGTERM would.

    Call it once from the main thread (the CLI and the window do); later calls do nothing.
    """
    global _previous_sigterm
    if _previous_sigterm is not None or threading.current_thread() is not threading.main_thread():
        return
    _previous_sigterm = signal.getsignal(signal.SIGTERM)
    signal.signal(signal.SIGTERM, _on_sigterm)


# ---- Private API


def _resolve(path: Path, shown: str) -> Path:
    """The file a write to ``path`` must replace: a symlink's target, else ``path`` itself.

    A link that loops (``a -> b -> a``, or a folder on the way that does) is refused with a
    :class:`FileWriteError` naming ``shown``; a dangling link's target is the file to create.
    """
    try:
        if not path.is_symlink():
            os.stat(path.parent)  # a looping folder on the way: ELOOP here, not a RuntimeError later
            return path
        return Path(os.path.realpath(path, strict=True))
    except FileNotFoundError:
        return Path(os.path.realpath(path)) if path.is_symlink() else path
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise FileWriteError(f"cannot write {shown}: it is a symbolic link that loops (it leads "
                                 "back to itself); remove the link or choose another file") from None
        raise FileWriteError(f"cannot write {shown}: {exc.strerror or exc}") from None


def _same_place(path: Path) -> Path:
    """``path`` resolved, or as given when it cannot be (a loop, a folder without permission)."""
    try:
        return path.resolve()
    except (OSError, RuntimeError):  # Python 3.11 raises RuntimeError for a symlink loop
        return path.absolute()


def _refuse_inputs(target: Path, shown: str, inputs: Iterable[str | os.PathLike[str]]) -> None:
    for source in inputs:
        source_path = Path(os.fspath(source))
        same = _same_place(target) == _same_place(source_path)
        if not same and target.exists() and source_path.exists():
            with contextlib.suppress(OSError):
                same = os.path.samefile(target, source_path)
        if same:
            raise FileWriteError(
                f"cannot write {shown}: it is the input file too; choose another output file")


def _mode_for(target: Path, shown: str) -> int:
    try:
        info = target.stat()
    except FileNotFoundError:
        if not target.parent.is_dir():
            raise FileWriteError(f"cannot write {shown}: the folder {target.parent} does not exist") from None
        return 0o666 & ~_umask()
    except OSError as exc:
        raise FileWriteError(f"cannot write {shown}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(info.st_mode):
        raise FileWriteError(f"cannot write {shown}: it is not a regular file")
    mode = stat.S_IMODE(info.st_mode)
    if not mode & 0o222:
        raise FileWriteError(
            f"cannot write {shown}: it is read-only; make it writable or choose another file")
    return mode


def _umask() -> int:
    """The process's umask, read without changing it where the system allows."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)  # elsewhere: set and restore (there is no read-only call)
    os.umask(mask)
    return mask


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_folder(folder: Path) -> None:
    if sys.platform == "win32":
        return  # Windows cannot open a folder for fsync; NTFS journals the rename
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    except OSError:
        pass  # some file systems refuse fsync on a folder; the rename is done all the same
    finally:
        os.close(fd)


def _remove(tmp: Path) -> None:
    """Remove ``tmp`` and the helper files named after it (``tmp.raw``…)."""
    with contextlib.suppress(OSError):
        for entry in os.scandir(tmp.parent):
            if entry.name.startswith(tmp.name):
                with contextlib.suppress(OSError):
                    os.unlink(entry.path)


def _owner_pid(name: str) -> int | None:
    """The pid in ``.NAME.<pid>.<random>.robotol-tmp…``, or None for a foreign name."""
    stem = name[: name.index(TEMP_MARK)]
    parts = stem.rsplit(".", 2)
    if len(parts) == 3 and parts[1].isdigit():
        return int(parts[1])
    return None


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True  # someone else's process, or a system that cannot tell: leave its files
    return True


def _remove_live() -> None:
    with _live_lock:
        for tmp in list(_live):
            _remove(tmp)
        _live.clear()


def _on_sigterm(signum: int, frame: FrameType | None) -> None:
    _remove_live()
    previous = _previous_sigterm
    if callable(previous):
        previous(signum, frame)
        return
    if previous == signal.SIG_IGN:
        return
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    os.kill(os.getpid(), signal.SIGTERM)


atexit.register(_remove_live)
