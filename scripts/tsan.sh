#!/usr/bin/env bash
# The data-race audit: builds the libraries, the command line and the GoogleTest programs that run
# work on more than one thread with ThreadSanitizer (clang 14, -O1 -g, every module and the test
# files instrumented; Ninja, precompiled headers), then runs those programs whole and the command
# line's multi-threaded paths on small inputs with --threads 2 (montecarlo with the witness from
# each of its starts and --progress, tune with NLopt and with IPOPT, roa with a fitted candidate
# on fit.threads 2 with both linear solvers and a refitting round, a short reproduce-paper, and
# montecarlo and tune on 2 MPI ranks x 2 threads when built with MPI), halting on the first report
# (halt_on_error=1). The third-party suppressions, each with its reason, are in
# tests/tsan_suppressions.txt. What it covers and the result: docs/architecture.md, "Data races".
# Usage: scripts/tsan.sh [BUILD_DIR]   (default build-tsan; also scripts/sanitize.sh --thread)
# Environment: TSAN_PROGRAMS (the test programs, default below), TSAN_CLI=0 skips the command
# line.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build-tsan}
mkdir -p "$dir"
dir=$(realpath "$dir")
# The programs whose cases run ParallelFor / RunBatch / fit.threads: the pool and the batch
# layer, the copied specs, the Monte Carlo and its witness, the tuner, the certificate, the
# level-set search, the fit, the validation, RunRoa and the paper's reproduction.
default_programs="parallel_test batch_test scenario_test monte_carlo_test transient_witness_test
  tuning_test tuning_spec_test certificate_test level_set_test lyapunov_fit_test
  roa_validation_test roa_scenario_test roa_volume_test expression_model_test paper_reproduce_test"
read -ra programs <<<"$(echo ${TSAN_PROGRAMS:-$default_programs})"

scripts/setup.sh --no-build --sanitizers
# Also in force while building: gtest_discover_tests runs every test program to list its tests.
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:history_size=4:suppressions=$PWD/tests/tsan_suppressions.txt"
if command -v llvm-symbolizer-14 >/dev/null; then
  export TSAN_OPTIONS="$TSAN_OPTIONS:external_symbolizer_path=$(command -v llvm-symbolizer-14)"
fi
flags="-O1 -g -DNDEBUG"
# The positive control: the yaml race's pattern (tests/tsan_canary.cc) must be reported.
mkdir -p "$dir/tsan-logs"
clang++-14 -std=c++20 -fsanitize=thread $flags tests/tsan_canary.cc -o "$dir/tsan_canary" -lyaml-cpp
if "$dir/tsan_canary" >"$dir/tsan-logs/canary.log" 2>&1 ||
   ! grep -q 'WARNING: ThreadSanitizer: data race' "$dir/tsan-logs/canary.log" ||
   ! grep -q 'YAML::Node::operator=' "$dir/tsan-logs/canary.log"; then
  echo "tsan.sh: ThreadSanitizer did not report the race of tests/tsan_canary.cc" \
       "(log: $dir/tsan-logs/canary.log): this toolchain cannot run the audit" >&2
  exit 1
fi
echo "tsan.sh: the positive control (tests/tsan_canary.cc) is reported as a data race"
generator=()
if [ ! -f "$dir/CMakeCache.txt" ] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
cmake -S . -B "$dir" "${generator[@]}" -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14 \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=$flags" \
  "-DCMAKE_C_FLAGS_RELWITHDEBINFO=$flags" -DETSDRE_SANITIZE=thread -DETSDRE_SANITIZE_EXCEPT= \
  -DETSDRE_IMPORT_MODULES= -DETSDRE_SANITIZE_TESTS=ON -DETSDRE_BUILD_FUZZERS=OFF \
  -DETSDRE_BUILD_BENCHMARKS=OFF -DETSDRE_PYTHON=OFF -DETSDRE_PCH=ON >/dev/null
phase=$SECONDS
nice -n 10 cmake --build "$dir" -j 2 --target etsdre "${programs[@]}"
echo "tsan.sh: the build took $((SECONDS - phase)) s"

status=0
# run NAME DIR COMMAND...: one run in DIR, its log in $dir/tsan-logs/NAME.log; a report or a
# failure is shown and makes the script fail.
run() {
  local name=$1 wd=$2 start=$SECONDS rc=0
  shift 2
  (cd "$wd" && nice -n 10 "$@") >"$dir/tsan-logs/$name.log" 2>&1 || rc=$?
  if [ "$rc" = 0 ] && ! grep -q 'WARNING: ThreadSanitizer' "$dir/tsan-logs/$name.log"; then
    echo "  passed: $name ($((SECONDS - start)) s)"
  else
    echo "  FAILED: $name (exit $rc, $((SECONDS - start)) s; log: $dir/tsan-logs/$name.log)"
    grep -A 60 -m 1 'WARNING: ThreadSanitizer' "$dir/tsan-logs/$name.log" ||
      tail -n 40 "$dir/tsan-logs/$name.log"
    status=1
  fi
}
echo "tsan.sh: the GoogleTest programs, one at a time"
phase=$SECONDS
for p in "${programs[@]}"; do run "$p" "$dir/tests" "./$p"; done
echo "tsan.sh: the GoogleTest programs took $((SECONDS - phase)) s"

