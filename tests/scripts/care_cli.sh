#!/usr/bin/env bash
# `etsdre care FILE.json` end to end: good inputs (the JSON output is checked with python3:
# residual recomputed from P, K = R^-1 B1^T P, closed-loop eigenvalues stable), every kind of bad
# input (exit 2, the message names the file, the key and what was expected) and inputs without
# an admissible solution (exit 3, the JSON still printed, the reason on stderr).
# Usage: bash care_cli.sh SRC_DIR BUILD_DIR ETSDRE_EXE
set -u
src=$1
exe=$3
data=$src/tests/data/care
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0

fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}

# run NAME EXPECTED_EXIT STDERR_SUBSTRING [ARGS...]: runs `etsdre care ARGS`, checks the exit
# status and that stderr contains the substring (fixed string).
run() {
  local name=$1 code=$2 pattern=$3
  shift 3
  "$exe" care "$@" >"$tmp/$name.out" 2>"$tmp/$name.err"
  local got=$?
  [ "$got" -eq "$code" ] || fail "$name: exit $got, expected $code; stderr: $(cat "$tmp/$name.err")"
  if [ -n "$pattern" ] && ! grep -qF -- "$pattern" "$tmp/$name.err"; then
    fail "$name: stderr lacks '$pattern': $(cat "$tmp/$name.err")"
  fi
}

# check_json NAME STATUS INPUT: the JSON on stdout has the status and, when ok, a P that solves
# the equation (residual recomputed here), K = R^-1 B1^T P, a stable closed loop.
check_json() {
  python3 - "$tmp/$1.out" "$2" "$3" <<'PY' || fail "$1: JSON check failed"
import json, sys
out = json.load(open(sys.argv[1]))
status, inp = sys.argv[2], json.load(open(sys.argv[3]))
for key in ["status", "message", "P", "K", "residual_rel", "closed_loop_eigs", "min_eig_P",
            "method", "seconds"]:
    assert key in out, "missing output key " + key
assert out["status"] == status, (out["status"], status, out["message"])
if status != "ok":
    sys.exit(0)
def mul(X, Y): return [[sum(a * b for a, b in zip(r, c)) for c in zip(*Y)] for r in X]
def T(X): return [list(c) for c in zip(*X)]
def add(X, Y, s=1.0): return [[a + s * b for a, b in zip(r, q)] for r, q in zip(X, Y)]
def fro(X): return sum(v * v for r in X for v in r) ** 0.5
A, B1, Q, R, P = inp["A"], inp["B1"], inp["Q"], inp["R"], out["P"]
assert len(R) == 1, "the checks below invert a 1 x 1 R"
Rinv = [[1.0 / R[0][0]]]
G = mul(mul(B1, Rinv), T(B1))
if "B2" in inp and "gamma" in inp:
    G = add(G, mul(inp["B2"], T(inp["B2"])), -1.0 / inp["gamma"] ** 2)
lin = add(mul(T(A), P), mul(P, A))
quad = mul(mul(P, G), P)
res = add(add(lin, quad, -1.0), Q)
rel = fro(res) / (fro(Q) + fro(lin) + fro(quad))
assert rel < 1e-12, rel
assert abs(rel - out["residual_rel"]) < 1e-12
assert fro(add(P, T(P), -1.0)) == 0.0, "P not symmetric"
K = mul(Rinv, mul(T(B1), P))
assert fro(add(K, out["K"], -1.0)) < 1e-12 * fro(K), "K != R^-1 B1^T P"
assert all(re < 0 for re, im in out["closed_loop_eigs"]), out["closed_loop_eigs"]
assert len(out["closed_loop_eigs"]) == len(A)
assert out["min_eig_P"] > 0
PY
}

# Good inputs.
run lqr 0 "" "$data/lqr_ok.json"
check_json lqr ok "$data/lqr_ok.json"
run game 0 "" "$data/game_ok.json"
check_json game ok "$data/game_ok.json"
grep -qE '"method": *"schur"' "$tmp/game.out" || fail "game: method is not schur"
run game_newton 0 "" "$data/game_ok.json" --method newton
check_json game_newton ok "$data/game_ok.json"
run lqr_newton 0 "" --method newton "$data/lqr_ok.json"  # A unstable: P0 = 0 may fall back
check_json lqr_newton ok "$data/lqr_ok.json"

