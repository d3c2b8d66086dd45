#!/usr/bin/env bash
# Hostile text never runs a command: scenario names and output paths built to break out of a
# gnuplot string (quote, newline, backquote, system(), @macro) or of a shell line ($(...), ;)
# reach gnuplot only as quoted data and no shell at all; the plots are still written.
set -u
SRC=$(realpath "$1"); BUILD=$(realpath "$2"); ETSDRE=$(realpath "$3")
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
mark="$tmp/marks"; mkdir -p "$mark"
cd "$tmp" || exit 1

run() {  # run NAME -- command...
  local name=$1; shift 2
  "$@" >"$tmp/out" 2>"$tmp/err"; local rc=$?
  if [ "$rc" -ne 0 ]; then
    echo "FAIL $name: exit $rc"; cat "$tmp/err"; fail=$((fail+1)); return 1
  fi
  if grep -q "plot_error\|gnuplot failed" "$tmp/out" "$tmp/err"; then
    echo "FAIL $name: a plot failed"; cat "$tmp/err"; fail=$((fail+1)); return 1
  fi
}
pngs() {  # pngs NAME DIR FILE...
  local name=$1 dir=$2; shift 2
  for f in "$@"; do
    [ -s "$dir/$f" ] || { echo "FAIL $name: $f missing or empty in $dir"; ls -la "$dir"; fail=$((fail+1)); }
  done
  if grep -q '"plot_error"' "$dir"/*.json 2>/dev/null; then
    echo "FAIL $name: plot_error recorded"; fail=$((fail+1))
  fi
}

# A scenario whose name tries every way out of a gnuplot string: a quote, an escaped newline
# (YAML turns it into a real one), a backquote, system(), a macro, a double quote.
name_line=$(cat <<'YAML'
name: "x' ; system('touch MARK/n1') ; print 'a\nset output 'MARK/n2.png'\n`touch MARK/n3` @PWN \"; system(\"touch MARK/n4\")"
YAML
)
{ echo "${name_line//MARK/$mark}"; grep -v '^name:' "$SRC/scenarios/rov-paper.yaml"; } > "$tmp/hostile.yaml"
grep -q "^name: \"x'" "$tmp/hostile.yaml" || { echo "FAIL setup: name not replaced"; exit 1; }

# Output folders that try every way out of a shell line.
out1="$tmp/o/bob's run \$(touch $mark/p1) \`touch $mark/p2\`"
out2="$tmp/o/';touch $mark/p3;'\";touch $mark/p4;\""

run simulate-name -- "$ETSDRE" simulate "$tmp/hostile.yaml" --set simulation.t_final=4 --out "$tmp/sim"
pngs simulate-name "$tmp/sim" tracking.png states.png input.png eta.png
# Text enhanced mode or a backslash escape would misread: _ ^ { } @ and a backslash before a
# quote (single-quoted gnuplot strings have no escapes, so the quote stays doubled) and newlines.
name2_line=$(cat <<'YAML'
name: "fin_angle^2 {x} @PWN \\' ; system('touch MARK/n5') ; print '\n\\\nset output 'MARK/n6.png'"
YAML
)
{ echo "${name2_line//MARK/$mark}"; grep -v '^name:' "$SRC/scenarios/rov-paper.yaml"; } > "$tmp/hostile2.yaml"
run simulate-name2 -- "$ETSDRE" simulate "$tmp/hostile2.yaml" --set simulation.t_final=4 --out "$tmp/sim2"
pngs simulate-name2 "$tmp/sim2" tracking.png states.png input.png eta.png
grep -qF "set title 'fin_angle^2 {x} @PWN \\'' ; system(''touch $mark/n5'') ; print '' \\ set output ''$mark/n6.png'': tracked states and reference' noenhanced" "$tmp/sim2/tracking.gp" ||
  { echo "FAIL simulate-name2: title not quoted as expected"; grep title "$tmp/sim2/tracking.gp"; fail=$((fail+1)); }
for g in "$tmp/sim2"/*.gp; do
  grep -q "^set terminal pngcairo .* noenhanced" "$g" || { echo "FAIL simulate-name2: $g has enhanced text"; fail=$((fail+1)); }
done
run simulate-path -- "$ETSDRE" simulate "$SRC/scenarios/rov-paper.yaml" --set simulation.t_final=4 --out "$out1"
pngs simulate-path "$out1" tracking.png input.png eta.png
run montecarlo-path -- "$ETSDRE" montecarlo "$tmp/hostile.yaml" --runs 2 --spread 0.1 --seed 1 --set simulation.t_final=4 --out "$out2"
pngs montecarlo-path "$out2" montecarlo.png
run reproduce-path -- "$ETSDRE" reproduce-paper --runs 2 --out "$out2/paper"
pngs reproduce-path "$out2/paper" fig3_depth.png fig4_fin.png fig5_eta.png fig7/tracking.png
run roa-path -- "$ETSDRE" roa "$SRC/scenarios/roa/vanderpol-reversed.yaml" --out "$out1/roa"
ls "$out1/roa"/roa_slice_*.png >/dev/null 2>&1 || { echo "FAIL roa-path: no slice plot"; fail=$((fail+1)); }
run roa-1d-path -- "$ETSDRE" roa "$SRC/scenarios/roa/cubic.yaml" --out "$out2/roa"
pngs roa-1d-path "$out2/roa" roa_v_x.png

if [ -n "$(ls -A "$mark")" ]; then
  echo "FAIL: a command ran: $(ls -A "$mark")"; fail=$((fail+1))
fi
[ "$fail" -eq 0 ] && echo "hostile_plots: all passed"
exit "$fail"
