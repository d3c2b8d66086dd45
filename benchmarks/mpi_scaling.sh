#!/usr/bin/env bash
# Runs per second of `etsdre montecarlo` on 1 process, and under mpirun on 1 and 2 ranks (one
# worker thread each), the parallel efficiency E = rate(2 ranks) / (2 rate(1 rank)), and the
# MPI engine's message count (ETSDRE_MPI_STATS). docs/cluster.md quotes its output.
# Usage: benchmarks/mpi_scaling.sh ETSDRE [RUNS=40] [REPEATS=3]
set -eu
ETSDRE=$1; RUNS=${2:-40}; REPEATS=${3:-3}
SRC=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
MPIRUN=(mpirun --oversubscribe)
if [ "$(id -u)" = 0 ]; then MPIRUN+=(--allow-run-as-root); fi
JOB=(montecarlo "$SRC/scenarios/rov-paper.yaml" --runs "$RUNS" --threads 1 --seed 2019)

# median wall seconds of REPEATS runs of "$@"
median() {
  local times=()
  for r in $(seq "$REPEATS"); do
    local t0 t1
    t0=$(date +%s.%N)
    "$@" --out "$tmp/out" --force >"$tmp/log" 2>&1
    t1=$(date +%s.%N)
    times+=("$(awk -v a="$t0" -v b="$t1" 'BEGIN {print b - a}')")
  done
  printf '%s\n' "${times[@]}" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'
}

one=$(median "$ETSDRE" "${JOB[@]}")
r1=$(median "${MPIRUN[@]}" -np 1 "$ETSDRE" "${JOB[@]}")
r2=$(median "${MPIRUN[@]}" -np 2 "$ETSDRE" "${JOB[@]}")
ETSDRE_MPI_STATS=1 "${MPIRUN[@]}" -np 2 "$ETSDRE" "${JOB[@]}" --out "$tmp/out" --force >"$tmp/stats" 2>&1
load=$(cut -d' ' -f1 /proc/loadavg)
awk -v n="$RUNS" -v a="$one" -v b="$r1" -v c="$r2" -v load="$load" 'BEGIN {
  printf "runs %d, load average %s, median of wall times (s, whole process incl. start-up)\n", n, load
  printf "one process:        %7.3f s  %7.2f runs/s\n", a, n / a
  printf "mpirun -np 1:       %7.3f s  %7.2f runs/s\n", b, n / b
  printf "mpirun -np 2:       %7.3f s  %7.2f runs/s\n", c, n / c
  printf "efficiency (2 ranks vs 1 rank): %.2f\n", (n / c) / (2 * n / b)
}'
grep "etsdre: mpi:" "$tmp/stats" || true
