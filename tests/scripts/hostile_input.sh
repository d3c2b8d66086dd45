#!/usr/bin/env bash
# Bad input from a hostile or careless user is refused before any work with exit 2 and a message
# naming the file or option, the key and the expectation -- never an "internal error" (exit 1),
# an out-of-memory or a silent acceptance. One case per class of docs/scenarios.md "Limits" and
# docs/interfaces.md "Command-line numbers".
set -u
SRC=$1; BUILD=$2; ETSDRE=$3
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
fail=0; passed=0
check() {  # check NAME EXPECTED_STATUS PATTERN -- command...
  local name=$1 want=$2 pat=$3; shift 4
  "$@" >"$tmp/out" 2>"$tmp/err"; local got=$?
  if [ "$got" != "$want" ]; then echo "FAIL $name: exit $got, expected $want"; cat "$tmp/err"; fail=$((fail+1)); return; fi
  if [ -n "$pat" ] && ! grep -qE -- "$pat" "$tmp/out" "$tmp/err"; then
    echo "FAIL $name: no match for /$pat/"; cat "$tmp/out" "$tmp/err"; fail=$((fail+1)); return; fi
  if grep -q "internal error" "$tmp/err"; then echo "FAIL $name: internal error"; fail=$((fail+1)); return; fi
  passed=$((passed+1))
}
S=$SRC/scenarios/rov-paper.yaml
sim() { "$ETSDRE" simulate "$S" --out "$tmp/never" "$@"; }

# Sizes estimated before allocation (exit 2 with the estimate).
check sampling-1e-9 2 "key 'simulation.sampling_time': expected at most 1e\+07 samples, got t_final / sampling_time = 4.5e\+10" -- sim --set simulation.sampling_time=1e-9
check t_final-1e308 2 "key 'simulation.sampling_time': expected at most 1e\+07 samples" -- sim --set simulation.t_final=1e308
check output_dt-1e-20 2 "key 'simulation.output_dt': expected at most 2e\+06 trajectory rows, got t_final / output_dt \+ 1 = 4.5e\+21" -- sim --set simulation.output_dt=1e-20
check output_dt-1e-12 2 "key 'simulation.output_dt': expected at most 2e\+06 trajectory rows" -- sim --set simulation.output_dt=1e-12
check runs-1e8 2 "--runs: expected an integer in \[1, 1000000\], got '100000000'" -- "$ETSDRE" montecarlo "$S" --runs 100000000 --out "$tmp/never"
check runs-memory 2 "montecarlo: --runs 1000000: needs about .* of memory \(1000000 runs x .* per run\), more than the limit of 4 GB" -- "$ETSDRE" montecarlo "$S" --runs 1000000 --out "$tmp/never"
check roa-horizon 2 "with roa.validation.horizon as t_final\): key 'simulation.sampling_time'" -- "$ETSDRE" roa "$SRC/scenarios/rov-roa.yaml" --set roa.validation.horizon=1e12 --out "$tmp/never"
printf '{"A": [[1]], "B1": [[1]], "Q": [[1]], "R": [[1]]}' >"$tmp/ok.json"
python3 -c "
import json; n=1001
json.dump({'A': [[0.0]*n]*n, 'B1': [[1.0]]*n, 'Q': [[0.0]*n]*n, 'R': [[1.0]]}, open('$tmp/big.json', 'w'))"
check care-states 2 "big.json: key 'A': expected at most 1000 states, got 1001" -- "$ETSDRE" care "$tmp/big.json"
head -c 70000000 /dev/zero | tr '\0' ' ' >"$tmp/huge.json"
check care-file-size 2 "huge.json: 70000000 bytes, more than the limit of 67108864 bytes" -- "$ETSDRE" care "$tmp/huge.json"
head -c 1100000 /dev/zero | tr '\0' ' ' >"$tmp/huge.yaml"
check scenario-file-size 2 "huge.yaml: 1100000 bytes, more than the limit of 1048576 bytes for a scenario file" -- "$ETSDRE" simulate "$tmp/huge.yaml" --out "$tmp/never"
check scenario-directory 2 "is a directory, expected a scenario file" -- "$ETSDRE" simulate "$tmp" --out "$tmp/never"

