#!/usr/bin/env bash
# The batch engines give the files of one process (docs/cluster.md): a small Monte Carlo, a small
# tuning front and an ROA validation, each run (a) as one process, (b) as --shard 1/3..3/3 merged
# by `etsdre merge`, (c) under `mpirun -np 3` when the build has the MPI engine; every output
# file is compared byte for byte, except the timing fields: the JSON keys "seconds" (wall-clock
# time of a phase: roa.json, tune's summary.json) are removed before comparing. Merge refuses a
# missing or duplicate slice (exit 2, naming it). Faults keep the finished runs as a partial
# result (shard.json complete: false, the missing runs listed), which merged with a rerun of the
# missing runs (--indices, --missing-of) gives the files of one process: a run that throws (test
# hook ETSDRE_TEST_THROW_JOB), a process stopped by SIGTERM mid-batch (ETSDRE_TEST_STALL_JOB), a
# rank that aborts under mpirun (ETSDRE_TEST_ABORT_JOB: the job ends non-zero, no hang, the dying
# rank names itself and its run). The same faults in a later batch (a tuner sweep, an ROA level)
# keep every finished batch, and merge of that one folder finishes the run. Also: mpirun -np 2
# --threads 2, and merge under mpirun.
# Usage: batch_engines.sh SRC BUILD ETSDRE
set -u
SRC=$(cd "$1" && pwd); BUILD=$(cd "$2" && pwd); ETSDRE=$(cd "$(dirname "$3")" && pwd)/$(basename "$3")
PY=/usr/bin/python3
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0; passed=0
ok() { passed=$((passed+1)); }
bad() { echo "FAIL $*"; fail=$((fail+1)); }

# same DIR_A DIR_B: every file of A is in B with the same bytes (JSON: "seconds" keys removed).
same() {
  local a=$1 b=$2 name=$3
  if "$PY" - "$a" "$b" <<'EOF'; then ok; else bad "$name: $a and $b differ"; fi
import json, os, sys
a, b = sys.argv[1], sys.argv[2]
def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k != "seconds"}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x
files = []
for root, _, names in os.walk(a):
    for n in names:
        files.append(os.path.relpath(os.path.join(root, n), a))
bad = 0
for f in sorted(files):
    pa, pb = os.path.join(a, f), os.path.join(b, f)
    if not os.path.exists(pb):
        print("missing", f); bad += 1; continue
    da, db = open(pa, "rb").read(), open(pb, "rb").read()
    if f.endswith(".json"):
        if strip(json.loads(da)) != strip(json.loads(db)):
            print("differs", f); bad += 1
    elif da != db:
        print("differs", f); bad += 1
if len(files) < 3:
    print("too few files", files); bad += 1
sys.exit(1 if bad else 0)
EOF
}

# resume DIR NAME: the Monte Carlo's jobs that the partial result DIR lacks, rerun with
# --missing-of and merged with it, give the files of one process.
resume() {
  "$ETSDRE" "${MC[@]}" --missing-of "$1" --out "$1-rest" >"$1-rest.log" 2>&1 ||
    { bad "$2: --missing-of"; cat "$1-rest.log"; }
  "$ETSDRE" merge "$1" "$1-rest" --out "$1-merged" >"$1-merged.log" 2>&1 ||
    { bad "$2: merge"; cat "$1-merged.log"; }
  same "$tmp/MC-one" "$1-merged" "$2 + --missing-of rerun"
}

MC_BASE=(montecarlo "$SRC/scenarios/rov-paper.yaml" --runs 9 --set simulation.t_final=20)
MC=("${MC_BASE[@]}" --threads 1)
TUNE=(tune "$SRC/scenarios/rov-tune.yaml" --threads 1 --set tune.search.explore=16
      --set tune.search.local_evaluations=6 --set tune.search.rounds=1 --set tune.front.points=3
      --set tune.front.min_rate=0.3 --set simulation.t_final=20
      --set "reference=[{state: z, type: steps, initial: -1.5, steps: [{t: 8, by: -1}]}]")
