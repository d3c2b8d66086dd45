#!/usr/bin/env bash
# Installs every Debian package etsdre needs, then configures and builds it.
# Usage: scripts/setup.sh [--no-build] [BUILD_DIR]   (default build dir: build)
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake pkg-config gfortran
  libeigen3-dev liblapack-dev libblas-dev liblapacke-dev
  coinor-libipopt-dev libnlopt-dev libnlopt-cxx-dev
  libceres-dev libsuitesparse-dev libgoogle-glog-dev libgflags-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
  gnuplot-nox
  libslicot-dev
)

build=1
dir=build
for a in "$@"; do
  case "$a" in
    --no-build) build=0 ;;
    *) dir="$a" ;;
  esac
done

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "setup: all Debian packages present"
fi

if [ "$build" -eq 1 ]; then
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=Release
  cmake --build "$dir" -j "$(nproc)"
fi
