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

if [ "$failures" -ne 0 ]; then
  echo "$failures failure(s)"
  exit 1
fi
echo "care_cli: all checks passed"
