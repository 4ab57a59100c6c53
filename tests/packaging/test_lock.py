"""``constraints.txt``, the lock, pins every requirement of pyproject.toml and is what is installed.

pyproject.toml keeps ranges (for the wheel's users); the lock (``bash scripts/lock.sh``) pins
each requirement, and each of theirs, to one exact version inside that range, which
``scripts/setup.sh`` installs. The last test compares the running environment with the lock,
so that a venv which drifted from it (a package upgraded by hand, a lock changed without a
re-install) is named instead of testing other versions than CI's. No network.
"""

from __future__ import annotations

import re
import tomllib
from importlib import metadata
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[2]
LOCK = ROOT / "constraints.txt"
PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s;#]+)\s*$")
# In the lock for pip's isolated build environment only (a venv may hold another one, or none).
BUILD_ONLY = {"setuptools"}


def pyproject() -> dict:
    with open(ROOT / "pyproject.toml", "rb") as f:
        return tomllib.load(f)


def lock() -> dict[str, Version]:
    """Each pin of the lock by canonical name; any other line than a comment or a pin fails."""
    pins: dict[str, Version] = {}
    for number, line in enumerate(LOCK.read_text().splitlines(), 1):
        if not line.strip() or line.startswith("#"):
            continue
        match = PIN.match(line)
        assert match, f"constraints.txt:{number}: not a `name==version` pin: {line!r}"
        name = canonicalize_name(match[1])
        assert name not in pins, f"constraints.txt:{number}: {name} pinned twice"
        pins[name] = Version(match[2])
    return pins


def requirements() -> list[Requirement]:
    """The requirements the lock is made from: dependencies, the test extra, the build backend."""
    data = pyproject()
    names = [*data["project"]["dependencies"], *data["project"]["optional-dependencies"]["test"],
             *data["build-system"]["requires"]]
    return [Requirement(r) for r in names]


def test_lock_names_no_local_path_index_or_option() -> None:
    pins = lock()  # every line but the comments is a `name==version` pin: no option, no URL
    text = LOCK.read_text()
    for bad in ("file:", "://", "/opt/", ".whl"):
        assert bad not in text, bad
    assert "packaging" in pins  # this test's own parser is locked too (pytest requires it)


@pytest.mark.parametrize("requirement", requirements(), ids=str)
def test_every_requirement_is_pinned_inside_its_range(requirement: Requirement) -> None:
    pins = lock()
    name = canonicalize_name(requirement.name)
    assert name in pins, f"{requirement} is not in constraints.txt: run `bash scripts/lock.sh`"
    assert requirement.specifier.contains(pins[name], prereleases=True), (
        f"constraints.txt pins {name}=={pins[name]}, outside pyproject's {requirement}:"
        " run `bash scripts/lock.sh`")


def test_installed_versions_are_the_locks() -> None:
    drifted = []
    for name, version in sorted(lock().items()):
        if name in BUILD_ONLY:
            continue
        try:
            installed = Version(metadata.version(name))
        except metadata.PackageNotFoundError:
            drifted.append(f"{name}: locked {version}, not installed")
            continue
        if installed != version:
            drifted.append(f"{name}: locked {version}, installed {installed}")
    assert not drifted, ("the environment differs from constraints.txt (`bash scripts/setup.sh`"
                         " installs the lock):\n  " + "\n  ".join(drifted))
