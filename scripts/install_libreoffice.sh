#!/usr/bin/env bash
# LibreOffice Calc without a GUI: the second spreadsheet program tests/core/test_libreoffice.py needs.
set -euo pipefail
if command -v soffice >/dev/null 2>&1; then
    echo "soffice already installed: $(command -v soffice)"
    exit 0
fi
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
echo "Installing LibreOffice (libreoffice-calc-nogui) for the Excel compatibility tests..." >&2
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq libreoffice-calc-nogui
