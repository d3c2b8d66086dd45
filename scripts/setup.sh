#!/usr/bin/env bash
# Installs every Debian package etsdre needs, then configures and builds it.
# Usage: scripts/setup.sh [--no-build] [--sanitizers] [BUILD_DIR]   (default build dir: build)
# Environment: ETSDRE_BUILD_BENCHMARKS=OFF builds without the Google Benchmark programs;
# ETSDRE_TESTS_PCH=ON with the test programs' precompiled header (CI's .ci/run; docs/architecture.md).
# A new build directory gets the Ninja generator (ninja-build), which compiles a target's files
# while the libraries it links are still being built.
# --sanitizers adds clang 14 and its runtimes (AddressSanitizer, UndefinedBehaviorSanitizer,
# libFuzzer; llvm-14 for llvm-symbolizer) for scripts/sanitize.sh.
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  build-essential cmake ninja-build pkg-config gfortran
  libeigen3-dev liblapack-dev libblas-dev liblapacke-dev
  coinor-libipopt-dev libnlopt-dev libnlopt-cxx-dev
  libceres-dev libsuitesparse-dev libgoogle-glog-dev libgflags-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
  gnuplot-nox
  libslicot-dev
  libboost-dev
  python3-dev python3-numpy pybind11-dev python3-pytest python3-scipy python3-matplotlib
  libginac-dev
  libopenmpi-dev openmpi-bin
)

build=1
dir=build
for a in "$@"; do
  case "$a" in
    --no-build) build=0 ;;
    --sanitizers) PACKAGES+=(clang-14 libclang-rt-14-dev llvm-14) ;;
    *) dir="$a" ;;
  esac
done

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "setup: all Debian packages present"
fi

# Debian's Ceres pulls in ATLAS, whose BLAS/LAPACK take precedence through update-alternatives
# and gave results that depend on how many threads run simulations side by side (one Monte Carlo
# run out of 100 differed between 1 and 2 threads). Select the reference BLAS and LAPACK, which are
# deterministic (tests/monte_carlo_test.cc, monte_carlo.DeterministicAcrossThreadCounts*).
multiarch=$(gcc -print-multiarch 2>/dev/null || echo x86_64-linux-gnu)
for pair in blas:libblas.so.3 lapack:liblapack.so.3; do
  libdir=${pair%%:*}; lib=${pair#*:}
  alt=$lib-$multiarch
  target=/usr/lib/$multiarch/$libdir/$lib
  if [ -e "$target" ] && update-alternatives --query "$alt" >/dev/null 2>&1; then
    if [ "$(readlink -f "/etc/alternatives/$alt")" != "$(readlink -f "$target")" ]; then
      echo "setup: selecting the reference $lib ($target)"
      $SUDO update-alternatives --set "$alt" "$target"
    fi
  fi
done

if [ "$build" -eq 1 ]; then
  # ETSDRE_BUILD_BENCHMARKS=OFF (CI's .ci/run) leaves out the benchmark programs, which no test runs.
  generator=()
  if [ ! -f "$dir/CMakeCache.txt" ] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
  cmake -S . -B "$dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
    "-DETSDRE_BUILD_BENCHMARKS=${ETSDRE_BUILD_BENCHMARKS:-ON}" "-DETSDRE_TESTS_PCH=${ETSDRE_TESTS_PCH:-OFF}"
  cmake --build "$dir" -j "$(nproc)"
fi
