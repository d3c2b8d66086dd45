#!/usr/bin/env bash
# `etsdre simulate`, `montecarlo` and `reproduce-paper` from the command line: files written,
# exit statuses (0 ok, 2 bad input, 3 verdict) and messages naming file, key and expectation.
set -u
SRC=$1; BUILD=$2; ETSDRE=$3
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0; passed=0
check() {  # check NAME EXPECTED_STATUS PATTERN -- command...
  local name=$1 want=$2 pat=$3; shift 4
  "$@" >"$tmp/out" 2>"$tmp/err"; local got=$?
  if [ "$got" != "$want" ]; then echo "FAIL $name: exit $got, expected $want"; cat "$tmp/err"; fail=$((fail+1)); return; fi
  if [ -n "$pat" ] && ! grep -qE "$pat" "$tmp/out" "$tmp/err"; then
    echo "FAIL $name: no match for /$pat/"; cat "$tmp/out" "$tmp/err"; fail=$((fail+1)); return; fi
  passed=$((passed+1))
}
S=$SRC/scenarios/rov-paper.yaml

check simulate 0 "225 samples" -- "$ETSDRE" simulate "$S" --out "$tmp/sim"
for f in summary.json trajectory.csv samples.csv tracking.png input.png eta.png; do
  [ -s "$tmp/sim/$f" ] || { echo "FAIL simulate: $f missing"; fail=$((fail+1)); }
done
ls "$tmp/sim" | grep -q partial && { echo "FAIL simulate: partial file left"; fail=$((fail+1)); }
python3 - "$tmp/sim" <<'PY' || fail=$((fail+1))
import csv, json, sys
d = sys.argv[1]
s = json.load(open(d + "/summary.json"))
for k in ["samples", "transmissions", "reduction_percent", "cost", "cost_u", "mse", "max_abs_fin_deg",
          "gamma_used", "infeasible_samples", "status", "message", "scenario"]:
    assert k in s, k
assert s["status"] == "ok" and s["samples"] == 225
assert abs(s["reduction_percent"] - 100 * (1 - s["transmissions"] / 225)) < 1e-9
rows = list(csv.reader(open(d + "/trajectory.csv")))
head = rows[0]
for c in ["t", "w", "q", "z", "theta", "ref_z", "applied_fin_angle", "eta", "transmitted"]:
    assert c in head, c
assert sum(int(float(r[head.index("transmitted")])) for r in rows[1:]) == s["transmissions"]
assert s["scenario"]["controller"]["sigma"] == 0.35
PY
check set-override 0 "" -- "$ETSDRE" simulate "$S" --set controller.sigma=0.9 --set controller.trigger=periodic --out "$tmp/sim2"
grep -q '"transmissions": 225' "$tmp/sim2/summary.json" || { echo "FAIL --set periodic"; fail=$((fail+1)); }

# Bad input: exit 2, message names the file and the key.
check unknown-key 2 "rov-paper.yaml: key 'controller.sigmaa': unknown key" -- "$ETSDRE" simulate "$S" --set controller.sigmaa=1 --out "$tmp/x"
check out-of-range 2 "key 'controller.sigma': expected a number in \(0, 1\]" -- "$ETSDRE" simulate "$S" --set controller.sigma=2 --out "$tmp/x"
check wrong-dimension 2 "key 'plant.initial_state': expected a list of 4 numbers" -- "$ETSDRE" simulate "$S" --set "plant.initial_state=[1,2]" --out "$tmp/x"
check wrong-type 2 "key 'controller.R': expected a positive number" -- "$ETSDRE" simulate "$S" --set controller.R=ten --out "$tmp/x"
check missing-file 2 "nope.yaml: cannot open" -- "$ETSDRE" simulate "$tmp/nope.yaml" --out "$tmp/x"
printf 'model: [unclosed\n' > "$tmp/bad.yaml"
check bad-yaml 2 "bad.yaml: not valid YAML" -- "$ETSDRE" simulate "$tmp/bad.yaml" --out "$tmp/x"
check bad-plugin 2 "model.plugin" -- "$ETSDRE" simulate "$S" --set model.name= --set model.plugin=/nonexistent/libx.so --out "$tmp/x"
check no-subcommand 2 "" -- "$ETSDRE"
check bad-flag 2 "" -- "$ETSDRE" simulate "$S" --frobnicate
# Numerical verdict: the printed gamma = 1 has no admissible solution: exit 3 with the reason.
check gamma-one 3 "no admissible solution .* t = 0 s" -- "$ETSDRE" simulate "$S" --set controller.gamma=1 --set controller.on_infeasible=fail --out "$tmp/g1"
grep -q '"status": "infeasible"' "$tmp/g1/summary.json" || { echo "FAIL gamma-one summary status"; fail=$((fail+1)); }
check help 0 "SCENARIO|scenario" -- "$ETSDRE" simulate --help
check version 0 "etsdre [0-9]" -- "$ETSDRE" --version

# Monte Carlo with a few runs.
check montecarlo 0 "montecarlo: tracked [0-9]+ of 4 runs" -- "$ETSDRE" montecarlo "$S" --runs 4 --spread 0.2 --seed 3 --out "$tmp/mc"
python3 - "$tmp/mc" <<'PY' || fail=$((fail+1))
import csv, json, sys
d = sys.argv[1]
rows = list(csv.DictReader(open(d + "/runs.csv")))
assert len(rows) == 4
for k in ["seed", "mse", "transmissions", "status", "W"]:
    assert k in rows[0], k
s = json.load(open(d + "/summary.json"))
assert s["runs"] == 4
PY
check montecarlo-bad-group 2 "not a parameter" -- "$ETSDRE" montecarlo "$S" --runs 2 --common-factor W,Wx --out "$tmp/mc2"

# The paper reproduction with a small Monte Carlo.
check reproduce 0 "report" -- "$ETSDRE" reproduce-paper --runs 4 --out "$tmp/rp"
for f in report.md fig3_depth.png fig4_fin.png fig5_eta.png table3/table3.csv gamma/gamma_sweep.csv \
         gamma/paper_coordinates_x0.csv fig6/runs.csv fig6/montecarlo.png fig7/tracking.png; do
  [ -s "$tmp/rp/$f" ] || { echo "FAIL reproduce: $f missing"; fail=$((fail+1)); }
done
grep -q "imaginary_axis" "$tmp/rp/report.md" || { echo "FAIL reproduce: gamma = 1 verdict not reported"; fail=$((fail+1)); }

echo "$passed passed, $fail failed"
[ "$fail" -eq 0 ]
