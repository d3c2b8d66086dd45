#!/usr/bin/env bash
# The plots explain themselves: every state and input with its name and unit, the input bounds
# and the trigger threshold drawn, eta's spikes clipped and marked, names printed as written
# (no enhanced text), the ROA domain box and levels, a plot for the 1-D ROA. Checks the gnuplot
# scripts each command writes next to its PNGs (cheap: short runs).
set -u
SRC=$(realpath "$1"); ETSDRE=$(realpath "$3")
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0; passed=0
run() {  # run NAME -- command...
  local name=$1; shift 2
  if ! "$@" >"$tmp/out" 2>"$tmp/err"; then echo "FAIL $name: exit $?"; cat "$tmp/err"; fail=$((fail+1)); return 1; fi
  if grep -q "gnuplot failed" "$tmp/out" "$tmp/err"; then echo "FAIL $name: a plot failed"; cat "$tmp/err"; fail=$((fail+1)); return 1; fi
}
has() {  # has NAME FILE FIXED_STRING: the file holds the string
  if grep -qF -- "$3" "$2"; then passed=$((passed+1)); else echo "FAIL $1: '$3' not in $2"; fail=$((fail+1)); fi
}
hasnt() {  # hasnt NAME FILE FIXED_STRING
  if grep -qF -- "$3" "$2"; then echo "FAIL $1: '$3' in $2"; fail=$((fail+1)); else passed=$((passed+1)); fi
}
png() {  # png NAME FILE...
  local name=$1; shift
  for f in "$@"; do
    if [ -s "$f" ]; then passed=$((passed+1)); else echo "FAIL $name: $f missing"; fail=$((fail+1)); fi
  done
}

# A name gnuplot's enhanced text would misread (_ ^ { } @ \ and quotes); YAML's \n is a newline.
{ printf '%s\n' 'name: "my_rov^2 {x} @m \\ it'"'"'s \"q\"\nnext"'
  grep -v '^name:' "$SRC/scenarios/rov-paper.yaml"; } > "$tmp/named.yaml"
R=$tmp/rov
run rov -- "$ETSDRE" simulate "$tmp/named.yaml" --out "$R"
png rov "$R/tracking.png" "$R/states.png" "$R/input.png" "$R/eta.png"
for g in tracking states input eta; do
  has "$g terminal" "$R/$g.gp" "noenhanced font"
  hasnt "$g terminal" "$R/$g.gp" " enhanced font"
done
# The name as written: the quote doubled, the newline a space, nothing else touched.
has "name" "$R/tracking.gp" "'my_rov^2 {x} @m \\ it''s \"q\" next: tracked states and reference' noenhanced"
has "states name" "$R/states.gp" "'my_rov^2 {x} @m \\ it''s \"q\" next: plant states' noenhanced"
# Every ROV state with its unit (angles in degrees, as in the paper's figures), one panel each.
for l in "'w [m/s]'" "'q [deg/s]'" "'z [m]'" "'theta [deg]'"; do has "states unit" "$R/states.gp" "set ylabel $l noenhanced"; done
has "states layout" "$R/states.gp" "set multiplot layout 4,1"
has "states reference" "$R/states.gp" "title 'reference'"
# The fin in degrees with its +-45 deg bounds dashed.
has "input unit" "$R/input.gp" "set ylabel 'fin_angle [deg]' noenhanced"
has "input bound" "$R/input.gp" "45 with lines dt 2 lw 1.5 lc rgb 'black' title 'bound +-45 deg'"
has "input bound" "$R/input.gp" ", -45 with lines dt 2"
has "input degrees" "$R/input.gp" "*57.29577951)"
has "tracking unit" "$R/tracking.gp" "set ylabel 'depth z [m]'"
# eta: the static rule's threshold, and the first sample's spike (75.7, the rest below 26)
# clipped at the top and marked.
has "eta threshold" "$R/eta.gp" "0 with lines dt 2 lw 2 lc rgb 'black' title 'threshold: transmit when eta >= 0'"
has "eta clipped" "$R/eta.gp" "1 above (max 75.74)"
has "eta marker" "$R/eta.gp" "title 'clipped above (1)'"
python3 - "$R/samples.csv" "$R/eta.gp" <<'PY' && passed=$((passed+1)) || { echo "FAIL eta range"; fail=$((fail+1)); }
import csv, re, sys
eta = sorted(float(r["eta"]) for r in csv.DictReader(open(sys.argv[1])))
gp = open(sys.argv[2]).read()
lo, hi = map(float, re.search(r"set yrange \[([^:]+):([^\]]+)\]", gp).groups())
clip = float(re.search(r"\$2 > ([0-9.e+-]+) \?", gp).group(1))
# The clip level lies inside the range, above all but the one spike.
assert lo < clip < hi and eta[-2] <= clip < eta[-1], (lo, clip, hi, eta[-3:])
PY