ROA_BASE=(roa "$SRC/scenarios/roa/cubic.yaml" --set roa.validation.samples_at_c_star=30
          --set roa.validation.samples_per_level=20 --set roa.validation.bisection_steps=2
          --set roa.validation.final_samples=30)
ROA=("${ROA_BASE[@]}" --threads 1)

mpi=0
if grep -q '^ETSDRE_MPI:BOOL=ON' "$BUILD/CMakeCache.txt" 2>/dev/null && command -v mpirun >/dev/null; then
  mpi=1
  MPI_BASE=(mpirun --oversubscribe)
  if [ "$(id -u)" = 0 ]; then MPI_BASE=(mpirun --allow-run-as-root --oversubscribe); fi
  # Under AddressSanitizer (scripts/sanitize.sh): MPI_Finalize unloads OpenMPI's components, so
  # the leak report at exit names no module for their allocations unless the ranks record full
  # stacks, through libmpi, libopen-pal, libopen-rte or libevent (tests/lsan_suppressions.txt).
  if [ -n "${ASAN_OPTIONS:-}" ]; then
    MPI_BASE=(env "ASAN_OPTIONS=$ASAN_OPTIONS:fast_unwind_on_malloc=0" "${MPI_BASE[@]}")
  fi
  MPIRUN=("${MPI_BASE[@]}" -np 3)
fi

for job in MC TUNE ROA; do
  declare -n cmd=$job
  if ! "$ETSDRE" "${cmd[@]}" --out "$tmp/$job-one" >"$tmp/$job-one.log" 2>&1; then
    bad "$job one process"; cat "$tmp/$job-one.log"; continue
  fi
  ok
  for i in 1 2 3; do
    "$ETSDRE" "${cmd[@]}" --shard $i/3 --out "$tmp/$job-s$i" >"$tmp/$job-s$i.log" 2>&1 ||
      { bad "$job shard $i/3"; cat "$tmp/$job-s$i.log"; }
  done
  # Merged from another folder, the slices given out of order.
  (cd "$tmp" && "$ETSDRE" merge "$job-s3" "$job-s1" "$job-s2" --out "$tmp/$job-merged") \
    >"$tmp/$job-merge.log" 2>&1 || { bad "$job merge"; cat "$tmp/$job-merge.log"; }
  same "$tmp/$job-one" "$tmp/$job-merged" "$job shard/merge"
  if [ $mpi = 1 ]; then
    timeout 300 "${MPIRUN[@]}" "$ETSDRE" "${cmd[@]}" --out "$tmp/$job-mpi" >"$tmp/$job-mpi.log" 2>&1 ||
      { bad "$job mpirun -np 3"; cat "$tmp/$job-mpi.log"; }
    same "$tmp/$job-one" "$tmp/$job-mpi" "$job mpirun -np 3"
    [ "$(grep -c 'outputs in' "$tmp/$job-mpi.log")" = 1 ] && ok || bad "$job: not one rank printing"
  fi
done

# A missing slice and a duplicate slice are bad input naming them.
"$ETSDRE" merge "$tmp/MC-s1" "$tmp/MC-s3" --out "$tmp/m-missing" >"$tmp/missing.log" 2>&1
[ $? = 2 ] && grep -q "slice 2/3 is missing (run indices 1, 4, 7" "$tmp/missing.log" && ok ||
  { bad "missing slice"; cat "$tmp/missing.log"; }
"$ETSDRE" merge "$tmp/MC-s1" "$tmp/MC-s2" "$tmp/MC-s2" "$tmp/MC-s3" --out "$tmp/m-dup" >"$tmp/dup.log" 2>&1
[ $? = 2 ] && grep -q "slice 2/3 given twice" "$tmp/dup.log" && ok || { bad "duplicate slice"; cat "$tmp/dup.log"; }
"$ETSDRE" merge "$tmp/MC-s1" "$tmp/TUNE-s2" "$tmp/MC-s3" --out "$tmp/m-mix" >"$tmp/mix.log" 2>&1
[ $? = 2 ] && grep -q "differs from" "$tmp/mix.log" && ok || { bad "foreign slice"; cat "$tmp/mix.log"; }
"$ETSDRE" "${ROA[@]}" --no-validate --shard 1/2 --out "$tmp/roa-noval" >"$tmp/noval.log" 2>&1
[ $? = 2 ] && grep -q "nothing to slice" "$tmp/noval.log" && [ ! -e "$tmp/roa-noval/roa.json" ] && ok ||
  { bad "roa --no-validate --shard"; cat "$tmp/noval.log"; }
