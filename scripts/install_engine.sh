#!/usr/bin/env bash
# Installs the DEM engine (LIGGGHTS-PUBLIC, Debian package `liggghts`, with OpenMPI) when it is missing.
set -u
if command -v liggghts >/dev/null 2>&1 && command -v mpirun >/dev/null 2>&1; then
  exit 0
fi
if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
  echo "vsikit: installing the DEM engine (Debian package liggghts)..."
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq && apt-get install -y -qq --no-install-recommends liggghts openmpi-bin
  exit $?
fi
cat >&2 <<'MSG'
vsikit: the DEM engine LIGGGHTS-PUBLIC is not installed, and this script can only install it
as root on Debian/Ubuntu. Install it yourself, e.g. `sudo apt-get install liggghts openmpi-bin`,
or build LIGGGHTS-PUBLIC 3.8 from source and put `liggghts` and `mpirun` on PATH.
The rest of vsikit works without it; DEM commands and tests will say that the engine is missing.
MSG
exit 0