# The other rules draw their own threshold quantity.
run dynamic -- "$ETSDRE" simulate "$SRC/scenarios/rov-paper.yaml" --set simulation.t_final=4 \
  --set controller.trigger_rule=dynamic --set controller.trigger_theta=2 --out "$tmp/dyn"
has "dynamic threshold" "$tmp/dyn/eta.gp" "'samples.csv' using 1:(\$7/2) skip 1 with steps"
has "dynamic column" "$tmp/dyn/samples.csv" "gamma_star,trigger_decrease,trigger_nu"
run mixed -- "$ETSDRE" simulate "$SRC/scenarios/rov-paper.yaml" --set simulation.t_final=4 \
  --set controller.trigger_rule=mixed --set controller.trigger_floor=0.5 --out "$tmp/mix"
has "mixed threshold" "$tmp/mix/eta.gp" "0.5*exp(-0.0002*x) with lines dt 2"
run periodic -- "$ETSDRE" simulate "$SRC/scenarios/rov-paper.yaml" --set simulation.t_final=4 \
  --set controller.trigger=periodic --out "$tmp/per"
run predictive -- "$ETSDRE" simulate "$SRC/scenarios/rov-paper.yaml" --set simulation.t_final=4 \
  --set controller.trigger_rule=predictive --out "$tmp/pred"
has "predictive panel" "$tmp/pred/eta.gp" "set multiplot layout 2,1"
has "predictive data" "$tmp/pred/eta.gp" '$predicted using 1:3 with steps dt 2 lw 2'
has "predictive title" "$tmp/pred/eta.gp" "transmit when V_h > V_e,i + sigma (V_c - V_e,i) + eps T exp(-2 alpha t_i), sigma = 0.35"
# The datablock's threshold is V_e,i + sigma (V_c - V_e,i) (eps = 0) of samples.csv, and a row
# transmits exactly where V_h exceeds it.
/usr/bin/python3 - "$tmp/pred/samples.csv" "$tmp/pred/eta.gp" <<'PY' && passed=$((passed+1)) || { echo "FAIL predictive threshold"; fail=$((fail+1)); }
import csv, sys
rows = {float(r["t"]): r for r in csv.DictReader(open(sys.argv[1]))}
gp = open(sys.argv[2]).read()
block = gp.split("$predicted << EOD\n")[1].split("EOD")[0].split()
assert len(block) > 10, len(block)
for line in block:
    t, vh, bound, tx = line.split(",")
    r = rows[float(t)]
    v, vc = float(r["trigger_v"]), float(r["trigger_v_candidate"])
    assert abs(float(bound) - (v + 0.35 * (vc - v))) <= 1e-9 * abs(float(bound)), line
    assert float(vh) == float(r["trigger_v_held"]), line
    assert int(tx) == int(r["transmitted"]) == (float(vh) > float(bound)), line
