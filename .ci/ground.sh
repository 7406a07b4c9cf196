#!/usr/bin/env bash
# The ground decoder (ground/, Python): installed into a virtual environment under target/
# from PyPI (crc32c, cobs, pytest, matplotlib, pyserial), then its tests against captures that the
# real sim-host writes (ground/tests/conftest.py). On a fresh Debian machine, as root, it
# installs python3-venv and python3-pip first. About a minute once sim-host is built.
#   bash .ci/ground.sh
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/ground-venv
make_venv() { rm -rf "$venv"; python3 -m venv "$venv" >/dev/null 2>&1 && "$venv/bin/python" -m pip --version >/dev/null 2>&1; }
if ! "$venv/bin/python" -m pip --version >/dev/null 2>&1 && ! make_venv; then
  # No python3, or Debian's python3 without venv/ensurepip (python3-venv).
  if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3 python3-venv python3-pip >/dev/null
    make_venv
  else
    echo "ground.sh: needs python3 with venv (Debian: apt-get install python3-venv python3-pip)" >&2
    exit 1
  fi
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip
# Not editable: the tests run against the installed package (its wheel carries dsr.toml).
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "./ground[test,plot,serial]"
rm -rf ground/build ground/src/*.egg-info
# $DSR_SIM_HOST, else the release binary of the README's main command (built if missing).
if [ -z "${DSR_SIM_HOST:-}" ]; then
  [ -x target/release/sim-host ] || cargo build --release -p sim-host --bin sim-host
  DSR_SIM_HOST="$PWD/target/release/sim-host"
fi
DSR_SIM_HOST="$DSR_SIM_HOST" "$venv/bin/python" -m pytest -q ground/tests
