#!/usr/bin/env bash
# Installs the Debian 12 packages smasim builds and runs with (ARCHITECTURE.md,
# "Libraries"). Idempotent: packages already present are skipped, and
# `apt-get update` runs at most once, only when something is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libsundials-dev libeigen3-dev libboost-dev libhdf5-dev hdf5-tools
  libtoml11-dev libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev
  libceres-dev libssl-dev libmatio-dev
  libopenmpi-dev openmpi-bin
  python3-matplotlib python3-h5py python3-numpy
  python3-dev pybind11-dev python3-pytest
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then sudo=sudo; else sudo=; fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -q
$sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
