#!/usr/bin/env bash
# Runs the Google Benchmark programs of a build and renders docs/performance-table.md from their
# JSON output (docs/performance.md explains each row and the targets).
#
#   scripts/bench.sh                      # short run (a few minutes): min time 0.05 s, 3 repetitions
#   scripts/bench.sh --long               # min time 1 s, 5 repetitions, every benchmark of each program
#   BUILD=/work/main/build scripts/bench.sh
#   scripts/bench.sh --build DIR --out FILE --json DIR --repetitions N --min-time S
#
# BUILD (or --build) is a configured and built tree (Release); its CMakeCache names the source
# tree whose commit goes into the header. JSON files are kept in --json (default BUILD/bench-json).
# Relative paths are taken from the repository root. Needs python3.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)

INVOCATION="BUILD=${BUILD:-build} scripts/bench.sh $*"
BUILD=${BUILD:-build}
OUT=${OUT:-docs/performance-table.md}
JSON=""
LONG=0
REPS=""
MIN_TIME=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --long) LONG=1 ;;
    --build) BUILD=$2; shift ;;
    --out) OUT=$2; shift ;;
    --json) JSON=$2; shift ;;
    --repetitions) REPS=$2; shift ;;
    --min-time) MIN_TIME=$2; shift ;;
    -h|--help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "bench.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done

if [[ $LONG == 1 ]]; then
  REPS=${REPS:-5}; MIN_TIME=${MIN_TIME:-1}
else
  REPS=${REPS:-3}; MIN_TIME=${MIN_TIME:-0.05}
fi
BUILD=$(cd "$BUILD" && pwd)
JSON=${JSON:-$BUILD/bench-json}
mkdir -p "$JSON"
JSON=$(cd "$JSON" && pwd)
BENCH=$BUILD/benchmarks
for p in riccati closed_loop integration_accuracy tune roa; do
  [[ -x $BENCH/${p}_benchmark ]] || { echo "bench.sh: $BENCH/${p}_benchmark not built" >&2; exit 2; }
done
[[ -x $BUILD/apps/etsdre ]] || { echo "bench.sh: $BUILD/apps/etsdre not built" >&2; exit 2; }

# The rows the table shows; --long runs every benchmark of each program.
declare -A FILTER=(
  [riccati]='^(SchurFull|NewtonFull|Structured|StructuredDynamicSize|SlicotFull|StructuredRov|SlicotRov|StructuredRovSameEquation|RovPerSolve|RandomWalkPerSolve)$'
  [closed_loop]='.'
  [integration_accuracy]='.'
  [tune]='^(BM_EvaluateRovDesign|BM_RovFront/nlopt)'
  [roa]='.'
)
[[ $LONG == 1 ]] && for p in "${!FILTER[@]}"; do FILTER[$p]='.'; done

START=$(date -u +%Y-%m-%dT%H:%M:%SZ)
LOAD=$(cut -d' ' -f1-3 /proc/loadavg)
for p in riccati closed_loop integration_accuracy tune roa; do
  echo "bench.sh: ${p}_benchmark (repetitions $REPS, min time $MIN_TIME s)" >&2
  # The programs find scenarios/ through __FILE__, which is relative to the build's benchmarks/.
  (cd "$BENCH" && "./${p}_benchmark" \
    --benchmark_filter="${FILTER[$p]}" \
    --benchmark_repetitions="$REPS" \
    --benchmark_min_time="$MIN_TIME" \
    --benchmark_report_aggregates_only=true \
    --benchmark_enable_random_interleaving=true \
    --benchmark_format=json \
    --benchmark_out_format=json \
    --benchmark_out="$JSON/${p}.json" >/dev/null)
done

