#!/usr/bin/env bash
# Set up, then open RoboTol on the bundled robot A sample. Without a display
# (or with --headless) it prints the sample's exact check report instead.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
if [ $# -eq 0 ]; then set -- sample:robot-a; fi
exec .venv/bin/robotol "$@"
