"""Preferences kept between sessions (QSettings): geometry, recent files, angle unit, palette,
the workspace screen's pose count and the autosave interval and folder."""

from __future__ import annotations

import math
import os
import stat
from pathlib import Path

from PySide6.QtCore import QByteArray, QSettings

from robotol.app.gui.autosave import DEFAULT_INTERVAL
from robotol.core.workspace.search import DEFAULT_SAMPLES

ORGANIZATION = "RoboTol"
APPLICATION = "RoboTol"
MAX_RECENT_FILES = 8
ANGLE_UNITS = ("deg", "rad")
#: Poses the workspace verification screens until the user sets another count (the core's).
DEFAULT_WORKSPACE_SAMPLES = DEFAULT_SAMPLES
#: Seconds between autosaves of the open project (a crash loses at most this much work).
DEFAULT_AUTOSAVE_INTERVAL = DEFAULT_INTERVAL


#: A settings file larger than this is not RoboTol's (its own are a few kB): it is set aside.
MAX_SETTINGS_BYTES = 2**20


def set_aside_foreign_settings_file() -> Path | None:
    """Rename a settings file Qt must not read (huge, a FIFO, a folder) to ``*.unreadable``.

    QSettings reads its whole INI file when it is made, so this looks first (its path comes
    from a probe of another name, which honours ``QSettings.setPath``). Returns the new name.
    """
    probe = QSettings(QSettings.Format.IniFormat, QSettings.Scope.UserScope, ORGANIZATION,
                      f"{APPLICATION}-path-probe")
    path = Path(probe.fileName()).with_name(f"{APPLICATION}.ini")
    try:
        info = path.stat()
    except OSError:  # none yet (or a looping link, which Qt reads as empty)
        return None
    if stat.S_ISREG(info.st_mode) and info.st_size <= MAX_SETTINGS_BYTES:
        return None
    aside = path.with_name(path.name + ".unreadable")
    try:
        os.replace(path, aside)
    except OSError:
        return None
    return aside


def use_settings_folder(folder: str | os.PathLike[str]) -> str:
    """Keep this process's settings and recovery copies under ``folder``, never the user's own.

    For benchmarks, screenshot scripts and tests (issue 27 item 10): QSettings' user-scope
    INI files go to ``folder/settings`` and the autosave's recovery copies to
    ``folder/recovery``. Returns the settings file :class:`AppSettings` now uses.
    """
    base = os.fspath(folder)
    QSettings.setDefaultFormat(QSettings.Format.IniFormat)
    QSettings.setPath(QSettings.Format.IniFormat, QSettings.Scope.UserScope, os.path.join(base, "settings"))
    settings = AppSettings()
    settings.recovery_folder = os.path.join(base, "recovery")
    return settings.file_name