# The whole reproduce-paper, wall and CPU time of each of REPS runs.
echo "bench.sh: etsdre reproduce-paper (x$REPS)" >&2
python3 - "$BUILD/apps/etsdre" "$REPS" "$JSON/reproduce_paper.json" <<'EOF'
import json, os, resource, subprocess, sys, tempfile, time
exe, reps, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
runs = []
for _ in range(reps):
    with tempfile.TemporaryDirectory() as d:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.monotonic()
        subprocess.run([exe, "reproduce-paper", "--out", os.path.join(d, "rp")], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wall = time.monotonic() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        runs.append({"wall_s": wall, "cpu_s": cpu})
json.dump({"runs": runs}, open(out, "w"), indent=1)
EOF

SRC=$(sed -n 's/^CMAKE_HOME_DIRECTORY:INTERNAL=//p' "$BUILD/CMakeCache.txt")
BUILD_TYPE=$(sed -n 's/^CMAKE_BUILD_TYPE:STRING=//p' "$BUILD/CMakeCache.txt")
COMMIT=$(git -C "${SRC:-$ROOT}" rev-parse --short=10 HEAD 2>/dev/null || echo unknown)
if [[ -n $(git -C "${SRC:-$ROOT}" status --porcelain --untracked-files=no 2>/dev/null) ]]; then
  COMMIT="$COMMIT (with uncommitted changes)"
fi
CPU=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)
CORES=$(grep -c '^processor' /proc/cpuinfo)
END=$(date -u +%Y-%m-%dT%H:%M:%SZ)
MODE=$([[ $LONG == 1 ]] && echo "long (--long)" || echo "short (default)")

CPU=$CPU CORES=$CORES START=$START END=$END LOAD=$LOAD COMMIT=$COMMIT BUILD_TYPE=$BUILD_TYPE \
  MODE=$MODE REPS=$REPS MIN_TIME=$MIN_TIME INVOCATION=$INVOCATION python3 - "$JSON" "$OUT" <<'EOF'
import json, os, re, statistics, sys
jdir, out = sys.argv[1], sys.argv[2]
E = os.environ
header = {k: E[k.upper()] for k in ["cpu", "cores", "start", "end", "load", "commit", "build_type",
                                    "mode", "reps", "min_time", "invocation"]}

def load(prog):
    with open(os.path.join(jdir, prog + ".json")) as f:
        return json.load(f)["benchmarks"]

data = {p: load(p) for p in ["riccati", "closed_loop", "integration_accuracy", "tune", "roa"]}
rp = json.load(open(os.path.join(jdir, "reproduce_paper.json")))["runs"]

def find(prog, name, agg="median"):
    """The aggregate row of benchmark 'name' (run_name up to the first '/iterations' etc.)."""
    for b in data[prog]:
        rn = b.get("run_name", b["name"])
        base = re.sub(r"/(iterations:\d+|real_time|repeats:\d+)", "", rn)
        if base == name and b.get("aggregate_name", agg) == agg:
            return b
    return None

UNIT = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
def t(b, which="cpu_time"):
    return b[which] * UNIT[b["time_unit"]]
def fmt_t(s):
    if s is None: return "n/a"
    if s < 1e-3: return f"{s * 1e6:.2f} us"
    if s < 1: return f"{s * 1e3:.2f} ms"
    return f"{s:.2f} s"
def c(b, k, f="{:.3g}"):
    return f.format(b[k]) if b is not None and k in b else "n/a"

rows = []
def row(what, target, measured, bench):
    rows.append(f"| {what} | {target} | {measured} | `{bench}` |")

# Riccati
s_rw, s_rov = find("riccati", "Structured"), find("riccati", "StructuredRov")
sl_rw, sl_rov = find("riccati", "SlicotFull"), find("riccati", "SlicotRov")
def solve_row(what, b, bench, target="", extra=""):
    if b is None:
        row(what, target, "not run", bench); return
    row(what, target, fmt_t(t(b)) + extra, bench)
solve_row("warm structured solve, 9-state random walk (2000 solves, per solve)", s_rw,
          "riccati_benchmark Structured", "<= 5 us",
          f" ({c(s_rw, 'iterations', '{:.2f}')} chord steps, {c(s_rw, 'factorizations', '{:.3f}')} factorizations)")
solve_row("warm structured solve, the ROV's own 6-state sequence (per solve)", s_rov,
          "riccati_benchmark StructuredRov", "<= 5 us",
          f" ({c(s_rov, 'iterations', '{:.2f}')} chord steps, {c(s_rov, 'factorizations', '{:.3f}')} factorizations)")
solve_row("structured solve with no chord step (fixed work)", find("riccati", "StructuredRovSameEquation"),
          "riccati_benchmark StructuredRovSameEquation")
solve_row("same code on dynamic-size matrices, random walk", find("riccati", "StructuredDynamicSize"),
          "riccati_benchmark StructuredDynamicSize")
