#!/usr/bin/env bash
# Builds the libraries, the command line and the test programs with AddressSanitizer and
# UndefinedBehaviorSanitizer (gcc, -O1) and runs the test suite on them through ctest. Any report
# (memory error, leak, undefined behaviour) ends the program with a non-zero exit, so the test
# that made it fails. The Debian packages come from scripts/setup.sh (run it first on a fresh
# machine). Tests left out here: docs/architecture.md, "Sanitizers and fuzzing".
# Usage: scripts/sanitize.sh [--all] [BUILD_DIR] [ctest arguments...]   (default: build-sanitize)
# Without --all, of the command-line scripts only those that feed bad and hostile input run; the
# others mostly rerun library code the GoogleTest suites cover, and CI leaves them out for time.
set -euo pipefail
cd "$(dirname "$0")/.."
# Never here: the byte comparison with the Release goldens (-O1 need not reproduce them) and the
# two tests that build outside projects against the libraries (they would need the runtime too).
exclude='golden|install_consumer|plugin'
slow='|simulate_cli|tune_cli|roa_cli|plots_cli|progress_cli|batch_engines|suite_names'
if [ "${1:-}" = --all ]; then
  slow=''
  shift
fi
dir=build-sanitize
if [ $# -gt 0 ] && [ "${1#-}" = "$1" ]; then
  dir=$1
  shift
fi

# Also in force while building: gtest_discover_tests runs every test program to list its tests.
export ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:abort_on_error=0
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
# Leaks of third-party libraries at load time, each documented in the file.
export LSAN_OPTIONS=suppressions=$PWD/tests/lsan_suppressions.txt:print_suppressions=0

cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
  -DETSDRE_SANITIZE=address,undefined -DETSDRE_BUILD_BENCHMARKS=OFF -DETSDRE_PYTHON=OFF
cmake --build "$dir" -j "$(nproc)"
ctest --test-dir "$dir" --output-on-failure -j "$(nproc)" -E "^script\.($exclude$slow)\$" "$@"
