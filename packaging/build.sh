#!/usr/bin/env bash
# Build the one-folder RoboTol app (dist/robotol/robotol) from a clean venv, then smoke-test it.
#
#   packaging/build.sh            # venv in build/pyinstaller-venv, output in dist/robotol
#   PYTHON=python3.11 packaging/build.sh
#
# Everything comes from PyPI: the project itself (pip install .) and PyInstaller.
# The smoke test runs the frozen binary with --version, --headless (the check
# report of sample:robot-a) and `check sample:robot-a --json`; each must exit 0.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
PYTHON=${PYTHON:-python3}
VENV=build/pyinstaller-venv
PYINSTALLER_VERSION=${PYINSTALLER_VERSION:->=6.10}

echo "== clean venv $VENV"
rm -rf "$VENV"
"$PYTHON" -m venv "$VENV"
"$VENV/bin/python" -m pip install --quiet --upgrade pip
echo "== install robotol and pyinstaller$PYINSTALLER_VERSION"
# A non-editable install, so the frozen app carries robotol's metadata (its version).
"$VENV/bin/python" -m pip install --quiet . "pyinstaller$PYINSTALLER_VERSION"
rm -rf build/lib build/bdist.*  # setuptools' leftovers of `pip install .`

echo "== pyinstaller"
rm -rf dist/robotol build/robotol
"$VENV/bin/pyinstaller" --noconfirm --clean --log-level WARN \
  --distpath dist --workpath build/pyinstaller-work packaging/robotol.spec

BIN=dist/robotol/robotol
echo "== smoke test $BIN ($(du -sh dist/robotol | cut -f1) in dist/robotol)"
# No display: the frozen app must not need one for the headless paths.
export QT_QPA_PLATFORM=offscreen
cd /tmp  # run from elsewhere, so nothing resolves against the source tree
"$ROOT/$BIN" --version
"$ROOT/$BIN" samples
"$ROOT/$BIN" --headless
"$ROOT/$BIN" check sample:robot-a --json > /tmp/robotol-smoke-check.json
"$ROOT/$VENV/bin/python" - /tmp/robotol-smoke-check.json <<'PY'
import json
import sys

doc = json.load(open(sys.argv[1]))
assert doc["passed"] is True and len(doc["poses"]) == 10, doc
print(f"check --json: passed={doc['passed']}, {len(doc['poses'])} poses, "
      f"max distance {doc['max_distance']:.6f} mm")
PY
echo "== ok: $BIN"