class AppSettings:
    """Typed access to the application's QSettings (an INI file in the user's config folder)."""

    def __init__(self) -> None:
        set_aside_foreign_settings_file()
        self._qsettings = QSettings(QSettings.Format.IniFormat, QSettings.Scope.UserScope,
                                    ORGANIZATION, APPLICATION)

    # ---- Public API

    @property
    def file_name(self) -> str:
        return self._qsettings.fileName()

    def sync(self) -> None:
        self._qsettings.sync()

    @property
    def angle_unit(self) -> str:
        """``"deg"`` (default) or ``"rad"``: how angles are shown and typed."""
        value = str(self._qsettings.value("view/angle_unit", "deg"))
        return value if value in ANGLE_UNITS else "deg"

    @angle_unit.setter
    def angle_unit(self, unit: str) -> None:
        if unit not in ANGLE_UNITS:
            raise ValueError(f"angle unit must be one of {ANGLE_UNITS}, got {unit!r}")
        self._qsettings.setValue("view/angle_unit", unit)

    @property
    def dark_palette(self) -> bool:
        return _as_bool(self._qsettings.value("view/dark_palette", False))

    @dark_palette.setter
    def dark_palette(self, on: bool) -> None:
        self._qsettings.setValue("view/dark_palette", bool(on))

    @property
    def split_tolerances(self) -> bool:
        """Show tolerances as lower/upper columns instead of a symmetric ±."""
        return _as_bool(self._qsettings.value("view/split_tolerances", False))

    @split_tolerances.setter
    def split_tolerances(self, on: bool) -> None:
        self._qsettings.setValue("view/split_tolerances", bool(on))

    @property
    def geometry(self) -> QByteArray | None:
        value = self._qsettings.value("window/geometry")
        return value if isinstance(value, QByteArray) else None

    @geometry.setter
    def geometry(self, value: QByteArray) -> None:
        self._qsettings.setValue("window/geometry", value)

    @property
    def window_state(self) -> QByteArray | None:
        value = self._qsettings.value("window/state")
        return value if isinstance(value, QByteArray) else None

    @window_state.setter
    def window_state(self, value: QByteArray) -> None:
        self._qsettings.setValue("window/state", value)

    @property
    def recent_files(self) -> list[str]:
        """Most recent first; files that no longer exist are left out."""
        value = self._qsettings.value("files/recent", [])
        values = [value] if isinstance(value, str) else value if isinstance(value, list | tuple) else []
        files = [str(v) for v in values if v]
        return [f for f in files if os.path.exists(f)][:MAX_RECENT_FILES]

    def add_recent_file(self, path: str) -> list[str]:
        """Put ``path`` first in the recent files and return the new list."""
        path = os.path.abspath(path)
        files = [path] + [f for f in self.recent_files if os.path.abspath(f) != path]
        files = files[:MAX_RECENT_FILES]
        self._qsettings.setValue("files/recent", files)
        return files

    def clear_recent_files(self) -> None:
        self._qsettings.setValue("files/recent", [])

    @property
    def workspace_samples(self) -> int:
        """Poses the workspace verification screens (the Workspace tab's "poses to screen")."""
        return _positive_int(self._qsettings.value("workspace/samples", DEFAULT_WORKSPACE_SAMPLES),
                             DEFAULT_WORKSPACE_SAMPLES)

    @workspace_samples.setter
    def workspace_samples(self, samples: int) -> None:
        if isinstance(samples, bool) or int(samples) != samples or samples < 1:
            raise ValueError(f"the workspace screen needs a positive number of poses, got {samples!r}")
        self._qsettings.setValue("workspace/samples", int(samples))

    @property
    def live_check(self) -> bool:
        """Recheck the shown robot after every edit (the live verdict; default on)."""
        return _as_bool(self._qsettings.value("check/live", True))

    @live_check.setter
    def live_check(self, on: bool) -> None:
        self._qsettings.setValue("check/live", bool(on))

    @property
    def autofix_loosen(self) -> bool:
        """Auto-fix loosens a passing set by a common factor (default on)."""
        return _as_bool(self._qsettings.value("autofix/loosen", True))

    @autofix_loosen.setter
    def autofix_loosen(self, on: bool) -> None:
        self._qsettings.setValue("autofix/loosen", bool(on))

    @property
    def autofix_margin(self) -> float:
        """Share of r the auto-fix's loosening keeps in reserve, 0 to 0.5 (default 0)."""
        try:
            margin = float(self._qsettings.value("autofix/margin", 0.0))  # type: ignore[arg-type]
        except (TypeError, ValueError):
            return 0.0
        return margin if math.isfinite(margin) and 0.0 <= margin <= 0.5 else 0.0

    @autofix_margin.setter
    def autofix_margin(self, margin: float) -> None:
        if not (isinstance(margin, (int, float)) and math.isfinite(margin) and 0.0 <= margin <= 0.5):
            raise ValueError(f"the auto-fix margin must be between 0 and 0.5 of r, got {margin!r}")
        self._qsettings.setValue("autofix/margin", float(margin))

    @property
    def autosave_interval(self) -> float:
        """Seconds between autosaves of the open project (default 60; a stored value <= 0 reads as 60)."""
        value = self._qsettings.value("autosave/interval", DEFAULT_AUTOSAVE_INTERVAL)
        try:
            seconds = float(value)  # type: ignore[arg-type]
        except (TypeError, ValueError):
            return DEFAULT_AUTOSAVE_INTERVAL
        return seconds if math.isfinite(seconds) and seconds > 0 else DEFAULT_AUTOSAVE_INTERVAL

    @autosave_interval.setter
    def autosave_interval(self, seconds: float) -> None:
        if not (math.isfinite(float(seconds)) and float(seconds) > 0):
            raise ValueError(f"the autosave interval must be a positive number of seconds, got {seconds!r}")
        self._qsettings.setValue("autosave/interval", float(seconds))

    @property
    def recovery_folder(self) -> str:
        """Autosave folder; "" means the default (:func:`~robotol.app.gui.autosave.recovery_folder`)."""
        return str(self._qsettings.value("autosave/folder", "") or "")

    @recovery_folder.setter
    def recovery_folder(self, folder: str | os.PathLike[str]) -> None:
        self._qsettings.setValue("autosave/folder", os.fspath(folder))


def _positive_int(value: object, default: int) -> int:
    try:
        number = int(str(value))
    except ValueError:
        return default
    return number if number >= 1 else default


def _as_bool(value: object) -> bool:
    if isinstance(value, str):
        return value.strip().lower() in ("1", "true", "yes", "on")
    return bool(value)