for name, bench, label in [("SlicotFull", "SlicotFull", "SLICOT SB02MD, full 9-state equation, random walk"),
                           ("SlicotRov", "SlicotRov", "SLICOT SB02MD, full equation, ROV sequence"),
                           ("NewtonFull", "NewtonFull", "Newton-Kleinman on the full equation, random walk"),
                           ("SchurFull", "SchurFull", "Hamiltonian Schur on the full equation, random walk")]:
    b = find("riccati", name)
    ref = s_rw if name != "SlicotRov" else s_rov
    ratio = f" ({t(b) / t(ref):.1f}x the structured solve)" if b is not None and ref is not None else ""
    solve_row(label, b, "riccati_benchmark " + bench, extra=ratio)
for name, label in [("RovPerSolve", "ROV's own sequence"), ("RandomWalkPerSolve", "9-state random walk")]:
    b = find("riccati", name)
    if b is None:
        row(f"SB02MD / structured, per solve, {label}", ">= 10x", "not run", "riccati_benchmark " + name); continue
    row(f"SB02MD / structured, per solve, {label}", ">= 10x",
        f"median ratio {b['median_ratio']:.2f}x, mean ratio {b['mean_ratio']:.2f}x "
        f"(structured median {b['structured_median_ns'] / 1e3:.2f} us, p90 {b['structured_p90_ns'] / 1e3:.2f} us; "
        f"SB02MD median {b['sb02md_median_ns'] / 1e3:.2f} us)",
        "riccati_benchmark " + name)

# Closed loop
for name, label in [("BM_PaperEventRows", "paper-scenario run (225 samples), event-triggered, with trajectory rows"),
                    ("BM_PaperEventNoRows", "the same without rows"),
                    ("BM_PaperPeriodicRows", "paper-scenario run, periodic, with rows"),
                    ("BM_PaperPeriodicNoRows", "the same without rows")]:
    b = find("closed_loop", name)
    solve_row(label, b, "closed_loop_benchmark " + name, "<= 5 ms",
              f" ({c(b, 'rhs_evals', '{:.0f}')} right-hand-side evaluations, {c(b, 'transmissions', '{:.0f}')} transmissions)" if b else "")
for hold in ["Zoh", "Generator", "Packet"]:
    name = "BM_OffsetFreeEvent" + hold
    b, ref = find("closed_loop", name), find("closed_loop", name + "Reference")
    versus = (f"; estimator's reference computation {fmt_t(t(ref))}, ratio {t(ref) / t(b):.2f}x"
              if b is not None and ref is not None else "")
    solve_row(f"offset-free event-triggered run (scenarios/rov-offset-free.yaml), hold {hold.lower()}",
              b, "closed_loop_benchmark " + name, "<= 3 ms",
              f" ({c(b, 'rhs_evals', '{:.0f}')} plant right-hand-side evaluations, "
              f"{c(b, 'transmissions', '{:.0f}')} transmissions{versus})" if b else "")
walls = sorted(r["wall_s"] for r in rp); cpus = sorted(r["cpu_s"] for r in rp)
row("the whole `etsdre reproduce-paper` (incl. 2 x 100 Monte Carlo runs)", "<= 5 s",
    f"{statistics.median(walls):.2f} s wall, {statistics.median(cpus):.2f} s CPU (median of {len(rp)})",
    "etsdre reproduce-paper --out DIR")

# Tuning
b = find("tune", "BM_EvaluateRovDesign")
solve_row("one design evaluation of the tuner (ROV, all references)", b, "tune_benchmark BM_EvaluateRovDesign")
b = find("tune", "BM_RovFront/nlopt")
if b is None:
    row("15-budget Pareto front, ROV (scenarios/rov-tune.yaml)", "<= 2 min", "not run", "tune_benchmark BM_RovFront/nlopt")
else:
    row("15-budget Pareto front, ROV (scenarios/rov-tune.yaml)", "<= 2 min",
        f"{fmt_t(t(b, 'real_time'))} wall ({c(b, 'simulations', '{:.0f}')} simulations, {c(b, 'front', '{:.0f}')} front designs, "
        f"best reduction at <= 1.1 J_periodic {c(b, 'best_reduction_pct_at_1.1J', '{:.1f}')} %)",
        "tune_benchmark BM_RovFront/nlopt")
b = find("tune", "BM_RovFront/ipopt")
if b is not None:
    row("the same front with the Ipopt path", "", f"{fmt_t(t(b, 'real_time'))} wall ({c(b, 'simulations', '{:.0f}')} simulations)",
        "tune_benchmark BM_RovFront/ipopt")

