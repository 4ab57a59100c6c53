"""``resources/system-libraries.txt`` names every system library the installed PySide6 links.

The libraries are read from the ELF ``NEEDED`` entries of the xcb and offscreen platform plugins,
the xcb GL integrations and the QtCore/QtGui/QtWidgets/QtSvg modules, following the Qt libraries
the wheel bundles; each one outside the wheel must be in the table. ``ldd`` and ``dpkg -S`` then
check, where the library is installed, that the table names the package that really brings it.
"""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
import sys
import types
from pathlib import Path

import pytest

from robotol.app.cli import main, system_libraries

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="ELF and Debian packages")


def elf_needed(path: Path) -> list[str]:
    """The ``DT_NEEDED`` sonames of an ELF shared object (64- or 32-bit, either byte order)."""
    data = path.read_bytes()
    assert data[:4] == b"\x7fELF", path
    wide, order = data[4] == 2, "<" if data[5] == 1 else ">"
    shoff = struct.unpack_from(order + ("Q" if wide else "I"), data, 0x28 if wide else 0x20)[0]
    shentsize, shnum = struct.unpack_from(order + "HH", data, 0x3A if wide else 0x2E)
    section = order + ("IIQQQQIIQQ" if wide else "IIIIIIIIII")
    sections = [struct.unpack_from(section, data, shoff + k * shentsize) for k in range(shnum)]
    entry = order + ("qQ" if wide else "iI")
    names = []
    for _, kind, _, _, offset, size, link, _, _, _ in sections:
        if kind != 6:  # SHT_DYNAMIC
            continue
        strings = sections[link][4]
        for at in range(offset, offset + size, struct.calcsize(entry)):
            tag, value = struct.unpack_from(entry, data, at)
            if tag == 0:
                break
            if tag == 1:  # DT_NEEDED
                start = strings + value
                names.append(data[start:data.index(b"\0", start)].decode())
    return names


def _pyside() -> Path:
    pyside6 = pytest.importorskip("PySide6")
    return Path(pyside6.__file__).parent


def outside_libraries(starts: list[Path]) -> dict[str, set[str]]:
    """Soname -> the wheel's files that need it, for every library the wheel does not bundle."""
    root = _pyside()
    bundled = {p.name: p for folder in (root / "Qt" / "lib", root, root.parent / "shiboken6")
               for p in folder.glob("*.so*")}
    seen: set[Path] = set()
    outside: dict[str, set[str]] = {}
    todo = list(starts)
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for soname in elf_needed(path):
            if soname in bundled:
                todo.append(bundled[soname])
            else:
                outside.setdefault(soname, set()).add(path.name)
    return outside


def _offscreen_starts() -> list[Path]:
    root = _pyside()
    modules = [root / f"Qt{name}.abi3.so" for name in ("Core", "Gui", "Widgets", "Svg")]
    return [p for p in modules if p.exists()] + [root / "Qt" / "plugins" / "platforms" / "libqoffscreen.so"]


def _screen_starts() -> list[Path]:
    plugins = _pyside() / "Qt" / "plugins"
    return [plugins / "platforms" / "libqxcb.so", *sorted((plugins / "xcbglintegrations").glob("*.so"))]


def test_table_is_well_formed() -> None:
    rows = system_libraries.system_packages()
    packages = [row.package for row in rows]
    sonames = [s for row in rows for s in row.sonames]
    assert len(packages) == len(set(packages))
    assert len(sonames) == len(set(sonames))
    assert {row.group for row in rows} == set(system_libraries.GROUPS)


def test_every_library_qt_links_is_in_the_table() -> None:
    table = {s: row for row in system_libraries.system_packages() for s in row.sonames}
    offscreen = outside_libraries(_offscreen_starts())
    screen = outside_libraries(_screen_starts())
    assert "libGL.so.1" in offscreen
    assert "libxcb-cursor.so.0" in screen
    missing = {s: sorted(users) for s, users in {**screen, **offscreen}.items() if s not in table}
    assert not missing, f"add these to resources/system-libraries.txt: {missing}"
    # What the offscreen tests load must be installed by the "qt" group, not only for a screen.
    wrong = {s: table[s].group for s in offscreen if table[s].group not in ("base", "qt")}
    assert not wrong, wrong


def _ldd(path: Path) -> dict[str, str | None]:
    done = subprocess.run(["ldd", str(path)], capture_output=True, text=True, check=True)
    found: dict[str, str | None] = {}
    for line in done.stdout.splitlines():
        parts = line.split()
        if len(parts) >= 3 and parts[1] == "=>":
            found[parts[0]] = None if parts[2] == "not" else parts[2]
    return found


@pytest.mark.skipif(shutil.which("ldd") is None or shutil.which("dpkg") is None, reason="needs ldd, dpkg")
def test_table_names_the_debian_package_of_each_installed_library() -> None:
    table = {s: row for row in system_libraries.system_packages() for s in row.sonames}
    paths: dict[str, str] = {}  # soname -> where the loader finds it
    for plugin in (*_screen_starts(), _offscreen_starts()[-1]):
        direct = set(outside_libraries([plugin]))
        paths.update({soname: path for soname, path in _ldd(plugin).items()
                      if soname in direct and soname in table and path is not None})
    # One dpkg -S for all (it reads every package's file list); after the /usr merge a library
    # may be registered under /lib or /usr/lib, so ask for both spellings.
    spellings = {soname: {path, os.path.realpath(path), path.replace("/usr/lib/", "/lib/"),
                          path.replace("/lib/", "/usr/lib/", 1) if not path.startswith("/usr/") else path}
                 for soname, path in paths.items()}
    owner = subprocess.run(["dpkg", "-S", *sorted(set().union(*spellings.values()))],
                           capture_output=True, text=True)
    owners = {}
    for line in owner.stdout.splitlines():
        package, _, path = line.partition(": ")
        owners[path.strip()] = package.split(":")[0].removesuffix("t64")
    wrong = {}
    for soname, names in spellings.items():
        found = {owners[n] for n in names if n in owners}
        if found and table[soname].package not in found:
            wrong[soname] = (sorted(found), table[soname].package)
    assert len(paths) > 10  # the loader found the libraries of this system
    assert not wrong, f"(dpkg -S says, the table says): {wrong}"


def test_gui_not_available_names_the_library_and_its_package(monkeypatch, capsys) -> None:
    broken = types.ModuleType("robotol.app.gui.main_window")

    def fail(name: str):
        raise ImportError("libxkbcommon.so.0: cannot open shared object file: No such file or directory")

    broken.__getattr__ = fail
    monkeypatch.setitem(sys.modules, "robotol.app.gui.main_window", broken)
    monkeypatch.setenv("QT_QPA_PLATFORM", "wayland")  # "a display"
    assert main(["sample:robot-a"]) == 2
    err = capsys.readouterr().err
    assert "the GUI is not available" in err
    assert "--headless" in err
    assert "libxkbcommon.so.0 (package libxkbcommon0)" in err
    assert "sudo apt-get install libxkbcommon0" in err


def test_missing_screen_libraries_are_named_before_qt_aborts(monkeypatch, capsys) -> None:
    monkeypatch.setattr(system_libraries, "loadable", lambda soname: soname != "libxcb-cursor.so.0")
    monkeypatch.setenv("QT_QPA_PLATFORM", "xcb")
    import robotol.app.gui.main_window  # noqa: F401 - importable; the window must not open

    assert main(["sample:robot-a"]) == 2
    err = capsys.readouterr().err
    assert "cannot open a window on this X11 screen" in err
    assert "libxcb-cursor.so.0 (package libxcb-cursor0)" in err