"$ETSDRE" "${MC[@]}" --shard 4/3 --out "$tmp/bad-shard" >"$tmp/badshard.log" 2>&1
[ $? = 2 ] && grep -q "expected i/N" "$tmp/badshard.log" && ok || { bad "--shard 4/3"; cat "$tmp/badshard.log"; }

# A run that throws: named with its index; the slice keeps the others and says what failed;
# merge then names the partial slice.
ETSDRE_TEST_THROW_JOB=montecarlo.runs:4 "$ETSDRE" "${MC[@]}" --shard 2/3 --out "$tmp/MC-s2-fail" \
  >"$tmp/throw.log" 2>&1
st=$?
[ $st = 3 ] && grep -q "run 4: test hook" "$tmp/throw.log" && ok || { bad "throwing run: exit $st"; cat "$tmp/throw.log"; }
"$PY" -c "import json,sys; d=json.load(open(sys.argv[1])); sys.exit(0 if d['runs']==[1,7] and d['failed'][0]['run']==4 and not d['complete'] else 1)" \
  "$tmp/MC-s2-fail/shard.json" && ok || bad "partial slice contents"
"$ETSDRE" merge "$tmp/MC-s1" "$tmp/MC-s2-fail" "$tmp/MC-s3" --out "$tmp/m-partial" >"$tmp/partial.log" 2>&1
[ $? = 2 ] && grep -q "1 job(s) of montecarlo.runs in none of the folders: 4; partial: .*MC-s2-fail (jobs failed)" \
  "$tmp/partial.log" && ok || { bad "partial slice merge"; cat "$tmp/partial.log"; }
# The failed run rerun alone (--indices) completes the slices: the files of one process.
"$ETSDRE" "${MC[@]}" --indices 4 --out "$tmp/MC-run4" >"$tmp/run4.log" 2>&1 || { bad "--indices 4"; cat "$tmp/run4.log"; }
"$ETSDRE" merge "$tmp/MC-s1" "$tmp/MC-s2-fail" "$tmp/MC-s3" "$tmp/MC-run4" --out "$tmp/MC-merged4" \
  >"$tmp/merge4.log" 2>&1 || { bad "merge with --indices 4"; cat "$tmp/merge4.log"; }
same "$tmp/MC-one" "$tmp/MC-merged4" "MC partial slice + --indices rerun"
"$ETSDRE" merge "$tmp/MC-s1" "$tmp/MC-s2" "$tmp/MC-s3" "$tmp/MC-run4" --out "$tmp/m-twice" >"$tmp/twice.log" 2>&1
[ $? = 2 ] && grep -q "job 4 of montecarlo.runs is in both" "$tmp/twice.log" && ok || { bad "job given twice"; cat "$tmp/twice.log"; }
"$ETSDRE" "${MC[@]}" --indices 9 --out "$tmp/MC-run9" >"$tmp/run9.log" 2>&1
[ $? = 2 ] && grep -q "job 9 is not a job of montecarlo.runs (0..8)" "$tmp/run9.log" && ok || { bad "--indices 9"; cat "$tmp/run9.log"; }
# The same on one process without --shard: the finished runs are kept as slice 1/1, the run
# ends with no complete-looking file; --missing-of reruns what it lacks, merge completes it.
ETSDRE_TEST_THROW_JOB=montecarlo.runs:4 "$ETSDRE" "${MC[@]}" --out "$tmp/MC-fail" >"$tmp/throw1.log" 2>&1
[ $? = 3 ] && grep -q "8 of 9 jobs of montecarlo.runs finished" "$tmp/throw1.log" && [ ! -e "$tmp/MC-fail/runs.csv" ] &&
  ok || { bad "throwing run, one process"; cat "$tmp/throw1.log"; }
