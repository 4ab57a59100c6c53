"""The scripting facade ``robotol.core``: cheap to import, every name resolves, the docs' script runs."""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

import robotol.core as rt

DOCS = Path(__file__).resolve().parents[2] / "docs" / "api.md"


def _run(code: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def test_every_exported_name_resolves_to_its_module():
    # A submodule named like an export (say allocation.first_allocation beside the function allocate)
    # would replace the function on the package as soon as anything imports the submodule.
    importlib.import_module("robotol.core.io.excel")
    for name in rt.__all__:
        value = getattr(rt, name)
        assert not isinstance(value, ModuleType), f"robotol.core.{name} is a module, not the export"
        if name not in ("__version__", "ProgressCallback"):
            assert value.__module__.startswith("robotol.core."), name
    assert set(dir(rt)) == set(rt.__all__)
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        rt.nonsense  # noqa: B018


def test_import_is_cheap_and_names_load_on_use(tmp_path):
    out = _run("import sys, robotol.core as rt; a = 'numpy' in sys.modules; rt.check_study; "
               "print(a, 'robotol.core.serial.check' in sys.modules, 'scipy' in sys.modules)", tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "True", "False"]


def test_generic_names_core_and_app_are_not_installed(tmp_path):
    for name in ("core", "app"):
        out = _run(f"import {name}", tmp_path)
        assert out.returncode != 0, name
        assert f"No module named '{name}'" in out.stderr
    assert _run("import robotol.core, robotol.app", tmp_path).returncode == 0


def test_version_is_the_installed_distributions():
    from importlib.metadata import version

    assert rt.__version__ == version("robotol")


def test_docs_script_runs(tmp_path):
    """The ten-line script of docs/api.md: loads, checks, allocates, auto-fixes and exports."""
    script = re.search(r"```python\n(.*?)```", DOCS.read_text(encoding="utf-8"), re.S).group(1)
    out = _run(script, tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("PASS at the 10 survey poses, max 0.869220 mm")
    book = rt.read_workbook(tmp_path / "robot-a.xlsx")
    assert book.main.robot == rt.load_sample("robot-a").main.robot