if [ "${TSAN_CLI:-1}" != 0 ]; then
  echo "tsan.sh: the command line, --threads 2"
  phase=$SECONDS
  exe=$dir/apps/etsdre
  src=$PWD
  out=$(realpath "$dir")/tsan-out
  rm -rf "$out"
  mkdir -p "$out"
  mc=(montecarlo scenarios/rov-paper.yaml --runs 6 --set simulation.t_final=20 --threads 2
      --witness-runs 3 --witness-evaluations 20 --witness-starts 2)
  for from in last_step rest start; do
    run "montecarlo-$from" "$src" "$exe" "${mc[@]}" --witness-from "$from" --out "$out/mc-$from"
  done
  run montecarlo-progress "$src" "$exe" "${mc[@]}" --progress --out "$out/mc-progress"
  # A plant given as formulas: every run's parameter variant shares the compiled tapes.
  run montecarlo-expr "$src" "$exe" "${mc[@]/rov-paper.yaml/rov-expr.yaml}" --out "$out/mc-expr"
  tune=(tune scenarios/rov-tune.yaml --threads 2 --progress --set tune.search.explore=8
        --set tune.search.local_evaluations=4 --set tune.search.rounds=1 --set tune.front.points=3
        --set tune.front.min_rate=0.3 --set simulation.t_final=20
        --set "reference=[{state: z, type: steps, initial: -1.5, steps: [{t: 8, by: -1}]}]")
  run tune-nlopt "$src" "$exe" "${tune[@]}" --out "$out/tune-nlopt"
  # IPOPT's batches of finite-difference points (tune.ipopt), run from inside its callbacks.
  run tune-ipopt "$src" "$exe" "${tune[@]}" --set tune.search.method=ipopt \
    --set tune.search.local_evaluations=8 --out "$out/tune-ipopt"
  # The fitted candidate on fit.threads 2 with each linear solver (the chunked normal equations
  # of NormalEquationsLm, Ceres's own threads), then one round of refitting on the origin's
  # component (the band draws and the component grid on fit.threads); the certificate and the
  # validation on --threads 2.
  roa=(roa scenarios/roa/vanderpol-reversed-fitted.yaml --threads 2 --progress
       --set roa.fit.samples=60 --set roa.fit.held_out=60 --set roa.fit.threads=2
       --set roa.validation.samples_at_c_star=40 --set roa.validation.samples_per_level=20
       --set roa.validation.bisection_steps=2 --set roa.validation.final_samples=40)
  for solver in parallel_normal_cholesky dense_normal_cholesky sparse_normal_cholesky; do
    run "roa-$solver" "$src" "$exe" "${roa[@]}" --set "roa.fit.linear_solver=$solver" \
      --out "$out/roa-$solver"
  done
  run roa-rounds "$src" "$exe" "${roa[@]}" --set roa.fit.linear_solver=parallel_normal_cholesky \
    --set roa.fit.rounds=1 --set roa.fit.boundary_samples=40 \
    --set roa.certificate.region=component --out "$out/roa-rounds"
  run reproduce-paper "$src" "$exe" reproduce-paper --runs 2 --threads 2 --progress --out "$out/paper"
  # The MPI engine: 2 ranks x 2 threads (rank 0's workers and its receiving thread).
  if grep -q '^ETSDRE_MPI:BOOL=ON' "$dir/CMakeCache.txt" && command -v mpirun >/dev/null; then
    mpi=(mpirun --oversubscribe -x TSAN_OPTIONS -np 2)
    [ "$(id -u)" != 0 ] || mpi=(mpirun --allow-run-as-root --oversubscribe -x TSAN_OPTIONS -np 2)
    run montecarlo-mpi "$src" timeout 600 "${mpi[@]}" "$exe" "${mc[@]}" --out "$out/mc-mpi"
    run tune-mpi "$src" timeout 600 "${mpi[@]}" "$exe" "${tune[@]}" --out "$out/tune-mpi"
  fi
  echo "tsan.sh: the command line took $((SECONDS - phase)) s"
fi
[ "$status" = 0 ] && echo "tsan.sh: no data race reported"
exit $status