# ROA
for name, label, target in [("BM_LevelSetReversedVanDerPol/0", "c* for the reversed Van der Pol (2 states), Ipopt multi-start", "< 1 s"),
                            ("BM_LevelSetReversedVanDerPol/1", "the same with the NLopt cross-check", "< 1 s"),
                            ("BM_LevelSetCubic", "c* for the cubic 1-state system", ""),
                            ("BM_LevelSetRovLoop", "c* for the ROV loop (scenarios/rov-roa.yaml)", "")]:
    b = find("roa", name)
    solve_row(label, b, "roa_benchmark " + name, target,
              f" (c* = {c(b, 'c_star', '{:.6g}')})" if b else "")
for name, label in [("BM_RovValidation/10000/5", "10^4 sampled ROV event-triggered runs, c = 5"),
                    ("BM_RovValidation/10000/15", "10^4 sampled ROV event-triggered runs, c = 15")]:
    b = find("roa", name)
    if b is None:
        row(label, "< 2 min", "not run", "roa_benchmark " + name); continue
    row(label, "< 2 min", f"{fmt_t(t(b, 'real_time'))} wall ({c(b, 'ms_per_run', '{:.3f}')} ms per run, failures: {c(b, 'failures', '{:.0f}')})",
        "roa_benchmark " + name)

res = []
for name, label in [("Structured", "structured solve, 9-state random walk"),
                    ("SlicotFull", "SB02MD, 9-state random walk"),
                    ("StructuredRov", "structured solve, ROV's own sequence"),
                    ("SlicotRov", "SB02MD, ROV's own sequence")]:
    b = find("riccati", name)
    if b is None or "residual_max" not in b: continue
    res.append(f"| {label} | {b['residual_max']:.2g} | {b['residual_log10_mean']:.2f} | `riccati_benchmark {name}` |")

acc = []
for trig in ["Periodic", "Event"]:
    for rt in ["1e8", "1e9", "1e10"]:
        b = find("integration_accuracy", f"BM_{trig}_rtol{rt}")
        if b is None: continue
        acc.append(f"| {trig.lower()} | 1e-{rt[2:]} | {b['max_rel_err']:.2g} | {b['J_rel_err']:.2g} | "
                   f"{b['rhs_evals']:.0f} | {'yes' if b['same_tx'] == 1 else 'no'} |")

lines = [
    "# Performance table",
    "",
    "<!-- Generated by scripts/bench.sh; do not edit by hand. docs/performance.md explains the rows. -->",
    "",
    f"- machine: {header['cpu']}, {header['cores']} cores (/proc/cpuinfo); load average at start {header['load']}",
    f"- date: {header['start']} to {header['end']} (UTC)",
    f"- commit: {header['commit']} (HEAD of the build's source tree), CMAKE_BUILD_TYPE={header['build_type']}",
    f"- mode: {header['mode']}: {header['reps']} repetitions, `--benchmark_min_time={header['min_time']}`, random interleaving; "
    "times are the median over the repetitions (CPU time unless marked wall)",
    f"- command: `{header['invocation'].strip()}`",
    "",
    "| what | target | measured | benchmark (build/benchmarks/) |",
    "| --- | --- | --- | --- |",
    *rows,
    "",
    "## Riccati accuracy",
    "",
    "Relative residual of the full (na + nd)-state equation, one pass over each sequence outside the timed loop:",
    "",
    "| solver and sequence | residual_max | residual_log10_mean | benchmark |",
    "| --- | --- | --- | --- |",
    *res,
    "",
    "## Integration accuracy",
    "",
    "Paper scenario against a run at rtol = 1e-13, atol = 1e-15 (`integration_accuracy_benchmark`):",
    "largest relative deviation of any state over all output rows, relative error of J,",
    "right-hand-side evaluations, and whether the transmissions are the same.",
    "",
    "| trigger | rtol (atol = rtol/100) | max_rel_err | J_rel_err | rhs_evals | same transmissions |",
    "| --- | --- | --- | --- | --- | --- |",
    *acc,
    "",
]
tmp = out + ".partial"
with open(tmp, "w") as f:
    f.write("\n".join(lines))
os.replace(tmp, out)
print(f"bench.sh: wrote {out}", file=sys.stderr)
EOF