# No admissible solution: exit 3, the JSON with the failure word, the reason on stderr.
run indefinite 3 "indefinite" "$data/gamma_infeasible.json"
check_json indefinite indefinite "$data/gamma_infeasible.json"
grep -qF "gamma is below gamma*" "$tmp/indefinite.err" || fail "indefinite: no reason"
run imaginary 3 "imaginary_axis" "$data/gamma_imaginary.json"
check_json imaginary imaginary_axis "$data/gamma_imaginary.json"
run not_stabilizable 3 "not stabilizable" "$data/not_stabilizable.json"
check_json not_stabilizable not_stabilizable "$data/not_stabilizable.json"
# CAREX 2.8 with eps = 1e-7 (docs/riccati.md, "Eigenvalues near the imaginary axis"): Hamiltonian
# eigenvalues 4.8e-15 from the axis, off it by more than rounding explains: solved, with the
# margin and a warning; with eps = 1e-8 (5e-17 from the axis) refused.
run carex_2_8 0 "" "$data/carex_2_8_p1e-07.json"
check_json carex_2_8 ok "$data/carex_2_8_p1e-07.json"
python3 -c 'import json, sys; d = json.load(open(sys.argv[1]))
assert d["axis_margin"] > 4 and d["message"].startswith("ok; warning:"), d' \
  "$tmp/carex_2_8.out" || fail "carex_2_8: no axis_margin > 4 or warning: $(cat "$tmp/carex_2_8.out")"
run carex_2_8_p1e08 3 "imaginary_axis" "$data/carex_2_8_p1e-08.json"
check_json carex_2_8_p1e08 imaginary_axis "$data/carex_2_8_p1e-08.json"

# Bad input: exit 2, the message names the file and the key.
run malformed 2 "malformed.json: malformed JSON" "$data/malformed.json"
run dims 2 "dims_mismatch.json: key 'B1': expected a 2 x m matrix with m >= 1, got 3 x 1" \
  "$data/dims_mismatch.json"
run ragged 2 "key 'A': expected rows of equal length" "$data/ragged.json"
run q_sym 2 "key 'Q': expected a symmetric matrix (max |Q - Q^T| = 5.000e-01)" \
  "$data/q_not_symmetric.json"
run r_pd 2 "key 'R': expected a positive definite matrix (lambda_min(R) = -1.000e+00)" \
  "$data/r_not_pd.json"
run r_sym 2 "key 'R': expected a symmetric matrix" "$data/r_not_symmetric.json"
run nan 2 "key 'A': expected a matrix of numbers, entry [0][1] is a string (\"NaN\")" \
  "$data/nan_string.json"
run overflow 2 "overflow.json" "$data/overflow.json"
run missing 2 "key 'Q': missing (required)" "$data/missing_q.json"
run unknown 2 "unknown key 'Gamma'" "$data/unknown_key.json"
run gamma_neg 2 "key 'gamma': expected a number > 0" "$data/gamma_negative.json"
run b2_rows 2 "key 'B2': expected a 2 x 1 matrix, got 1 x 1" "$data/b2_wrong_rows.json"
run no_file 2 "cannot open file" "$tmp/does_not_exist.json"
run bad_method 2 "" --method qz "$data/lqr_ok.json"
run directory 2 "is a directory, expected a JSON file" "$data"
# A result that cannot be written is an error with the reason, not a silent exit 0.
if [ -w /dev/full ]; then
  "$exe" care "$data/lqr_ok.json" >/dev/full 2>"$tmp/full.err"; got=$?
  [ "$got" -eq 2 ] || fail "stdout_full: exit $got, expected 2"
  grep -qF "cannot write the result to stdout: No space left on device" "$tmp/full.err" ||
    fail "stdout_full: stderr lacks the reason: $(cat "$tmp/full.err")"
fi
for name in malformed dims nan missing no_file; do
  [ -s "$tmp/$name.out" ] && fail "$name: bad input must not print a result"
done

# The documented example (docs/examples/care-rov.json: scalar R, tolerance and gamma_star keys):
# residual recomputed with numpy, K = R^-1 B1^T P with R = r I, the closed loop stable.
example=$src/docs/examples/care-rov.json
run example 0 "" "$example"
/usr/bin/python3 - "$tmp/example.out" "$example" <<'EOF' || fail "example: residual check failed"
import json, sys
import numpy as np
out, inp = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
A, B1, B2, Q = (np.array(inp[k], float) for k in ("A", "B1", "B2", "Q"))
R = inp["R"] * np.eye(B1.shape[1])
P = np.array(out["P"])
G = B1 @ np.linalg.solve(R, B1.T) - B2 @ B2.T / inp["gamma"] ** 2
lin, quad = A.T @ P + P @ A, P @ G @ P
rel = np.linalg.norm(lin - quad + Q) / (np.linalg.norm(Q) + np.linalg.norm(lin) + np.linalg.norm(quad))
assert out["status"] == "ok" and rel < 1e-10, (out["status"], rel)
assert np.allclose(np.array(out["K"]), np.linalg.solve(R, B1.T @ P), rtol=1e-12, atol=1e-12)
assert max(np.linalg.eigvals(A - G @ P).real) < 0
EOF
run example_table 0 "" --format table "$example"
for word in "status                ok" "P (5 x 5):" "K = R^-1 B1^T P (1 x 5):" \
  "closed-loop eigenvalues of A - G P (5):" "residual_rel"; do
  grep -qF -- "$word" "$tmp/example_table.out" || fail "example_table: lacks '$word'"
