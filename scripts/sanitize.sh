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
# Usage: scripts/sanitize.sh [--all | --ci | --ci-fuzz] [BUILD_DIR] [ctest arguments...]
#   (default BUILD_DIR: build-sanitize; with --ci: build-sanitize-ci)
#        scripts/sanitize.sh --thread [BUILD_DIR]: the ThreadSanitizer audit, scripts/tsan.sh
#   (default BUILD_DIR: build-tsan)
# Without --all, of the command-line scripts only those that feed bad and hostile input run; the
# others mostly rerun library code the GoogleTest suites cover.
# --ci is CI's stage (.ci/run), after scripts/test.sh: it builds the library modules and the four
# fuzz harnesses sanitized (clang 14, SANITIZE_OPT, default -O2; with the precompiled headers of
# ETSDRE_PCH unless SANITIZE_PCH=OFF; Ninja when installed), except riccati, control and roa, which it takes from
# the Release build (RELEASE_DIR, default build; ETSDRE_IMPORT_MODULES), and no test programs and
# no command line of its own. It then runs the Release build's GoogleTest programs on those
# libraries (LD_LIBRARY_PATH, the sanitizers' runtime in LD_PRELOAD), every case but the two
# programs that replace malloc; links the Release build's command-line objects with the
# sanitizers' runtime against them and runs the hostile-input scripts on it; then each harness for
# FUZZ_SECONDS (default 30), two at a time.
# What that checks and what it leaves out, with the CPU seconds: docs/architecture.md.
# --ci-fuzz is --ci's fallback when CI's first stage ran long: the harnesses and the modules they
# link only, then the fuzzing.
# ETSDRE_CI_END (epoch seconds, set by .ci/run from CI's budget): --ci and --ci-fuzz end by then.
# A GoogleTest program is started only while ETSDRE_CI_RESERVE seconds (default 150: the
# hostile-input scripts, the fuzzing and one program's run) remain; the programs not started are
# listed as NOT RUN; the hostile scripts run if 60 s remain, and each harness fuzzes for at most
# half of what is left (at least 5 s, or not at all). Unset: everything runs.
set -euo pipefail
cd "$(dirname "$0")/.."
# Never here: the byte comparison with the Release goldens (-O1 need not reproduce them) and the
# two tests that build outside projects against the libraries (they would need the runtime too).
exclude='golden|install_consumer|plugin'
slow='|simulate_cli|tune_cli|roa_cli|plots_cli|progress_cli|batch_engines|suite_names'
# The scripts that feed bad and hostile input (the default set, and CI's).
hostile=(hostile_input hostile_plots care_cli outputs_cli hold_bound_cli)
mode=default
fuzz_only=0
dir=build-sanitize
case "${1:-}" in
  --all) mode=all; slow=''; shift ;;
  --ci) mode=ci; dir=build-sanitize-ci; shift ;;
  --ci-fuzz) mode=ci; fuzz_only=1; dir=build-sanitize-ci; shift ;;
  --thread) shift; exec scripts/tsan.sh "$@" ;;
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
fuzzers=(scenario_fuzz set_override_fuzz care_json_fuzz plugin_descriptor_fuzz)
ci_end=${ETSDRE_CI_END:-0}
# Seconds left before ETSDRE_CI_END (a large number when it is unset).
left() { if [ "$ci_end" -gt 0 ]; then echo $((ci_end - $(date +%s))); else echo 1000000; fi; }

