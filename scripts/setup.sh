#!/usr/bin/env bash
# Idempotent set-up: the system library open3d needs, a virtual environment, the package.
# Usage: scripts/setup.sh [VENV_DIR]   (default .venv). Safe to run again: it re-installs
# only when pyproject.toml changed since the last successful install.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${1:-.venv}"
PYTHON="${PYTHON:-}"
if [ -z "$PYTHON" ]; then
  for cand in python3.11 python3; do
    if command -v "$cand" >/dev/null 2>&1; then PYTHON="$cand"; break; fi
  done
fi
[ -n "$PYTHON" ] || { echo "setup: no python3 found (Python 3.11 or newer is required)" >&2; exit 2; }

# open3d loads libusb-1.0 at import time; install it from Debian's packages when missing.
if ! ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0'; then
  if command -v apt-get >/dev/null 2>&1; then
    SUDO=""; [ "$(id -u)" = 0 ] || SUDO="sudo"
    echo "setup: installing libusb-1.0-0 (needed by open3d)" >&2
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq libusb-1.0-0 >/dev/null
  else
    echo "setup: warning: libusb-1.0 is missing and apt-get is not available; open3d may not import" >&2
  fi
fi

STAMP="$VENV/.graspsense-installed"
HASH=$(sha256sum pyproject.toml | cut -d' ' -f1)
if [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$HASH" ] && [ -x "$VENV/bin/graspsense" ]; then
  exit 0
fi
[ -x "$VENV/bin/python" ] || "$PYTHON" -m venv "$VENV"
"$VENV/bin/python" -m pip install -q --upgrade pip >/dev/null
"$VENV/bin/python" -m pip install -q -e ".[test]"
echo "$HASH" > "$STAMP"