done
# --gamma-star: the bracket (gamma_lower, gamma_star] is within the tolerance; gamma_star is
# admissible and gamma_lower is not (checked by two plain solves).
run gstar 0 "" --gamma-star "$example"
/usr/bin/python3 - "$tmp/gstar.out" "$example" "$tmp" <<'EOF' || fail "gstar: JSON check failed"
import json, sys
out, inp = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert out["found"], out
lo, hi, tol = out["gamma_lower"], out["gamma_star"], out["relative_tolerance"]
assert tol == inp["gamma_star"]["relative_tolerance"]
assert 0 < lo < hi <= lo * (1 + tol) * (1 + 1e-12), out
for name, g in (("above", hi), ("below", lo)):
    inp["gamma"] = g
    json.dump(inp, open(sys.argv[3] + "/gstar_" + name + ".json", "w"))
EOF
run gstar_above 0 "" "$tmp/gstar_above.json"
run gstar_below 3 "no admissible solution" "$tmp/gstar_below.json"
run gstar_table 0 "" --gamma-star --format table "$example"
grep -qE '^bracket +\(' "$tmp/gstar_table.out" || fail "gstar_table: no bracket line"
run gstar_none 3 "no gamma*" --gamma-star "$data/not_stabilizable.json"
# Piped progress: plain lines (no carriage return), the last count equal to its total.
run gstar_progress 0 "" --gamma-star --progress "$example"
grep -q $'\r' "$tmp/gstar_progress.err" && fail "gstar_progress: carriage return in a pipe"
grep -qE '^care --gamma-star: bisection solves ([0-9]+)/\1, ' "$tmp/gstar_progress.err" ||
  fail "gstar_progress: no final count: $(cat "$tmp/gstar_progress.err")"
run quiet 0 "" "$example"
[ -s "$tmp/quiet.err" ] && fail "care printed on stderr without --progress"
# Bad tolerance and weight values name the key and the expectation (exit 2).
bad() {  # bad NAME PYTHON_EDIT_OF_d EXPECTED_MESSAGE
  /usr/bin/python3 -c "import json,sys; d=json.load(open(sys.argv[1])); $2; json.dump(d, open(sys.argv[2], 'w'))" \
    "$example" "$tmp/$1.json"
  run "$1" 2 "$3" "$tmp/$1.json"
}
bad tol_neg "d['tolerances']['max_residual_rel'] = -1" \
  "key 'tolerances.max_residual_rel': expected a number > 0, got -1"
bad tol_str "d['tolerances']['psd_tolerance'] = 'small'" \
  "key 'tolerances.psd_tolerance': expected a number >= 0, got \"small\""
bad tol_unknown "d['tolerances']['tolerance'] = 1" "unknown key 'tolerances.tolerance'"
bad tol_int "d['tolerances']['max_newton_iterations'] = 2.5" \
  "key 'tolerances.max_newton_iterations': expected an integer in [1, 10000], got 2.5"
bad rcond "d['tolerances']['min_rcond_u11'] = 1" \
  "key 'tolerances.min_rcond_u11': expected a number in [0, 1)"
bad gs_range "d['gamma_star']['gamma_max'] = 1e-4" \
  "key 'gamma_star.gamma_max': expected a number > gamma_min"
bad gs_obj "d['gamma_star'] = 3" "key 'gamma_star': expected an object"
bad r_scalar_neg "d['R'] = -2" "key 'R': expected a positive definite matrix"
bad q_string "d['Q'] = 'I'" "key 'Q': expected a matrix as a list of rows, got a string"

# 200 states (generated): a solvable pair and one with an uncontrollable unstable mode.
if /usr/bin/python3 "$src/tests/data/care/generate_n200.py" "$tmp"; then
  run n200_ok 0 "" "$tmp/n200_ok.json"
  grep -qF '"status":"ok"' "$tmp/n200_ok.out" || fail "n200_ok: status is not ok"
  run n200_bad 3 "(A, B1) is not stabilizable: the mode lambda = 0.7" \
    "$tmp/n200_not_stabilizable.json"
else
  fail "generate_n200.py failed"
fi

if [ "$failures" -ne 0 ]; then
  echo "$failures failure(s)"
  exit 1
fi
echo "care_cli: all checks passed"
