#!/usr/bin/env bash
# Headless Chromium (Debian's package): the browser tests/app/test_report_browser.py opens the HTML
# report in, as a reader would.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/apt.sh
if command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1; then
    echo "chromium already installed: $(command -v chromium || command -v chromium-browser)"
    exit 0
fi
if ! apt_available; then
    echo "Chromium is not installed and this is not a Debian/Ubuntu system: install Chromium and put" \
         "chromium on PATH (tests/app/test_report_browser.py fails without it)" >&2
    exit 0
fi
if ! apt_sudo >/dev/null; then
    echo "Chromium is not installed and this is not root without sudo: as root run" \
         "apt-get install chromium (tests/app/test_report_browser.py fails without it)" >&2
    exit 0
fi
echo "Installing Chromium (chromium) for the HTML report test..." >&2
apt_install chromium