if [ "$mode" != ci ]; then
  flags="-O1 -gline-tables-only -DNDEBUG"
  cmake -S . -B "$dir" -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14 \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=$flags" \
    "-DCMAKE_C_FLAGS_RELWITHDEBINFO=$flags" -DETSDRE_SANITIZE=address,undefined \
    -DETSDRE_SANITIZE_EXCEPT= -DETSDRE_IMPORT_MODULES= \
    "-DETSDRE_SANITIZE_TESTS=${SANITIZE_TESTS:-OFF}" \
    -DETSDRE_BUILD_FUZZERS=ON -DETSDRE_BUILD_BENCHMARKS=OFF -DETSDRE_PYTHON=OFF
  cmake --build "$dir" -j "$(nproc)"
  if [ "$mode" = default ]; then
    ctest --test-dir "$dir" --output-on-failure -j "$(nproc)" \
      -E "^script\.($exclude$slow)\$" "$@"
  else
    ctest --test-dir "$dir" --output-on-failure -j "$(nproc)" -E "^script\.($exclude)\$" "$@"
  fi
  exit 0
fi

# ---- --ci ----
release=$(realpath "${RELEASE_DIR:-build}")
if [ ! -f "$release/CTestTestfile.cmake" ] || [ ! -x "$release/apps/etsdre" ]; then
  echo "sanitize.sh --ci: no Release build with its test programs in $release (scripts/test.sh makes it)" >&2
  exit 2
fi
# Instrumented here: every module but the numerical kernels riccati, control and roa, which come
# from the Release build (ETSDRE_IMPORT_MODULES): instrumented they cost about 460 CPU s more to
# compile, past CI's budget (docs/architecture.md, "Continuous integration").
imports=${SANITIZE_IMPORTS-riccati;control;roa}
flags="${SANITIZE_OPT:--O2} -gline-tables-only -DNDEBUG"
generator=()
if [ ! -f "$dir/CMakeCache.txt" ] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
cmake -S . -B "$dir" "${generator[@]}" -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14 \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=$flags" \
  "-DCMAKE_C_FLAGS_RELWITHDEBINFO=$flags" -DETSDRE_SANITIZE=address,undefined \
  -DETSDRE_SANITIZE_EXCEPT= "-DETSDRE_IMPORT_MODULES=$imports" "-DETSDRE_IMPORT_FROM=$release" \
  -DETSDRE_BUILD_FUZZERS=ON -DETSDRE_BUILD_TESTS=OFF -DETSDRE_BUILD_BENCHMARKS=OFF \
  -DETSDRE_PYTHON=OFF "-DETSDRE_PCH=${SANITIZE_PCH:-ON}"
modules=()
for m in models common riccati control simulation scenario tuning montecarlo roa paper; do
  case ";$imports;" in *";$m;"*) ;; *) modules+=("$m") ;; esac
done
san=$(realpath "$dir")
# An imported module's library must not linger here from an earlier configuration.
IFS=';' read -ra imported <<<"$imports"
for m in "${imported[@]}"; do find "$san" -name "libetsdre_$m.so" -delete; done
phase=$SECONDS
status=0
if [ "$fuzz_only" = 1 ]; then
  # --ci-fuzz: the harnesses and the modules they link only, then the fuzzing.
  cmake --build "$dir" -j "$(nproc)" --target "${fuzzers[@]}"
  echo "sanitize.sh --ci-fuzz: the build took $((SECONDS - phase)) s"
else
cmake --build "$dir" -j "$(nproc)" --target "${modules[@]/#/etsdre_}" "${fuzzers[@]}"
echo "sanitize.sh --ci: the build took $((SECONDS - phase)) s"
libpath=$san/models:$san/synthesis:$san/verify:$san/benchmarks/paper
runtime=$(clang++-14 -print-file-name=libclang_rt.asan-x86_64.so)
# The programs built from the Release build's objects take the instrumented libraries' data
# symbols (vtables, type_info) by copy relocation at the Release sizes, without the redzones
# AddressSanitizer adds after each global; registering those globals would poison their
# neighbours in the program. So those programs run without the global-buffer checks
# (report_globals=0); heap, stack, use-after-free, leak and UBSan checks stay on.
release_asan=$ASAN_OPTIONS:report_globals=0

