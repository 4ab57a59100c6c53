#!/usr/bin/env bash
# LibreOffice Calc without a GUI: the second spreadsheet program tests/core/test_libreoffice.py needs.
set -euo pipefail
if command -v soffice >/dev/null 2>&1; then
    echo "soffice already installed: $(command -v soffice)"
    exit 0
fi
apt-get update
DEBIAN_FRONTEND=noninteractive apt-get install -y libreoffice-calc-nogui
