"""A built wheel works on its own: installed into a fresh venv outside the checkout, ``robotol``
finds its samples (``robotol.resources``) and claims no top-level name but ``robotol``.

The wheel is built from a copy of the sources (so the checkout gets no ``build/``) with
``pip wheel --no-deps``; the fresh venv has no pip and sees the test venv's dependencies
(numpy, scipy, ...) through a ``.pth`` line, never the editable install's finder.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
#: One worker (pytest-xdist --dist loadgroup) runs the module: the wheel and its venv are built once.
pytestmark = pytest.mark.xdist_group("wheel")
SOURCES = ("pyproject.toml", "README.md", "core", "app", "resources", "docs")



def _run(args: list[str], cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["QT_QPA_PLATFORM"] = "offscreen"
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    work = tmp_path_factory.mktemp("wheel")
    src = work / "src"
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            src.mkdir(exist_ok=True)
            shutil.copy2(ROOT / name, src / name)
    done = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--wheel-dir", str(work / "dist"),
                 "--build-constraint", str(ROOT / "constraints.txt"), str(src)], cwd=work, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    (path,) = (work / "dist").glob("robotol-*.whl")
    return path


@pytest.fixture(scope="module")
def venv(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh venv outside the checkout with only the wheel installed (its dependencies are the
    test venv's site-packages, added as a plain path: their .pth files stay unread)."""
    where = tmp_path_factory.mktemp("venv") / "venv"
    done = _run([sys.executable, "-m", "venv", "--without-pip", str(where)], cwd=where.parent)
    assert done.returncode == 0, done.stderr
    python = where / "bin" / "python"
    done = _run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps",
                 "--no-index", str(wheel)], cwd=where.parent, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    site = Path(_run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                     cwd=where.parent).stdout.strip())
    (site / "robotol-test-dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return where


def test_wheel_holds_one_top_level_package_and_the_data(wheel: Path) -> None:
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
        (top_level,) = [n for n in names if n.endswith(".dist-info/top_level.txt")]
        assert archive.read(top_level).decode().split() == ["robotol"]
        (metadata,) = [n for n in names if n.endswith(".dist-info/METADATA")]
        assert "License-Expression: MIT" in archive.read(metadata).decode()
    assert {n.split("/")[0] for n in names if not n.startswith("robotol-")} == {"robotol"}
    for sample in (ROOT / "resources" / "samples").glob("*.robotol.json"):
        assert f"robotol/resources/samples/{sample.name}" in names
    assert "robotol/resources/icons/robotol.png" in names
    assert "robotol/resources/icons/robotol.svg" in names
    assert "robotol/resources/system-libraries.txt" in names
    assert "robotol/docs/user-guide.md" in names  # Help → User guide
    assert not [n for n in names if n.startswith("robotol/docs/") and n.endswith(".png")]


def test_installed_wheel_lists_and_checks_the_samples(venv: Path) -> None:
    cwd = venv.parent
    where = _run([str(venv / "bin" / "python"), "-c",
                  "import robotol.core.io.project as p; print(p.__file__); print(p.SAMPLES_DIR)"], cwd=cwd)
    assert where.returncode == 0, where.stderr
    module, samples = where.stdout.split()
    assert Path(module).is_relative_to(venv)
    assert Path(samples).is_relative_to(venv)

    listed = _run([str(venv / "bin" / "robotol"), "samples"], cwd=cwd)
    assert listed.returncode == 0, listed.stderr
    assert "sample:robot-a" in listed.stdout
    assert "sample:delta" in listed.stdout

    # The survey poses: the point is that the installed samples load and check (the workspace
    # certificate of robot A, the default scope, takes a minute and is tested elsewhere).
    checked = _run([str(venv / "bin" / "python"), "-m", "robotol.app.cli", "check", "sample:robot-a",
                    "--json", "--scope", "survey"], cwd=cwd)
    assert checked.returncode == 0, checked.stderr
    doc = json.loads(checked.stdout)
    assert doc["scope"] == "survey"
    assert doc["passed"] is True
    assert len(doc["poses"]) == 10

    version = _run([str(venv / "bin" / "python"), "-m", "robotol.app", "--version"], cwd=cwd)
    assert version.returncode == 0, version.stderr
    assert version.stdout.startswith("robotol ")


def test_installed_wheel_claims_no_generic_top_level_names(venv: Path) -> None:
    for name in ("core", "app", "resources"):
        done = _run([str(venv / "bin" / "python"), "-c", f"import {name}"], cwd=venv.parent)
        assert done.returncode != 0, name
        assert "ModuleNotFoundError" in done.stderr, (name, done.stderr)
