#!/usr/bin/env bash
# Create .venv (rebuilding a broken or half-made one), install RoboTol with its test tools into
# it at exactly the versions of constraints.txt (the lock, scripts/lock.sh), and the system
# libraries Qt needs (scripts/system-packages.sh).
#
#   PYTHON=python3.12 bash scripts/setup.sh    another interpreter (3.11 or newer)
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
VENV=.venv
building=$VENV/.robotol-incomplete   # exists while the venv is being made
stamp=$VENV/.robotol-installed      # the last `pip install -e .[test]` that finished
LOCK=constraints.txt                 # exact versions of everything installed (scripts/lock.sh)

if ! command -v "$PYTHON" >/dev/null 2>&1; then
  echo "setup: $PYTHON not found; install Python 3.11 or newer (Debian/Ubuntu: sudo apt-get install python3 python3-venv)" >&2
  exit 1
fi
if ! "$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
  echo "setup: RoboTol needs Python 3.11 or newer; $PYTHON is $("$PYTHON" -V 2>&1). Set PYTHON=python3.11 (or newer)" >&2
  exit 1
fi
pyver=$("$PYTHON" -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')

venv_works() {
  [ -x "$VENV/bin/python" ] && [ ! -e "$building" ] && "$VENV/bin/python" -m pip --version >/dev/null 2>&1
}

if [ -e "$VENV" ] && ! venv_works; then
  echo "setup: $VENV is broken or half-made (no working python or pip in it); rebuilding it"
  rm -rf "$VENV"
fi
if [ ! -e "$VENV" ]; then
  if ! "$PYTHON" -c 'import ensurepip, venv' >/dev/null 2>&1; then
    echo "setup: $PYTHON cannot make a virtual environment with pip (its venv/ensurepip part is missing)." >&2
    echo "       Debian/Ubuntu: sudo apt-get install python3-venv   (or python$pyver-venv)" >&2
    exit 1
  fi
  echo "setup: creating $VENV with $PYTHON ($pyver)"
  mkdir -p "$VENV"
  touch "$building"
  if ! "$PYTHON" -m venv "$VENV" || ! "$VENV/bin/python" -m pip --version >/dev/null 2>&1; then
    rm -rf "$VENV"
    echo "setup: '$PYTHON -m venv' could not make a virtual environment with pip." >&2
    echo "       Debian/Ubuntu: sudo apt-get install python3-venv   (or python$pyver-venv), then run this again" >&2
    exit 1
  fi
  rm -f "$building" "$stamp"
fi

# Reinstall only when pyproject.toml or the lock changed since the last install that finished.
# First pip itself at the locked version (it knows --build-constraint), then RoboTol with -c:
# every package at the lock's version, and the build backend (setuptools, in pip's isolated
# build environment) pinned by the same file.
#
# The install is setuptools' strict editable mode: build/__editable__.*/robotol/ links every
# file of the packages, which gives mypy (and any tool) the installed layout robotol.core and
# robotol.app. A file added or removed appears only after a reinstall, so the set of package
# files is remembered beside the stamp and a change of it relinks them (no downloads, seconds).
editable=(--config-settings editable_mode=strict)
files_now=$( { find core app resources docs -type f \( -name '*.py' -o -name '*.json' -o -name '*.md' \
  -o -name '*.txt' -o -name '*.png' -o -name '*.svg' -o -name 'py.typed' \) -not -path '*/__pycache__/*' \
  2>/dev/null | LC_ALL=C sort || true; } | cksum)
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ] || [ "$LOCK" -nt "$stamp" ]; then
  echo "setup: installing RoboTol and its test tools into $VENV at the versions of $LOCK (pip's progress follows)"
  "$VENV/bin/python" -m pip install -c "$LOCK" pip
  # pip would compile every module to bytecode on one core (24 s here); compileall does it on
  # all of them, leaving out the packages' own test folders, which nothing here imports. Like
  # pip, it goes on past files that are not Python (PySide6 ships templates named *.py).
  "$VENV/bin/python" -m pip install --no-compile -c "$LOCK" --build-constraint "$LOCK" "${editable[@]}" \
    -e '.[test]'
  echo "setup: compiling the installed packages to bytecode"
  "$VENV/bin/python" -m compileall -q -j 0 -x '/tests?/' \
    "$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')" >/dev/null 2>&1 || true
  echo "$files_now" > "$stamp"
elif [ "$(cat "$stamp")" != "$files_now" ]; then
  echo "setup: modules were added or removed since the last install; relinking RoboTol into $VENV"
  if ! relinked=$("$VENV/bin/python" -m pip install -q -c "$LOCK" --build-constraint "$LOCK" --no-deps \
      "${editable[@]}" -e . 2>&1); then
    echo "$relinked" >&2
    exit 1
  fi
  echo "$files_now" > "$stamp"
fi

# Qt's system libraries: installed on Debian/Ubuntu when missing, named elsewhere. The headless
# commands work without them, so a failure here is reported, not fatal.
bash scripts/system-packages.sh || echo "setup: the system libraries could not be installed (see above);" \
  "the GUI and the Qt tests need them, robotol --headless does not" >&2