# YAML: duplicate keys and aliases.
{ cat "$S"; printf 'controller: {sigma: 0.9}\n'; } >"$tmp/dup.yaml"
check duplicate-key 2 "dup.yaml: key 'controller': duplicate key \(first given at line [0-9]+\)" -- "$ETSDRE" simulate "$tmp/dup.yaml" --out "$tmp/never"
{ cat "$S"; printf 'montecarlo:\n  a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n  b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]\n  c: [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b]\n'; } >"$tmp/bomb.yaml"
check alias-bomb 2 "bomb.yaml: key 'montecarlo.b\[0\]': aliases \(\*name\) are not accepted" -- "$ETSDRE" simulate "$tmp/bomb.yaml" --out "$tmp/never"

# Unknown keys in a section the subcommand does not itself read.
check unknown-roa-key-simulate 2 "key 'roa.level_set.r_mn': unknown key" -- sim --set roa.level_set.r_mn=1
check unknown-tune-key-montecarlo 2 "key 'tune.front.pointz': unknown key" -- "$ETSDRE" montecarlo "$SRC/scenarios/rov-tune.yaml" --runs 2 --set tune.front.pointz=3 --out "$tmp/never"
check unknown-montecarlo-key 2 "key 'montecarlo.runs': unknown key \(the montecarlo section is reserved" -- sim --set montecarlo.runs=3

# Command-line numbers, paths and lists.
for t in -1 1025 abc 1.5; do
  check "threads[$t]" 2 "--threads: expected an integer in \[0, 1024\], got '$t'" -- "$ETSDRE" montecarlo "$S" --runs 2 --threads "$t" --out "$tmp/never"
done
check roa-threads 2 "--threads: expected an integer in \[0, 1024\], got '-1'" -- "$ETSDRE" roa "$SRC/scenarios/roa/cubic.yaml" --threads -1 --out "$tmp/never"
check tune-threads 2 "--threads: expected an integer in \[0, 1024\], got '-1'" -- "$ETSDRE" tune "$SRC/scenarios/rov-tune.yaml" --threads -1 --out "$tmp/never"
check reproduce-threads 2 "--threads: expected an integer in \[0, 1024\], got '-2'" -- "$ETSDRE" reproduce-paper --threads -2 --out "$tmp/never"
for r in 0 -3 1e3 99999999999999999999; do
  check "runs[$r]" 2 "--runs: expected an integer in \[1, 1000000\], got '$r'" -- "$ETSDRE" montecarlo "$S" --runs "$r" --out "$tmp/never"
done
for k in -1 18446744073709551616 0x10 1e9; do
  check "seed[$k]" 2 "--seed: expected an integer in \[0, 18446744073709551615\], got '$k'" -- "$ETSDRE" montecarlo "$S" --runs 2 --seed "$k" --out "$tmp/never"
done
for x in nan inf -0.1 1 1e999; do
  check "spread[$x]" 2 "--spread: expected a finite number in \[0, 0.999\], got '$x'" -- "$ETSDRE" montecarlo "$S" --runs 2 --spread "$x" --out "$tmp/never"
done
check set-point-nan 2 "--set-point: expected a finite number" -- "$ETSDRE" hold-bound "$S" --set-point nan --out "$tmp/never"
check max-period-float 2 "--max-period: expected an integer in \[1, 40\], got '2.5'" -- "$ETSDRE" hold-bound "$S" --max-period 2.5 --out "$tmp/never"
check common-factor-overlap 2 "--common-factor 'B0,W': parameter 'B0' is already in a group" -- "$ETSDRE" montecarlo "$S" --runs 2 --common-factor W,B0 --common-factor B0,W --out "$tmp/never"
check common-factor-repeat 2 "parameter 'W' is already in a group" -- "$ETSDRE" montecarlo "$S" --runs 2 --common-factor W,W --out "$tmp/never"
check common-factor-trailing 2 "--common-factor 'W,': expected parameter names separated by commas" -- "$ETSDRE" montecarlo "$S" --runs 2 --common-factor W, --out "$tmp/never"
check set-trailing-dot 2 "--set 'a.b.=1': empty component in key 'a.b.'" -- sim --set a.b.=1
check set-leading-dot 2 "empty component" -- sim --set .a=1
check set-space 2 "character other than" -- sim --set "controller. sigma=0.5"
check set-no-value 2 "expected key=value" -- sim --set controller.sigma
check set-duplicate-value 2 "--set 'controller.Q=\{z: 1, z: 2\}': value: key 'z': duplicate key" -- sim --set "controller.Q={z: 1, z: 2}"
[ -e "$tmp/never" ] && { echo "FAIL: a refused run created its --out folder"; fail=$((fail+1)); }

echo "hostile_input: $passed passed, $fail failed"
[ "$fail" = 0 ]