resume "$tmp/MC-fail" "MC partial run"
[ ! -e "$tmp/MC-one/shard.json" ] && [ ! -e "$tmp/MC-one/shard.bin" ] && ok || bad "a complete run left its journal"
# A process stopped by SIGTERM in the middle of the runs (a scheduler's time limit; test hook
# ETSDRE_TEST_STALL_JOB: run 5 never ends): the finished runs are kept (state "interrupted by
# SIGTERM"), the rerun of the missing ones merged with them gives the files of one process.
ETSDRE_TEST_STALL_JOB=montecarlo.runs:5 "$ETSDRE" "${MC[@]}" --out "$tmp/MC-term" >"$tmp/term.log" 2>&1 &
pid=$!
for _ in $(seq 600); do [ -e "$tmp/MC-term/shard.json" ] && break; sleep 0.1; done
sleep 1; kill -TERM $pid; wait $pid
st=$?
[ $st = 143 ] && grep -qE "SIGTERM: [0-5] of 9 jobs finished, kept in .*MC-term/shard.json \(partial\); missing runs .*5 6 7 8;" "$tmp/term.log" &&
  grep -q '"state": "interrupted by SIGTERM"' "$tmp/MC-term/shard.json" && [ ! -e "$tmp/MC-term/runs.csv" ] &&
  ok || { bad "SIGTERM during the runs: exit $st"; cat "$tmp/term.log"; }
resume "$tmp/MC-term" "MC stopped by SIGTERM"

# Faults in the batches after the shardable one (the tuner's sweeps, the ROA's later levels):
# the run keeps every finished batch and the finished jobs of the one it stopped in (shard.json
# "later", OUT/batch-K.bin); `etsdre merge OUT` reads them, runs the rest and gives the files of
# one process. A job that throws in the tuner's first sweep:
ETSDRE_TEST_THROW_JOB=tune.sweep1:1 "$ETSDRE" "${TUNE[@]}" --out "$tmp/TUNE-fail" >"$tmp/tthrow.log" 2>&1
st=$?
[ $st = 3 ] && grep -q "2 of 3 jobs of tune.sweep1 finished; .*finish the run with etsdre merge" "$tmp/tthrow.log" &&
  [ ! -e "$tmp/TUNE-fail/pareto.csv" ] && ok || { bad "tuner: a sweep job that throws: exit $st"; cat "$tmp/tthrow.log"; }
"$PY" -c "import json,sys; d=json.load(open(sys.argv[1])); e=d['later'][0]; sys.exit(0 if d['complete'] and e['batch']=='tune.sweep1' and e['runs']==[0,2] and e['missing']==[1] and e['failed'][0]['run']==1 and d['state']=='jobs failed' else 1)" \
  "$tmp/TUNE-fail/shard.json" && ok || { bad "tuner: later batch manifest"; cat "$tmp/TUNE-fail/shard.json"; }
# The kept jobs are read, not run again (the hook on kept job 0 does not fire), the failed one runs.
ETSDRE_TEST_THROW_JOB=tune.sweep1:0 "$ETSDRE" merge "$tmp/TUNE-fail" --out "$tmp/TUNE-fail-merged" \
  >"$tmp/tthrow-merge.log" 2>&1 || { bad "tuner: merge of a run stopped in a later batch"; cat "$tmp/tthrow-merge.log"; }
