#!/usr/bin/env bash
# etsdre roa end to end: files, roa.json fields, exit statuses. Usage: roa_cli.sh SRC BUILD ETSDRE
set -u
SRC=$1; BUILD=$2; EXE=$3
OUT=$(mktemp -d "${TMPDIR:-/tmp}/roa_cli.XXXXXX")
trap 'rm -rf "$OUT"' EXIT
pass=0; fail=0
check() {  # check NAME COMMAND...
  local name=$1; shift
  if "$@" > "$OUT/last.log" 2>&1; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL: $name"; cat "$OUT/last.log"; fi
}
json() {  # json FILE PYTHON-EXPRESSION-ON-d (must be true)
  python3 -c "import json,sys,math; d=json.load(open('$1')); sys.exit(0 if ($2) else 1)"
}
small="--set roa.validation.samples_at_c_star=200 --set roa.validation.samples_per_level=100 --set roa.validation.final_samples=200"

# cubic: c* = 1 exactly
check "cubic runs" "$EXE" roa "$SRC/scenarios/roa/cubic.yaml" --out "$OUT/cubic" $small
check "cubic c* = 1" json "$OUT/cubic/roa.json" "abs(d['c_star'] - 1) < 1e-7 and abs(abs(d['minimizer'][0]) - 1) < 1e-7"
# sampling may miss the thin shell of failures just past V = 1: allow 1 %
check "cubic validated" json "$OUT/cubic/roa.json" "d['validated'] and d['samples'] == 200 and d['samples_converged'] == 200 and d['sampled']['c_validated'] <= 1.01"

# reversed Van der Pol: fields of interfaces.md, plots, true boundary
check "vdp runs" "$EXE" roa "$SRC/scenarios/roa/vanderpol-reversed.yaml" --out "$OUT/vdp" $small
check "vdp fields" json "$OUT/vdp/roa.json" "all(k in d for k in ['c_star','minimizer','candidate','samples','samples_converged','validated','confidence','optimized','certificate','scenario'])"
check "vdp c*" json "$OUT/vdp/roa.json" "abs(d['c_star'] - 2.3044775666) < 1e-5 and d['candidate']['kind'] == 'lyapunov_equation' and d['level_set']['starts_agreed'] >= 2 and abs(d['level_set']['nlopt']['c_star'] - d['c_star']) < 1e-6"
check "vdp statement" json "$OUT/vdp/roa.json" "'3/N' in d['confidence']['statement'] and 'not a proof' in d['confidence']['statement'] and 'not proven' in d['optimized'] and d['certificate']['ran'] and d['certificate']['statement'].startswith('Certified')"
check "vdp boundary" json "$OUT/vdp/roa.json" "d['true_boundary']['computed'] and d['true_boundary']['min_V_on_boundary'] > d['c_star']"
check "vdp plot" test -s "$OUT/vdp/roa_slice_x1_x2.png"
check "vdp samples.csv" bash -c "head -1 '$OUT/vdp/samples.csv' | grep -q '^x1,x2,V,converged,set$'"

# ROV loop: continuous-time c* and a small sampled validation
check "rov runs" "$EXE" roa "$SRC/scenarios/rov-roa.yaml" --out "$OUT/rov" --set roa.validation.samples_at_c_star=20 --set roa.validation.samples_per_level=20 --set roa.validation.bisection_steps=2 --set roa.validation.final_samples=20 --set roa.level_set.starts=4 --set roa.level_set.nlopt_max_evaluations=200
check "rov fields" json "$OUT/rov/roa.json" "d['c_star'] > 0 and len(d['equilibrium']) == 5 and d['coordinates'][2] == 'e_z' and d['samples'] == 20"
check "rov plots" test -s "$OUT/rov/roa_slice_e_z_e_w.png"

# exit statuses
"$EXE" roa "$SRC/scenarios/roa/cubic.yaml" --out "$OUT/bad" --set roa.level_set.r_mn=1 > "$OUT/bad.log" 2>&1
rc=$?
check "unknown key exits 2" test $rc -eq 2
check "unknown key message" grep -q "key 'roa.level_set.r_mn': unknown key" "$OUT/bad.log"
"$EXE" roa "$SRC/scenarios/roa/cubic.yaml" --out "$OUT/bad2" --set roa.validation.confidence=2 > "$OUT/bad2.log" 2>&1
check "out of range exits 2" test $? -eq 2
"$EXE" simulate "$SRC/scenarios/roa/cubic.yaml" --out "$OUT/bad3" > "$OUT/bad3.log" 2>&1
check "simulate refuses an autonomous model" test $? -eq 2
check "no partial roa.json" test ! -e "$OUT/bad/roa.json"

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
