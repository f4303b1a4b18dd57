#!/usr/bin/env bash
# Installs everything quadbench needs from Debian 12's apt repositories.
# Used by the README's quick start and by .ci/run; safe to run repeatedly.
set -euo pipefail
packages=(
  build-essential cmake git pkg-config
  libsundials-dev libeigen3-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  python3-matplotlib python3-numpy python3-scipy
  libboost-dev libgsl-dev
  libopenmpi-dev openmpi-bin
  clang-14 libfuzzer-14-dev libclang-rt-14-dev
  pybind11-dev python3-pybind11 python3-dev python3-pytest python3-pandas
  ccache ninja-build
)
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${packages[@]}"
