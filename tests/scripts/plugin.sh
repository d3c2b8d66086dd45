#!/usr/bin/env bash
# Installs the build tree into a temporary prefix, builds the user-model example
# (examples/user_model, find_package(etsdre) + etsdre_add_model_plugin) and a wrong-ABI plugin
# (tests/consumer) against it, then runs plugin_test on them. Fails if any plugin test is
# skipped, so it cannot pass without the plugin actually loading.
# Usage: bash plugin.sh SRC_DIR BUILD_DIR ETSDRE_EXE
set -euo pipefail
SRC=$(cd "$1" && pwd)
BUILD=$(cd "$2" && pwd)
TMP=$(mktemp -d "${TMPDIR:-/tmp}/etsdre-plugin.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
fail() { echo "plugin: FAIL: $*" >&2; exit 1; }

TEST_EXE=$BUILD/tests/plugin_test
[ -x "$TEST_EXE" ] || fail "$TEST_EXE not built"
PREFIX=$TMP/prefix
cmake --install "$BUILD" --prefix "$PREFIX" >"$TMP/install.log" 2>&1 || { cat "$TMP/install.log"; fail "cmake --install"; }

build() {  # build SOURCE_DIR BINARY_DIR TARGET
  cmake -S "$1" -B "$2" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$PREFIX" \
    >"$2.configure.log" 2>&1 || { cat "$2.configure.log"; fail "configure $1"; }
  cmake --build "$2" --target "$3" -j2 >"$2.build.log" 2>&1 || { cat "$2.build.log"; fail "build $1"; }
}
build "$SRC/examples/user_model" "$TMP/user_model" mass_spring_damper
build "$SRC/tests/consumer" "$TMP/consumer" bad_abi_plugin
cmake --build "$TMP/consumer" --target autonomous_plugin -j2 >"$TMP/consumer.auto.log" 2>&1 || { cat "$TMP/consumer.auto.log"; fail "build autonomous_plugin"; }

PLUGIN=$TMP/user_model/libmass_spring_damper.so
BAD=$TMP/consumer/libbad_abi_plugin.so
[ -f "$PLUGIN" ] || fail "$PLUGIN not built"
[ -f "$BAD" ] || fail "$BAD not built"
nm -D --defined-only "$PLUGIN" >"$TMP/symbols.txt"
grep -q " etsdre_model_plugin_entry$" "$TMP/symbols.txt" || fail "entry symbol not exported"

OUT=$(ETSDRE_TEST_PLUGIN="$PLUGIN" ETSDRE_TEST_BAD_ABI_PLUGIN="$BAD" "$TEST_EXE" --gtest_filter='plugin.*' 2>&1) \
  || { echo "$OUT"; fail "plugin_test failed"; }
echo "$OUT"
echo "$OUT" >"$TMP/plugin_test.txt"
if grep -q "\[  SKIPPED \]" "$TMP/plugin_test.txt"; then fail "a plugin test was skipped"; fi
grep -q "\[       OK \] plugin.UserModelLoadsAndIsAValidModel" "$TMP/plugin_test.txt" || fail "user plugin test did not run"
grep -q "\[       OK \] plugin.WrongAbiVersionIsRejected" "$TMP/plugin_test.txt" || fail "ABI test did not run"
# The CLI loads the plugin from a scenario key, and the installed etsdre runs it (set-point
# tracking of the mass-spring-damper, event-triggered, with input augmentation).
cat >"$TMP/msd.yaml" <<YAML
name: msd-plugin
model: {plugin: $PLUGIN, parameters: {k3: 1.0}}
plant: {initial_state: [0.5, 0]}
reference:
  - {state: x, type: steps, initial: 0, steps: [{t: 5, to: 0.3}]}
controller: {Q: 10, R: 1, gamma: auto, gamma_margin: 1.0, sigma: 0.5}
simulation: {sampling_time: 0.05, t_final: 15}
YAML
for exe in "$3" "$PREFIX/bin/etsdre"; do
  "$exe" simulate "$TMP/msd.yaml" --out "$TMP/msd-run" >"$TMP/msd.log" 2>&1 || { cat "$TMP/msd.log"; fail "$exe simulate on the plugin scenario"; }
  grep -q '"model": "mass_spring_damper"' "$TMP/msd-run/summary.json" || fail "summary.json does not name the plugin model"
  grep -q '"status": "ok"' "$TMP/msd-run/summary.json" || fail "plugin scenario run not ok"
  grep -q '"tracked_at_end": true' "$TMP/msd-run/summary.json" || fail "plugin scenario did not track"
  head -1 "$TMP/msd-run/trajectory.csv" | grep -q "^t,x,xdot,actuator_force,ref_x" || fail "plugin trajectory columns"
  # Every state of the plugin plotted with the units it declares, the input with its bounds.
  [ -s "$TMP/msd-run/states.png" ] || fail "no states.png for the plugin"
  grep -qF "set ylabel 'xdot [m/s]' noenhanced" "$TMP/msd-run/states.gp" || fail "plugin state unit not on states.png"
  grep -qF "title 'bound +-5 N'" "$TMP/msd-run/input.gp" || fail "plugin input bound not drawn"
done
rc=0
"$PREFIX/bin/etsdre" simulate "$TMP/msd.yaml" --set model.parameters.k4=1 --out "$TMP/x" >"$TMP/bad.log" 2>&1 || rc=$?
[ "$rc" -eq 2 ] && grep -q "k4" "$TMP/bad.log" || { cat "$TMP/bad.log"; fail "unknown plugin parameter not rejected with exit 2"; }
# The region of attraction of an autonomous plugin model: c* = 1 exactly (see the plugin's source).
AUTO=$TMP/consumer/libautonomous_plugin.so
cat >"$TMP/auto-roa.yaml" <<YAML
name: plugin-roa
model: {plugin: $AUTO}
roa:
  candidate: quadratic
  P: [[1, 0], [0, 1]]
  level_set: {domain: {lower: [-3, -3], upper: [3, 3]}}
  validation: {samples_at_c_star: 200, samples_per_level: 50, bisection_steps: 4, final_samples: 200, horizon: 30}
YAML
"$3" roa "$TMP/auto-roa.yaml" --out "$TMP/auto-roa" >"$TMP/auto-roa.log" 2>&1 || { cat "$TMP/auto-roa.log"; fail "etsdre roa on the autonomous plugin"; }
python3 - "$TMP/auto-roa/roa.json" <<'PY' || fail "roa.json of the plugin model"
import json, sys
r = json.load(open(sys.argv[1]))
assert abs(r["c_star"] - 1.0) < 1e-6, r["c_star"]
assert r["validated"] is True, r["validated"]
PY
echo "plugin: OK"
