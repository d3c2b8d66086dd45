#!/usr/bin/env bash
# Builds the libraries, the command line, the test programs and the libFuzzer harnesses with
# AddressSanitizer and UndefinedBehaviorSanitizer (clang 14, -O1; libFuzzer's coverage on the
# harnesses and the readers they drive) and runs the test suite on them through ctest. Any report
# (memory error, leak, undefined behaviour) ends the program with a non-zero exit, so the test
# that made it fails. The test programs' own files (tests/*_test.cc) are compiled plain and linked
# with the sanitizers' runtime: the libraries and the command line are checked, the test code is
# not; SANITIZE_TESTS=ON instruments the test files too (about twice their compile time).
# clang 14 and its runtimes come from `scripts/setup.sh --no-build --sanitizers`, which this
# script runs first. Tests left out: docs/architecture.md, "Sanitizers and fuzzing".
# Usage: scripts/sanitize.sh [--all | --ci] [BUILD_DIR] [ctest arguments...]
#   (default BUILD_DIR: build-sanitize; with --ci: build-sanitize-ci)
# Without --all, of the command-line scripts only those that feed bad and hostile input run; the
# others mostly rerun library code the GoogleTest suites cover. --ci is the CI stage (.ci/run):
# it builds the four fuzz harnesses and the libraries under them (models, scenario instrumented;
# riccati, control, simulation plain) and runs each for FUZZ_SECONDS (default 30), two at a time. The
# test programs are not built there: they link every library and their sanitized build and run
# do not fit CI's 25 minutes (the measured CPU seconds: docs/architecture.md).
set -euo pipefail
cd "$(dirname "$0")/.."
# Never here: the byte comparison with the Release goldens (-O1 need not reproduce them) and the
# two tests that build outside projects against the libraries (they would need the runtime too).
exclude='golden|install_consumer|plugin'
slow='|simulate_cli|tune_cli|roa_cli|plots_cli|progress_cli|batch_engines|suite_names'
mode=default
# CI's stage instruments the readers the harnesses drive; the numerical libraries under them are
# compiled plain (-O1), which more than halves their build (docs/architecture.md).
except=""
dir=build-sanitize
case "${1:-}" in
  --all) mode=all; slow=''; shift ;;
  --ci) mode=ci; except="riccati;control;simulation"; dir=build-sanitize-ci; shift ;;
esac
if [ $# -gt 0 ] && [ "${1#-}" = "$1" ]; then
  dir=$1
  shift
fi

scripts/setup.sh --no-build --sanitizers
# Also in force while building: gtest_discover_tests runs every test program to list its tests.
export ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:abort_on_error=0
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
# Leaks of third-party libraries at load time, each documented in the file.
export LSAN_OPTIONS=suppressions=$PWD/tests/lsan_suppressions.txt:print_suppressions=0
if command -v llvm-symbolizer-14 >/dev/null; then
  export ASAN_SYMBOLIZER_PATH=$(command -v llvm-symbolizer-14)
fi

flags="-O1 -gline-tables-only -DNDEBUG"
cmake -S . -B "$dir" -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14 \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=$flags" \
  "-DCMAKE_C_FLAGS_RELWITHDEBINFO=$flags" -DETSDRE_SANITIZE=address,undefined \
  "-DETSDRE_SANITIZE_EXCEPT=$except" "-DETSDRE_SANITIZE_TESTS=${SANITIZE_TESTS:-OFF}" \
  -DETSDRE_BUILD_FUZZERS=ON -DETSDRE_BUILD_BENCHMARKS=OFF \
  -DETSDRE_PYTHON=OFF
fuzzers=(scenario_fuzz set_override_fuzz care_json_fuzz plugin_descriptor_fuzz)
if [ "$mode" = ci ]; then
  cmake --build "$dir" -j "$(nproc)" --target "${fuzzers[@]}"
  # One harness per core; tests/fuzz/run.sh exits 1 on any finding.
  export FUZZ_TIMEOUT=${FUZZ_TIMEOUT:-60}
  status=0
  for pair in "${fuzzers[0]} ${fuzzers[1]}" "${fuzzers[2]} ${fuzzers[3]}"; do
    pids=()
    for h in $pair; do
      bash tests/fuzz/run.sh . "$dir" "${FUZZ_SECONDS:-30}" "$h" &
      pids+=($!)
    done
    for p in "${pids[@]}"; do wait "$p" || status=1; done
  done
  exit $status
else
  cmake --build "$dir" -j "$(nproc)"
  ctest --test-dir "$dir" --output-on-failure -j "$(nproc)" -E "^script\.($exclude$slow)\$" "$@"
fi