# The Release test programs must load each instrumented module they use from here (their RUNPATH
# names the Release tree; LD_LIBRARY_PATH comes first).
for m in "${modules[@]}"; do
  lib=$(find "$san" -name "libetsdre_$m.so")
  nm -D --undefined-only "$lib" | grep ' __asan_init' >/dev/null ||
    { echo "sanitize.sh --ci: $lib is not built with AddressSanitizer" >&2; exit 1; }
done
for t in "$release"/tests/*_test; do
  loads=$(LD_LIBRARY_PATH=$libpath ldd "$t" | grep 'libetsdre_' || true)
  for m in "${modules[@]}"; do
    line=$(grep "libetsdre_$m.so " <<<"$loads" || true)
    [ -z "$line" ] || grep -q "=> $san/" <<<"$line" ||
      { echo "sanitize.sh --ci: $t loads $line, not the one in $san" >&2; exit 1; }
  done
done
# Each program once with all its cases (ctest would start one process per case, and itself
# under the runtime in LD_PRELOAD), as many at a time as there are cores, the longest first.
# riccati_alloc and model_no_alloc define malloc and operator new themselves (their allocation
# counters), which would take them from the sanitizers' allocator in a Release program.
echo "sanitize.sh --ci: the Release build's GoogleTest programs on the sanitized libraries"
phase=$SECONDS
programs=()
for t in $(ls -S "$release"/tests/*_test); do
  case $(basename "$t") in riccati_alloc_test | model_no_alloc_test) continue ;; esac
  programs+=("$t")
done
# The five cases that take over 20 s each here (202 s of the 349 s of all cases on a clean
# clone): they rerun the region-of-attraction pipeline (roa is a Release module here) over many
# trajectories and fits; scripts/sanitize.sh (the full tree) runs them.
declare -A ci_skip=(
  [roa_volume_test]=roa_volume.SampledVolumeOfTheUnitBallIsWithinItsStandardError:roa_volume.RunRoaReportsCertifiedAndSampledVolumesInThreeDimensions
  [roa_scenario_test]=roa_scenario.FitRoundsKeepTheLargestLevelAndItIsCertified:roa_scenario.BenchmarkQuadraticLevelsAreCertifiedWithinTheGap:roa_scenario.ShippedRoaScenariosGiveTheExpectedLevels
)
mkdir -p "$san/gtest"
rm -f "$san/gtest/"*.rc
not_run=()
for t in "${programs[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$(nproc)" ]; do wait -n || true; done
  n=$(basename "$t")
  if [ "$(left)" -lt "${ETSDRE_CI_RESERVE:-150}" ]; then not_run+=("$n"); continue; fi
  filter=()
  [ -z "${ci_skip[$n]:-}" ] || filter=("--gtest_filter=-${ci_skip[$n]}")
  (cd "$release/tests" && ASAN_OPTIONS=$release_asan LD_LIBRARY_PATH=$libpath \
     LD_PRELOAD=$runtime timeout 1800 "$t" "${filter[@]}" \
     >"$san/gtest/$n.log" 2>&1; echo $? >"$san/gtest/$n.rc") &
done
wait
for t in "${programs[@]}"; do
  n=$(basename "$t")
  [ -f "$san/gtest/$n.rc" ] || continue
  if [ "$(cat "$san/gtest/$n.rc")" = 0 ]; then
    echo "  passed: $n ($(grep -m1 -o '[0-9]* tests\? from [0-9]* test suites\? ran' "$san/gtest/$n.log"))"
  else
    echo "  FAILED: $n (log: $san/gtest/$n.log)"; tail -n 40 "$san/gtest/$n.log"; status=1
  fi
done

# The command line: the Release build's objects of apps/ linked with the sanitizers' runtime
# (as the test programs' files are in the default build: apps/ itself is not instrumented) on the
# sanitized libraries, so that gnuplot and the other programs it starts run without the runtime.
mkdir -p "$san/apps"
# The Release build's link line of apps/etsdre: Makefiles keep it in link.txt (paths relative to
# apps/), Ninja gives it as the last command for the target (paths relative to the build tree).
if [ -f "$release/apps/CMakeFiles/etsdre.dir/link.txt" ]; then
  read -ra link <"$release/apps/CMakeFiles/etsdre.dir/link.txt"
  link_dir=$release/apps
else
  read -ra link <<<"$(ninja -C "$release" -t commands apps/etsdre | tail -n 1)"
  link_dir=$release
fi
objs=() libs=()
seen_out=0
for ((i = 0; i < ${#link[@]}; i++)); do
  a=${link[i]}
  if [ "$a" = -o ]; then seen_out=1; i=$((i + 1)); continue; fi
  if [ $seen_out = 0 ]; then
    case $a in *.o) objs+=("$a") ;; esac
  else
    case $a in -Wl,-rpath,* | '&&' | :) ;; *) libs+=("$a") ;; esac
  fi
done
(cd "$link_dir" && clang++-14 -fsanitize=address,undefined "${objs[@]}" -o "$san/apps/etsdre" \
  "-Wl,-rpath,$libpath:$release/models:$release/synthesis:$release/verify:$release/benchmarks/paper" \
  "${libs[@]}")
if [ ${#not_run[@]} -gt 0 ]; then
  echo "  NOT RUN (CI's time budget, ETSDRE_CI_END): ${not_run[*]}; run them with scripts/sanitize.sh --ci"
fi
echo "sanitize.sh --ci: the GoogleTest programs took $((SECONDS - phase)) s"
if [ "$(left)" -lt 60 ]; then
  echo "sanitize.sh --ci: NOT RUN (CI's time budget, ETSDRE_CI_END): the hostile-input scripts (${hostile[*]})"
  hostile=()
fi
echo "sanitize.sh --ci: the hostile-input scripts on $san/apps/etsdre"
phase=$SECONDS
# As many at a time as there are cores; each leaves its exit status in $san/$s.rc.
for s in "${hostile[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$(nproc)" ]; do wait -n || true; done
  (ASAN_OPTIONS=$release_asan bash "tests/scripts/$s.sh" . "$release" "$san/apps/etsdre" \
     >"$san/$s.log" 2>&1
   echo $? >"$san/$s.rc") &
done
wait
for s in "${hostile[@]}"; do
  if [ "$(cat "$san/$s.rc")" = 0 ]; then
    echo "  passed: script.$s"
  else
    echo "  FAILED: script.$s (log: $san/$s.log)"; tail -n 40 "$san/$s.log"; status=1
  fi
done

echo "sanitize.sh --ci: the hostile-input scripts took $((SECONDS - phase)) s"
fi

# One harness per core; tests/fuzz/run.sh exits 1 on any finding. Two rounds of two harnesses.
export FUZZ_TIMEOUT=${FUZZ_TIMEOUT:-60}
fuzz_seconds=${FUZZ_SECONDS:-30}
budget=$((($(left) - 20) / 2))
[ "$budget" -ge "$fuzz_seconds" ] || fuzz_seconds=$budget
if [ "$fuzz_seconds" -lt 5 ]; then
  echo "sanitize.sh: NOT RUN (CI's time budget, ETSDRE_CI_END): the fuzzing"
  exit $status
fi
[ "$fuzz_seconds" = "${FUZZ_SECONDS:-30}" ] ||
  echo "sanitize.sh: each harness fuzzes $fuzz_seconds s (CI's time budget, ETSDRE_CI_END)"
for pair in "${fuzzers[0]} ${fuzzers[1]}" "${fuzzers[2]} ${fuzzers[3]}"; do
  pids=()
  for h in $pair; do
    bash tests/fuzz/run.sh . "$dir" "$fuzz_seconds" "$h" &
    pids+=($!)
  done
  for p in "${pids[@]}"; do wait "$p" || status=1; done
done
exit $status