same "$tmp/TUNE-one" "$tmp/TUNE-fail-merged" "TUNE failed sweep job + merge"
[ ! -e "$tmp/TUNE-one/shard.json" ] && [ ! -e "$tmp/TUNE-one/batch-1.bin" ] && ok || bad "a complete tuning run left its journal"
"$ETSDRE" "${TUNE[@]}" --missing-of "$tmp/TUNE-fail" --out "$tmp/TUNE-x" >"$tmp/tmissing.log" 2>&1
[ $? = 2 ] && grep -q "tune.explore is complete, it stopped in a batch after it: finish the run with etsdre merge" "$tmp/tmissing.log" &&
  ok || { bad "--missing-of a run stopped in a later batch"; cat "$tmp/tmissing.log"; }
# SIGTERM while the ROA's second level is sampled (job 35 exists only in the 40-sample levels).
ROA40=("${ROA[@]}" --set roa.validation.samples_per_level=40)
"$ETSDRE" "${ROA40[@]}" --out "$tmp/ROA40-one" >"$tmp/ROA40-one.log" 2>&1 || { bad "ROA 40 one process"; cat "$tmp/ROA40-one.log"; }
ETSDRE_TEST_STALL_JOB=roa.samples:35 "$ETSDRE" "${ROA40[@]}" --out "$tmp/ROA40-term" >"$tmp/rterm.log" 2>&1 &
pid=$!
for _ in $(seq 600); do grep -q '"batch": "roa.samples", "batch_size": 40' "$tmp/ROA40-term/shard.json" 2>/dev/null && break; sleep 0.1; done
sleep 1; kill -TERM $pid; wait $pid
st=$?
[ $st = 143 ] && grep -q "roa.samples: SIGTERM: 35 of 40 jobs finished, .*the batches before it are complete" "$tmp/rterm.log" &&
  [ ! -e "$tmp/ROA40-term/roa.json" ] && ok || { bad "ROA: SIGTERM in a later level: exit $st"; cat "$tmp/rterm.log"; }
"$ETSDRE" merge "$tmp/ROA40-term" --out "$tmp/ROA40-merged" >"$tmp/rterm-merge.log" 2>&1 ||
  { bad "ROA: merge of a run stopped in a later level"; cat "$tmp/rterm-merge.log"; }
same "$tmp/ROA40-one" "$tmp/ROA40-merged" "ROA SIGTERM in a later level + merge"

