"""Preferences kept between sessions (QSettings): geometry, recent files, angle unit, palette."""

from __future__ import annotations

import os

from PySide6.QtCore import QByteArray, QSettings

ORGANIZATION = "RoboTol"
APPLICATION = "RoboTol"
MAX_RECENT_FILES = 8
ANGLE_UNITS = ("deg", "rad")


class AppSettings:
    """Typed access to the application's QSettings (an INI file in the user's config folder)."""

    def __init__(self) -> None:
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
        if isinstance(value, str):
            value = [value]
        files = [str(v) for v in (value or []) if v]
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


def _as_bool(value: object) -> bool:
    if isinstance(value, str):
        return value.strip().lower() in ("1", "true", "yes", "on")
    return bool(value)
