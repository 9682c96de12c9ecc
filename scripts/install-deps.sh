#!/usr/bin/env bash
# Installs every Debian package mpmplan needs to build, test and plot. Idempotent; run as root.
set -euo pipefail
PACKAGES=(
  build-essential cmake pkg-config
  libeigen3-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  liblbfgspp-dev coinor-libipopt-dev libnlopt-cxx-dev
  python3 python3-dev python3-numpy python3-matplotlib python3-pytest pybind11-dev
  chromium libjs-three
  libfuzzylite-dev python3-distributed
  clang libclang-rt-14-dev clang-tidy clang-format
)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq "${missing[@]}"
fi