if [ $mpi = 1 ]; then
  # A rank that aborts in the tuner's first sweep: the exploration and the sweep's finished jobs
  # are kept; merge finishes the run.
  ETSDRE_TEST_ABORT_JOB=tune.sweep1:2 timeout 120 "${MPIRUN[@]}" "$ETSDRE" "${TUNE[@]}" \
    --out "$tmp/TUNE-mpi-abort" >"$tmp/tmpiabort.log" 2>&1
  st=$?
  [ $st != 0 ] && [ $st != 124 ] && grep -qE "rank [0-9]: SIGABRT while running job 2 of tune.sweep1" "$tmp/tmpiabort.log" &&
    [ ! -e "$tmp/TUNE-mpi-abort/pareto.csv" ] && ok || { bad "tuner: mpi aborting rank in a sweep: exit $st"; cat "$tmp/tmpiabort.log"; }
  "$ETSDRE" merge "$tmp/TUNE-mpi-abort" --out "$tmp/TUNE-mpi-abort-merged" >"$tmp/tmpiabort-merge.log" 2>&1 ||
    { bad "tuner: merge after an aborted rank"; cat "$tmp/tmpiabort-merge.log"; }
  same "$tmp/TUNE-one" "$tmp/TUNE-mpi-abort-merged" "TUNE killed rank in a sweep + merge"
  # 2 ranks x 2 threads: the files of one process.
  timeout 300 "${MPI_BASE[@]}" -np 2 "$ETSDRE" "${MC_BASE[@]}" --threads 2 --out "$tmp/MC-mpi2x2" \
    >"$tmp/MC-mpi2x2.log" 2>&1 || { bad "MC mpirun -np 2 --threads 2"; cat "$tmp/MC-mpi2x2.log"; }
  same "$tmp/MC-one" "$tmp/MC-mpi2x2" "MC mpirun -np 2 --threads 2"
  # The ROA's certificate roots and validation samples on 2 ranks x 2 threads (roa.json records
  # the thread option, so the reference is one process with --threads 2).
  "$ETSDRE" "${ROA_BASE[@]}" --threads 2 --out "$tmp/ROA-one2" >"$tmp/ROA-one2.log" 2>&1 ||
    { bad "ROA --threads 2"; cat "$tmp/ROA-one2.log"; }
  timeout 300 "${MPI_BASE[@]}" -np 2 "$ETSDRE" "${ROA_BASE[@]}" --threads 2 --out "$tmp/ROA-mpi2x2" \
    >"$tmp/ROA-mpi2x2.log" 2>&1 || { bad "ROA mpirun -np 2 --threads 2"; cat "$tmp/ROA-mpi2x2.log"; }
  same "$tmp/ROA-one2" "$tmp/ROA-mpi2x2" "ROA mpirun -np 2 --threads 2"
  # merge under mpirun: every rank reads the slices, the tuner's later batches (sweeps, front)
  # run over the ranks, rank 0 writes the files.
  timeout 300 "${MPI_BASE[@]}" -np 2 "$ETSDRE" merge "$tmp/TUNE-s2" "$tmp/TUNE-s1" "$tmp/TUNE-s3" \
    --out "$tmp/TUNE-mpimerged" >"$tmp/TUNE-mpimerge.log" 2>&1 || { bad "TUNE merge under mpirun"; cat "$tmp/TUNE-mpimerge.log"; }
  same "$tmp/TUNE-one" "$tmp/TUNE-mpimerged" "TUNE merge under mpirun -np 2"
  [ "$(grep -c 'outputs in' "$tmp/TUNE-mpimerge.log")" = 1 ] && ok || bad "TUNE merge under mpirun: not one rank printing"
  # A run that throws on some rank: every rank ends with exit 3, rank 0 names the run.
  ETSDRE_TEST_THROW_JOB=montecarlo.runs:5 timeout 120 "${MPIRUN[@]}" "$ETSDRE" "${MC[@]}" \
    --out "$tmp/MC-mpi-fail" >"$tmp/mpithrow.log" 2>&1
  st=$?
  [ $st = 3 ] && grep -q "run 5: test hook" "$tmp/mpithrow.log" && [ -s "$tmp/MC-mpi-fail/shard.json" ] &&
    ok || { bad "mpi throwing run: exit $st"; cat "$tmp/mpithrow.log"; }
  # A rank killed by a run that aborts: the job ends (no hang: timeout 120 s) with a non-zero
  # status; the dying rank names itself and the run; rank 0 keeps the finished runs as a partial
  # result (complete: false, run 5 missing) and no complete-looking file; the missing runs rerun
  # with --missing-of and merged give the files of one process.
  ETSDRE_TEST_ABORT_JOB=montecarlo.runs:5 timeout 120 "${MPIRUN[@]}" "$ETSDRE" "${MC[@]}" \
    --out "$tmp/MC-mpi-abort" >"$tmp/mpiabort.log" 2>&1
  st=$?
  [ $st != 0 ] && [ $st != 124 ] &&
    grep -qE "rank [0-9]: SIGABRT while running job 5 of montecarlo.runs" "$tmp/mpiabort.log" &&
    [ ! -e "$tmp/MC-mpi-abort/runs.csv" ] && ok || { bad "mpi aborting rank: exit $st"; cat "$tmp/mpiabort.log"; }
  "$PY" -c "import json,sys; d=json.load(open(sys.argv[1])); sys.exit(0 if not d['complete'] and 5 in d['missing'] and sorted(d['runs']+d['missing'])==list(range(9)) else 1)" \
    "$tmp/MC-mpi-abort/shard.json" && ok || { bad "mpi aborting rank: partial manifest"; cat "$tmp/MC-mpi-abort/shard.json"; }
  resume "$tmp/MC-mpi-abort" "MC killed rank"
else
  echo "note: built without the MPI engine or no mpirun: the mpirun checks were skipped"
fi

echo "batch_engines: $passed passed, $fail failed"
[ $fail = 0 ]