PY
png rules "$tmp/dyn/eta.png" "$tmp/mix/eta.png" "$tmp/per/eta.png" "$tmp/pred/eta.png"
has "periodic note" "$tmp/per/eta.gp" "periodic: every sample transmits"

# The pendulum: SI units, an input bound in N m.
run pendulum -- "$ETSDRE" simulate "$SRC/scenarios/pendulum.yaml" --set simulation.t_final=2 --out "$tmp/pen"
has "pendulum input" "$tmp/pen/input.gp" "title 'bound +-3 N m'"
has "pendulum states" "$tmp/pen/states.gp" "set ylabel 'omega [rad/s]' noenhanced"
has "pendulum states" "$tmp/pen/states.gp" "set ylabel 'theta [rad]' noenhanced"

# Monte Carlo: the nominal run drawn last (on top), outcomes in the legend.
run montecarlo -- "$ETSDRE" montecarlo "$SRC/scenarios/rov-paper.yaml" --runs 3 --spread 0.3 --seed 1 \
  --set simulation.t_final=6 --threads 1 --out "$tmp/mc"
png montecarlo "$tmp/mc/montecarlo.png"
tail -1 "$tmp/mc/montecarlo.gp" | grep -qE "title 'nominal plant'$" && passed=$((passed+1)) || { echo "FAIL montecarlo: nominal not last"; fail=$((fail+1)); }
has "montecarlo terminal" "$tmp/mc/montecarlo.gp" "noenhanced font"

# ROA: the 1-D cubic has a plot (V against x, c*, the certified interval); a 2-D slice has the
# domain box and the levels tried.
run cubic -- "$ETSDRE" roa "$SRC/scenarios/roa/cubic.yaml" --out "$tmp/cubic"
png cubic "$tmp/cubic/roa_v_x.png"
has "cubic c*" "$tmp/cubic/roa_v_x.gp" "title 'V = c* (optimized) = 1'"
has "cubic certified" "$tmp/cubic/roa_v_x.gp" "title 'V = c certified (interval arithmetic) = 0.999'"
has "cubic interval" "$tmp/cubic/roa_v_x.gp" "set arrow from -0.9994998724,-0.72 to 0.9994998724,-0.72"
run vdp -- "$ETSDRE" roa "$SRC/scenarios/roa/vanderpol-reversed.yaml" --out "$tmp/vdp"
png vdp "$tmp/vdp/roa_slice_x1_x2.png"
has "vdp domain" "$tmp/vdp/roa_slice_x1_x2.gp" "-4,-4"
has "vdp domain" "$tmp/vdp/roa_slice_x1_x2.gp" "title 'domain D of the search'"
has "vdp levels" "$tmp/vdp/roa_slice_x1_x2.gp" "title 'levels sampled, rejected'"
has "vdp certified" "$tmp/vdp/roa_slice_x1_x2.gp" "title 'V = c certified (interval arithmetic)'"
has "vdp units" "$tmp/vdp/roa_slice_x1_x2.gp" "set xlabel 'x1 [1]' noenhanced"
blocks=$(grep -c '^# V = ' "$tmp/vdp/levels_x1_x2.dat")
[ "$blocks" -ge 5 ] && passed=$((passed+1)) || { echo "FAIL vdp: $blocks level curves"; fail=$((fail+1)); }

# A fitted V: its seed quadratic's levels (c0* and the training region) drawn with it.
run fitted -- "$ETSDRE" roa "$SRC/scenarios/roa/vanderpol-reversed-fitted.yaml" --no-validate \
  --out "$tmp/fit"
png fitted "$tmp/fit/roa_slice_x1_x2.png"
has "fitted seed" "$tmp/fit/roa_slice_x1_x2.gp" "title 'seed V0 (Lyapunov eq.) = its c0* = 2.30448'"
has "fitted training" "$tmp/fit/roa_slice_x1_x2.gp" "title 'fit training region V0 = 1.5 c0*'"

echo "plots_cli: $passed passed, $fail failed"
exit "$fail"
