#!/usr/bin/env bash
# Builds the libraries, the command line and the test programs with AddressSanitizer and
# UndefinedBehaviorSanitizer (gcc, -O1) and runs the test suite on them through ctest. Any report
# (memory error, leak, undefined behaviour) ends the program with a non-zero exit, so the test
# that made it fails. The Debian packages come from scripts/setup.sh (run it first on a fresh
# machine). Tests left out here: docs/architecture.md, "Sanitizers and fuzzing".
# Usage: scripts/sanitize.sh [BUILD_DIR] [ctest arguments...]   (default build dir: build-sanitize)
set -euo pipefail
cd "$(dirname "$0")/.."
dir=build-sanitize
if [ $# -gt 0 ] && [ "${1#-}" = "$1" ]; then
  dir=$1
  shift
fi

# Also in force while building: gtest_discover_tests runs every test program to list its tests.
export ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:abort_on_error=0
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1

cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
  -DETSDRE_SANITIZE=address,undefined -DETSDRE_BUILD_BENCHMARKS=OFF -DETSDRE_PYTHON=OFF
cmake --build "$dir" -j "$(nproc)"
# Left out: the byte-for-byte comparison with the Release goldens (script.golden) and the two
# tests that build outside projects against the installed or built libraries (which would need
# the sanitizer runtime too).
ctest --test-dir "$dir" --output-on-failure -j "$(nproc)" \
  -E '^script\.(golden|install_consumer|plugin)$' "$@"
