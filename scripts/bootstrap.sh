#!/usr/bin/env bash
# Creates .venv and installs vsikit with its dev tools. On a fresh Debian machine as root it
# first installs what is missing (python3 >= 3.11 with venv and pip) from Debian's packages.
set -euo pipefail
PYTHON="${PYTHON:-python3}"
VENV="${VENV:-.venv}"

have_python() {
  command -v "$PYTHON" >/dev/null 2>&1 &&
    "$PYTHON" -c 'import sys, venv, ensurepip; sys.exit(sys.version_info < (3, 11))' 2>/dev/null
}

if ! have_python; then
  if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
    echo "vsikit: installing python3, python3-venv and python3-pip from Debian's packages..."
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends python3 python3-venv python3-pip
  else
    echo "vsikit needs Python >= 3.11 with the venv module; install it (e.g. apt-get install" \
         "python3 python3-venv) and run make again" >&2
    exit 1
  fi
fi

if [ ! -x "$VENV/bin/python" ]; then
  "$PYTHON" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --quiet --upgrade pip
"$VENV/bin/python" -m pip install --quiet -e '.[dev]'
touch "$VENV/.installed"
