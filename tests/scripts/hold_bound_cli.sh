#!/usr/bin/env bash
# `etsdre hold-bound`: the ROV's open-loop instability at the trim and the lowest contracting
# transmission rate of its zero-order-held loop (periods <= 30: 7/29 with the frozen gain, 3/13
# with the SDRE law's linearization, both proven in the class), files written, bad input exit 2.
set -u
SRC=$(realpath "$1"); ETSDRE=$(realpath "$3")
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0
"$ETSDRE" hold-bound "$SRC/scenarios/rov-paper.yaml" --set-point -2.5 --out "$tmp/hb" >"$tmp/out" 2>&1 ||
  { echo "FAIL hold-bound: exit $?"; cat "$tmp/out"; exit 1; }
for f in hold_bound.json rho.csv rho.png; do
  [ -s "$tmp/hb/$f" ] || { echo "FAIL: $f missing"; fail=1; }
done
python3 - "$tmp/hb/hold_bound.json" <<'PY' || fail=1
import json, sys
j = json.load(open(sys.argv[1]))
assert j["status"] == "ok", j["message"]
assert j["tracked_state"] == "z" and j["set_point"] == -2.5
eig = sorted((e[0] for e in j["trim"]["open_loop_eigenvalues"]), reverse=True)
assert abs(eig[0] - 0.8086) < 1e-3 and abs(eig[1] - 0.3248) < 1e-3, eig  # unstable with the fin held
assert abs(j["trim"]["u"][0] * 180 / 3.141592653589793 + 6.661) < 1e-3
f, l = j["bound_frozen_gain"], j["bound_sdre_law"]
assert f["found"] and f["proven"] and abs(f["rate"] - 7 / 29) < 1e-12, f
assert f["pattern"]["spacings"] == [13, 1, 1, 10, 1, 1, 2] and f["pattern"]["spectral_radius"] < 1
assert l["found"] and l["proven"] and abs(l["rate"] - 3 / 13) < 1e-12, l
assert f["rho_single"][0] < 1 < f["rho_single"][1]  # only k = 1 contracts alone
assert abs(j["sdre_equilibrium"]["offset_of_tracked_state"] - 0.0672) < 1e-3
assert "aperiodic" in j["covers"]
PY
rows=$(($(wc -l < "$tmp/hb/rho.csv") - 1)); [ "$rows" -eq 30 ] || { echo "FAIL: rho.csv has $rows rows"; fail=1; }
# Bad input: a reference that is not a set-point, a class out of range.
"$ETSDRE" hold-bound "$SRC/scenarios/vanderpol-sine.yaml" --out "$tmp/x" >"$tmp/o2" 2>&1; rc=$?
{ [ "$rc" -eq 2 ] && grep -q "vanderpol-sine.yaml: hold analysis:" "$tmp/o2"; } ||
  { echo "FAIL sine reference: exit $rc"; cat "$tmp/o2"; fail=1; }
"$ETSDRE" hold-bound "$SRC/scenarios/rov-paper.yaml" --max-period 0 --out "$tmp/x" >"$tmp/o3" 2>&1; rc=$?
[ "$rc" -eq 2 ] || { echo "FAIL --max-period 0: exit $rc"; fail=1; }
[ "$fail" -eq 0 ] && echo "hold_bound_cli: all passed"
exit "$fail"
