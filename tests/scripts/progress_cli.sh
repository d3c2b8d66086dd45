#!/usr/bin/env bash
# `--progress` with stderr a file: a small montecarlo writes plain lines (no carriage return,
# no escape sequence), counts that never decrease and end at the total, and at most one line a
# second plus the last; without --progress nothing is printed on stderr. A small tune and roa
# print their phases' lines too (roa: c* before the certificate and the validation).
# Usage: bash progress_cli.sh SRC_DIR BUILD_DIR ETSDRE_EXE
set -u
src=$1
exe=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}
runs=6
start=$(date +%s)
"$exe" montecarlo "$src/scenarios/rov-paper.yaml" --runs $runs --threads 2 --progress \
  --set simulation.t_final=20 --out "$tmp/mc" >"$tmp/out" 2>"$tmp/log" ||
  fail "montecarlo --progress: exit $?: $(cat "$tmp/log")"
elapsed=$(($(date +%s) - start))
grep -q $'\r' "$tmp/log" && fail "carriage return in piped progress"
grep -q $'\033' "$tmp/log" && fail "escape sequence in piped progress"
grep -E '^montecarlo: runs [0-9]+/[0-9]+' "$tmp/log" >"$tmp/lines" || fail "no progress line: $(cat "$tmp/log")"
prev=-1
while read -r line; do
  count=$(echo "$line" | sed -E 's#^montecarlo: runs ([0-9]+)/([0-9]+).*#\1 \2#')
  done_=${count% *}
  total=${count#* }
  [ "$total" -eq "$runs" ] || fail "total $total, expected $runs: $line"
  [ "$done_" -ge "$prev" ] || fail "count decreased: $prev then $done_"
  prev=$done_
done <"$tmp/lines"
[ "$prev" -eq "$runs" ] || fail "last count $prev, expected $runs"
lines=$(wc -l <"$tmp/lines")
[ "$lines" -le $((elapsed + 2)) ] || fail "$lines lines in $elapsed s (at most one a second + the last)"
"$exe" montecarlo "$src/scenarios/rov-paper.yaml" --runs 2 --set simulation.t_final=5 \
  --out "$tmp/mc2" >"$tmp/out2" 2>"$tmp/log2" || fail "montecarlo: exit $?"
[ -s "$tmp/log2" ] && fail "montecarlo without --progress printed on stderr: $(cat "$tmp/log2")"
# tune and roa piped: plain lines with their phase's counts; roa prints c* before the
# certificate and the validation.
clean() {
  grep -q $'\r' "$1" && fail "$2: carriage return in piped progress"
  grep -q $'\033' "$1" && fail "$2: escape sequence in piped progress"
}
"$exe" tune "$src/scenarios/rov-tune.yaml" --threads 2 --progress --set tune.search.explore=8 \
  --set tune.search.local_evaluations=4 --set tune.search.rounds=1 --set tune.front.points=2 \
  --set simulation.t_final=10 --out "$tmp/tune" >"$tmp/tout" 2>"$tmp/tlog" ||
  fail "tune --progress: exit $?: $(cat "$tmp/tlog")"
clean "$tmp/tlog" tune
grep -qE '^tune: [a-z_ ]+ evaluations [0-9]+/[0-9]+, front [0-9]+, best ' "$tmp/tlog" ||
  fail "tune: no progress line: $(cat "$tmp/tlog")"
"$exe" roa "$src/scenarios/roa/cubic.yaml" --progress --set roa.validation.samples_at_c_star=50 \
  --set roa.validation.samples_per_level=50 --set roa.validation.final_samples=50 \
  --out "$tmp/roa" >"$tmp/rout" 2>"$tmp/rlog" || fail "roa --progress: exit $?: $(cat "$tmp/rlog")"
clean "$tmp/rlog" roa
grep -nE '^roa: level set: c\* = ' "$tmp/rlog" | head -1 | cut -d: -f1 >"$tmp/rc"
grep -nE '^roa: validation runs [0-9]+/[0-9]+' "$tmp/rlog" | head -1 | cut -d: -f1 >"$tmp/rv"
if [ -s "$tmp/rc" ] && [ -s "$tmp/rv" ]; then
  [ "$(cat "$tmp/rc")" -lt "$(cat "$tmp/rv")" ] || fail "roa: c* not printed before the validation"
else
  fail "roa: no c* line or no validation line: $(cat "$tmp/rlog")"
fi
grep -qE '^roa: certificate, c = [0-9.e+-]+, [0-9]+ boxes' "$tmp/rlog" ||
  fail "roa: no certificate progress: $(cat "$tmp/rlog")"
"$exe" montecarlo --help | grep -qF -- "--progress" || fail "--progress not in montecarlo --help"
for sub in tune roa reproduce-paper care; do
  "$exe" "$sub" --help | grep -qF -- "--progress" || fail "--progress not in $sub --help"
done
if [ "$failures" -ne 0 ]; then
  echo "$failures failure(s)"
  exit 1
fi
echo "progress_cli: all checks passed ($lines lines in $elapsed s)"
