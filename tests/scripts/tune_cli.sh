#!/usr/bin/env bash
# `etsdre tune` from the command line: a small front on the ROV scenario; files written
# (pareto.csv, pareto.json, points/*.yaml, references/*.yaml, pareto.png); the front is
# non-dominated; each point's scenario, rerun with `etsdre simulate`, reproduces its cost,
# transmissions and MSE exactly; strict errors for a bad tune: section (exit 2).
set -u
SRC=$1; BUILD=$2; ETSDRE=$3
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0; passed=0
check() {  # check NAME EXPECTED_STATUS PATTERN -- command...
  local name=$1 want=$2 pat=$3; shift 4
  "$@" >"$tmp/out" 2>"$tmp/err"; local got=$?
  if [ "$got" != "$want" ]; then echo "FAIL $name: exit $got, expected $want"; cat "$tmp/out" "$tmp/err"; fail=$((fail+1)); return; fi
  if [ -n "$pat" ] && ! grep -qE "$pat" "$tmp/out" "$tmp/err"; then
    echo "FAIL $name: no match for /$pat/"; cat "$tmp/out" "$tmp/err"; fail=$((fail+1)); return; fi
  passed=$((passed+1))
}
S=$SRC/scenarios/rov-tune.yaml
SMALL=(--set tune.search.explore=32 --set tune.search.local_evaluations=10 --set tune.search.rounds=1
       --set tune.front.points=4 --set tune.front.min_rate=0.3 --set simulation.t_final=20
       --set "reference=[{state: z, type: steps, initial: -1.5, steps: [{t: 8, by: -1}]}]")

check tune 0 "non-dominated designs" -- "$ETSDRE" tune "$S" "${SMALL[@]}" --out "$tmp/t"
for f in pareto.csv pareto.json references.csv pareto.png points/pareto-01.yaml references/periodic.yaml references/sigma-0.35.yaml; do
  if [ -s "$tmp/t/$f" ]; then passed=$((passed+1)); else echo "FAIL tune: $f missing"; fail=$((fail+1)); fi
done
ls -R "$tmp/t" | grep -q partial && { echo "FAIL tune: partial file left"; fail=$((fail+1)); }

# Non-dominated front, and each scenario reproduces its point under `etsdre simulate`.
python3 - "$tmp/t" "$ETSDRE" <<'PY' && passed=$((passed+1)) || { echo "FAIL front/reproduction"; fail=$((fail+1)); }
import csv, json, subprocess, sys
d, exe = sys.argv[1], sys.argv[2]
j = json.load(open(d + "/pareto.json"))
rows = list(csv.DictReader(open(d + "/pareto.csv")))
assert len(rows) == len(j["front"]) >= 1, (len(rows), len(j["front"]))
for k in ["sigma", "gamma_ratio", "Q", "cost", "reduction_percent", "mse", "transmissions"]:
    assert k in rows[0], k
pts = [(float(r["rate"]), float(r["objective"])) for r in rows]
for a in pts:
    for b in pts:
        assert not (a[0] <= b[0] and a[1] <= b[1] and a != b), ("dominated", a, b)
for p in j["front"] + j["references"]:
    out = d + "/rerun-" + p["label"].replace("=", "-")
    subprocess.run([exe, "simulate", d + "/" + p["scenario"], "--out", out], check=True,
                   stdout=subprocess.DEVNULL)
    s = json.load(open(out + "/summary.json"))
    assert s["transmissions"] == p["transmissions"], (p["label"], s["transmissions"], p["transmissions"])
    assert s["cost"] == p["cost_design"], (p["label"], s["cost"], p["cost_design"])
    assert s["mse"] == p["mse"], (p["label"], s["mse"], p["mse"])
print("front of", len(rows), "points reproduced")
PY

# Same front whatever the thread count.
check tune-1-thread 0 "" -- "$ETSDRE" tune "$S" "${SMALL[@]}" --threads 1 --out "$tmp/t1"
if cmp -s "$tmp/t/pareto.csv" "$tmp/t1/pareto.csv"; then passed=$((passed+1)); else echo "FAIL: front depends on the thread count"; diff "$tmp/t/pareto.csv" "$tmp/t1/pareto.csv"; fail=$((fail+1)); fi

# Bad input: exit 2 with file, key and expectation.
check bad-key 2 "key 'tune.parameters.sigmaa': unknown key" -- "$ETSDRE" tune "$S" --set tune.parameters.sigmaa=0.3 --out "$tmp/bad"
check bad-range 2 "key 'tune.parameters.sigma.max': expected a number in \(0, 1\]" -- "$ETSDRE" tune "$S" --set tune.parameters.sigma.max=2 --out "$tmp/bad"
check bad-type 2 "key 'tune.front.points': expected an integer" -- "$ETSDRE" tune "$S" --set tune.front.points=many --out "$tmp/bad"
check no-tune 2 "key 'tune': is required" -- "$ETSDRE" tune "$SRC/scenarios/rov-paper.yaml" --out "$tmp/bad"

echo "$passed passed, $fail failed"
[ "$fail" = 0 ]
