#!/usr/bin/env bash
# Set up, then run the whole test suite offscreen, the layering contracts and the linter.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# LibreOffice is the second spreadsheet reader the Excel tests open workbooks with.
if ! command -v soffice >/dev/null 2>&1; then
  echo "Installing LibreOffice (libreoffice-calc-nogui) for the Excel compatibility tests..."
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq libreoffice-calc-nogui >/dev/null
fi
export QT_QPA_PLATFORM=offscreen
echo "== lint (ruff) and layering contracts (import-linter)"
.venv/bin/ruff check .
.venv/bin/lint-imports
echo "== core tests with Qt made unimportable (core must not need it)"
PYTHONPATH=scripts/noqt .venv/bin/python -m pytest -q -c scripts/noqt/pytest.ini --rootdir . tests/core
echo "== the whole suite"
.venv/bin/python -m pytest -q "$@"
