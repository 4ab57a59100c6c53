#!/usr/bin/env bash
# Set up, then run the whole test suite offscreen, the layering contracts and the linter.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# LibreOffice is the second spreadsheet reader the Excel tests open workbooks with.
bash scripts/install_libreoffice.sh >/dev/null
# Headless Chromium opens the HTML report as a reader's browser would.
bash scripts/install_chromium.sh >/dev/null
export QT_QPA_PLATFORM=offscreen
# The suite starts hundreds of Python processes (the workers, CLI and kill-test children, the
# packaging checks): where the environment forbids bytecode caches (PYTHONDONTWRITEBYTECODE, set
# in many container images), each would compile RoboTol's modules again. Caches go to build/ and
# the test folders, which git ignores.
unset PYTHONDONTWRITEBYTECODE
echo "== lint and docstrings (ruff) and layering contracts (import-linter)"
.venv/bin/ruff check .
.venv/bin/lint-imports
echo "== types of core (strict) and app (mypy)"
# One worker process per core (a fresh clone has no cache: 31 -> 20 s here with two).
.venv/bin/mypy --num-workers auto
echo "== core and CLI tests with Qt made unimportable (neither may need it)"
# Spread over the machine's cores (pytest-xdist; ROBOTOL_TEST_WORKERS=0 runs them in this process);
# a module marked xdist_group (an expensive shared fixture: LibreOffice, the wheel) stays on one worker.
workers=(-n "${ROBOTOL_TEST_WORKERS:-auto}" --dist loadgroup)
PYTHONPATH=scripts/noqt .venv/bin/python -m pytest -q "${workers[@]}" -c scripts/noqt/pytest.ini \
  --rootdir . tests/core tests/cli "$@"
echo "== the GUI, the papers' tables and packaging"
# Each worker is its own offscreen Qt process; QSettings and autosaves go to each test's folder.
.venv/bin/python -m pytest -q "${workers[@]}" tests/app tests/paper tests/packaging "$@"
