#!/usr/bin/env bash
# Outputs never look complete unless they are: SIGTERM during a long Monte Carlo run and during
# plotting exits 143, stops gnuplot and leaves no .partial file and no summary; a rerun into an
# etsdre run's --out replaces that run's files, a foreign non-empty folder is refused (exit 2)
# unless --force; a write error is exit 2 with the errno text.
set -u
SRC=$1; BUILD=$2; ETSDRE=$3
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0; passed=0
ok() { passed=$((passed+1)); }
bad() { echo "FAIL $*"; fail=$((fail+1)); }
S=$SRC/scenarios/rov-paper.yaml
# wait_for FILE: polls until FILE exists (at most 60 s); no timing is asserted.
wait_for() { for _ in $(seq 600); do [ -e "$1" ] && return 0; sleep 0.1; done; return 1; }

# 1. SIGTERM during a long montecarlo run (one thread, many runs).
"$ETSDRE" montecarlo "$S" --runs 20000 --threads 1 --out "$tmp/mc" >"$tmp/mc.out" 2>"$tmp/mc.err" &
pid=$!
wait_for "$tmp/mc" || bad "montecarlo never created its folder"
sleep 1
kill -TERM "$pid"; wait "$pid"; rc=$?
[ "$rc" = 143 ] && ok || bad "montecarlo SIGTERM: exit $rc, expected 143: $(cat "$tmp/mc.err")"
grep -q "etsdre: interrupted by SIGTERM" "$tmp/mc.err" && ok || bad "montecarlo SIGTERM: no message: $(cat "$tmp/mc.err")"
left=$(find "$tmp/mc" -name '*.partial' -o -name summary.json -o -name runs.csv | wc -l)
[ "$left" = 0 ] && ok || bad "montecarlo SIGTERM left complete-looking or partial files: $(ls -R "$tmp/mc")"

# 2. SIGTERM while gnuplot draws: a stand-in gnuplot that has started its plot and hangs.
mkdir -p "$tmp/bin"
cat >"$tmp/bin/gnuplot" <<GP
#!/bin/sh
echo \$\$ > "$tmp/gnuplot.pid"
printf 'half a png' > tracking.png.partial
exec sleep 600
GP
chmod +x "$tmp/bin/gnuplot"
PATH="$tmp/bin:$PATH" "$ETSDRE" simulate "$S" --out "$tmp/sim" >"$tmp/sim.out" 2>"$tmp/sim.err" &
pid=$!
wait_for "$tmp/gnuplot.pid" || bad "the stand-in gnuplot never ran"
wait_for "$tmp/sim/tracking.png.partial"
kill -TERM "$pid"; wait "$pid"; rc=$?
[ "$rc" = 143 ] && ok || bad "plot SIGTERM: exit $rc, expected 143: $(cat "$tmp/sim.err")"
grep -q "interrupted by SIGTERM: removed 1 partial file(s)" "$tmp/sim.err" && ok || bad "plot SIGTERM message: $(cat "$tmp/sim.err")"
[ ! -e "$tmp/sim/tracking.png.partial" ] && [ ! -e "$tmp/sim/tracking.png" ] && [ ! -e "$tmp/sim/summary.json" ] && ok ||
  bad "plot SIGTERM left a partial plot or a summary: $(ls "$tmp/sim")"
gp=$(cat "$tmp/gnuplot.pid")
for _ in $(seq 50); do kill -0 "$gp" 2>/dev/null || break; sleep 0.1; done
kill -0 "$gp" 2>/dev/null && { bad "gnuplot ($gp) still runs after etsdre exited"; kill "$gp"; } || ok

# 3. A used --out folder. A rerun into a folder an etsdre run wrote (its .etsdre-outputs marker)
# replaces that run's files and keeps the user's own; a folder with other files is refused
# without --force; with --force only the new run's files remain.
"$ETSDRE" montecarlo "$S" --runs 2 --set simulation.t_final=4 --out "$tmp/used" >/dev/null 2>&1 || bad "montecarlo into a new folder"
[ -e "$tmp/used/runs.csv" ] && [ -e "$tmp/used/.etsdre-outputs" ] && ok || bad "montecarlo wrote no runs.csv or marker"
echo mine >"$tmp/used/notes.txt"
"$ETSDRE" simulate "$S" --set simulation.t_final=4 --out "$tmp/used" >/dev/null 2>"$tmp/used.err" || bad "rerun into an etsdre folder: $(cat "$tmp/used.err")"
[ ! -e "$tmp/used/runs.csv" ] && [ -e "$tmp/used/summary.json" ] && [ -e "$tmp/used/notes.txt" ] && ok ||
  bad "a rerun left the earlier run's files or removed the user's: $(ls "$tmp/used")"
grep -qx "summary.json" "$tmp/used/.etsdre-outputs" && ! grep -q "runs.csv\|notes.txt" "$tmp/used/.etsdre-outputs" && ok ||
  bad "the marker does not list exactly this run's files: $(cat "$tmp/used/.etsdre-outputs")"
mkdir -p "$tmp/other"; echo mine >"$tmp/other/notes.txt"
"$ETSDRE" simulate "$S" --set simulation.t_final=4 --out "$tmp/other" >/dev/null 2>"$tmp/other.err"; rc=$?
[ "$rc" = 2 ] && grep -q -- "--out '$tmp/other': the folder holds files that no etsdre run wrote" "$tmp/other.err" && ok ||
  bad "a foreign --out: exit $rc: $(cat "$tmp/other.err")"
[ -e "$tmp/other/notes.txt" ] && [ ! -e "$tmp/other/summary.json" ] && ok || bad "a refused run touched the folder"
"$ETSDRE" simulate "$S" --set simulation.t_final=4 --out "$tmp/other" --force >/dev/null 2>"$tmp/other.err" || bad "--force: $(cat "$tmp/other.err")"
[ ! -e "$tmp/other/notes.txt" ] && [ -e "$tmp/other/summary.json" ] && [ -e "$tmp/other/trajectory.csv" ] && ok ||
  bad "--force left the earlier files: $(ls "$tmp/other")"
[ -z "$(find "$tmp/used" "$tmp/other" -name '*.partial')" ] && ok || bad "partial files after a complete run"

# 4. A full disk: exit 2 with the errno text, no partial file left.
if [ -w /dev/full ]; then
  mkdir -p "$tmp/full"; ln -s /dev/full "$tmp/full/summary.json.partial"
  "$ETSDRE" simulate "$S" --set simulation.t_final=4 --out "$tmp/full" --force >/dev/null 2>"$tmp/full.err"; rc=$?
  [ "$rc" = 2 ] && grep -q "No space left on device" "$tmp/full.err" && ok || bad "full disk: exit $rc: $(cat "$tmp/full.err")"
  [ ! -e "$tmp/full/summary.json" ] && ok || bad "full disk: a summary.json was left"
fi

echo "outputs_cli: $passed passed, $fail failed"
[ "$fail" = 0 ]
