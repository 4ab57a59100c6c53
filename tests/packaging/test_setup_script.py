"""``scripts/setup.sh`` heals a broken ``.venv``, names python3-venv when it is missing, shows
pip's progress and installs the lock's versions (again when the lock changes).

The script runs on a copy of the scripts with a stand-in interpreter (a shell script that logs
its arguments, makes ``-m venv`` folders and answers ``-m pip``), so no real venv is built.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

FAKE_PYTHON = r"""#!/usr/bin/env bash
echo "$*" >> "$FAKE_LOG"
if [ "$1" = -c ]; then
  case "$2" in *ensurepip*) [ -z "${FAKE_NO_ENSUREPIP:-}" ]; exit ;; esac
  exec "$REAL_PYTHON" "$@"
fi
if [ "$1 $2" = "-m venv" ]; then
  mkdir -p "$3/bin" && cp "$0" "$3/bin/python" && exit 0
fi
if [ "$1 $2 $3" = "-m pip --version" ]; then
  [ -z "${FAKE_PIP_BROKEN:-}" ] || { echo "No module named pip" >&2; exit 1; }
  echo "pip 99 (fake)"; exit 0
fi
[ "$1 $2" = "-m pip" ] && exit 0
[ "$1 $2" = "-m compileall" ] && exit 0
exit 3
"""

INSTALL = ("-m pip install --no-compile -c constraints.txt --build-constraint constraints.txt "
           "--config-settings editable_mode=strict -e .[test]")

pytestmark = pytest.mark.skipif(shutil.which("bash") is None, reason="bash scripts")


@pytest.fixture
def checkout(tmp_path: Path) -> Path:
    (tmp_path / "scripts").mkdir()
    for script in ("setup.sh", "apt.sh", "system-packages.sh"):
        shutil.copy2(ROOT / "scripts" / script, tmp_path / "scripts" / script)
    (tmp_path / "resources").mkdir()
    shutil.copy2(ROOT / "resources" / "system-libraries.txt", tmp_path / "resources")
    shutil.copy2(ROOT / "pyproject.toml", tmp_path)
    shutil.copy2(ROOT / "constraints.txt", tmp_path)
    fake = tmp_path / "fake-python"
    fake.write_text(FAKE_PYTHON)
    fake.chmod(0o755)
    return tmp_path


def setup(checkout: Path, **env: str) -> tuple[subprocess.CompletedProcess[str], list[str]]:
    log = checkout / "calls.log"
    log.write_text("")
    full = {**os.environ, "PYTHON": str(checkout / "fake-python"), "REAL_PYTHON": sys.executable,
            "FAKE_LOG": str(log), "ROBOTOL_NO_SYSTEM_PACKAGES": "1", **env}
    done = subprocess.run(["bash", str(checkout / "scripts" / "setup.sh")], capture_output=True,
                          text=True, env=full, timeout=120)
    return done, log.read_text().splitlines()


def test_fresh_setup_shows_pip_progress_and_stamps(checkout: Path) -> None:
    done, calls = setup(checkout)
    assert done.returncode == 0, done.stderr
    assert "-m venv .venv" in calls
    install = [c for c in calls if c.startswith("-m pip install")]
    # no --quiet: pip's own progress shows; pip first, then everything at the lock's versions
    assert install == ["-m pip install -c constraints.txt pip", INSTALL]
    # then the bytecode, on every core, of the installed packages but their test folders
    compiled = [c for c in calls if c.startswith("-m compileall")]
    assert len(compiled) == 1
    assert compiled[0].startswith("-m compileall -q -j 0 -x /tests?/ /")
    assert calls.index(compiled[0]) > calls.index(INSTALL)
    assert (checkout / ".venv" / ".robotol-installed").exists()
    assert not (checkout / ".venv" / ".robotol-incomplete").exists()
    again, calls = setup(checkout)  # nothing to do the second time
    assert again.returncode == 0
    assert not [c for c in calls if "install" in c or "venv" in c]


@pytest.mark.parametrize("changed", ["pyproject.toml", "constraints.txt"])
def test_changed_requirements_or_lock_reinstall(checkout: Path, changed: str) -> None:
    assert setup(checkout)[0].returncode == 0
    stamp = checkout / ".venv" / ".robotol-installed"
    os.utime(checkout / changed, (stamp.stat().st_mtime + 5,) * 2)
    done, calls = setup(checkout)
    assert done.returncode == 0, done.stderr
    assert INSTALL in calls
    assert "-m venv .venv" not in calls


def test_a_new_module_is_linked_without_reinstalling_the_tools(checkout: Path) -> None:
    (checkout / "core").mkdir()
    (checkout / "core" / "model.py").write_text("")
    assert setup(checkout)[0].returncode == 0
    done, calls = setup(checkout)
    assert not any("-m pip install" in call for call in calls)  # nothing changed: nothing runs
    (checkout / "core" / "new_module.py").write_text("")
    done, calls = setup(checkout)
    assert done.returncode == 0, done.stderr
    relink = [call for call in calls if "-m pip install" in call]
    assert len(relink) == 1
    assert "--no-deps --config-settings editable_mode=strict -e ." in relink[0]
    assert "relinking" in done.stdout


@pytest.mark.parametrize("damage", ["no python", "half made", "no pip"])
def test_broken_venv_is_rebuilt(checkout: Path, damage: str) -> None:
    assert setup(checkout)[0].returncode == 0
    venv = checkout / ".venv"
    env = {}
    if damage == "no python":
        (venv / "bin" / "python").unlink()
    elif damage == "half made":
        (venv / ".robotol-incomplete").touch()
    else:
        env["FAKE_PIP_BROKEN"] = "1"
    done, calls = setup(checkout, **env)
    if damage == "no pip":  # pip stays broken in the new venv too: the script says so and stops
        assert done.returncode == 1
        assert "python3-venv" in done.stderr
        assert not venv.exists()
        return
    assert done.returncode == 0, done.stderr
    assert "broken or half-made" in done.stdout
    assert "-m venv .venv" in calls
    assert INSTALL in calls


def test_missing_venv_module_is_named_with_its_install_command(checkout: Path) -> None:
    done, calls = setup(checkout, FAKE_NO_ENSUREPIP="1")
    assert done.returncode == 1
    assert "sudo apt-get install python3-venv" in done.stderr
    assert not (checkout / ".venv").exists()
    assert "-m venv .venv" not in calls
