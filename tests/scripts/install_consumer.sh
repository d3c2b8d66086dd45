#!/usr/bin/env bash
# Installs the build tree into a temporary prefix, builds tests/consumer (an outside project
# doing find_package(etsdre) and linking etsdre::models and etsdre::synthesis) against it, and
# runs it on the installed ROV parameter file; then the installed CLI, and the installed Python
# package (when built) with PYTHONPATH=<prefix>/<ETSDRE_PYTHON_INSTALL_DIR>.
# Usage: bash install_consumer.sh SRC_DIR BUILD_DIR ETSDRE_EXE
set -euo pipefail
SRC=$(cd "$1" && pwd)
BUILD=$(cd "$2" && pwd)
TMP=$(mktemp -d "${TMPDIR:-/tmp}/etsdre-consumer.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
fail() { echo "install_consumer: FAIL: $*" >&2; exit 1; }

PREFIX=$TMP/prefix
cmake --install "$BUILD" --prefix "$PREFIX" >"$TMP/install.log" 2>&1 || { cat "$TMP/install.log"; fail "cmake --install"; }
for f in include/etsdre/version.h include/etsdre/models/model.h include/etsdre/models/autodiff_model.h \
         include/etsdre/models/registry.h include/etsdre/models/plugin.h share/etsdre/models/rov.yaml \
         include/etsdre/synthesis/riccati/game_riccati.h include/etsdre/synthesis/scenario/scenario.h \
         include/etsdre/verify/roa/level_set.h include/etsdre/benchmarks/paper/reproduce.h \
         share/etsdre/benchmarks/paper/paper_values.yaml share/etsdre/plots/fig3_depth.gp \
         share/etsdre/plots/fig4_fin.gp share/etsdre/plots/fig5_eta.gp \
         share/etsdre/plots/fig7_tracking.gp share/etsdre/scenarios/rov-paper.yaml; do
  [ -f "$PREFIX/$f" ] || fail "not installed: $f"
done
# Internal headers (kernels, solver internals) stay in the build tree.
internal=$(find "$PREFIX/include" -path '*/internal/*' -o -name '*_internal.h' | head -n5)
[ -z "$internal" ] || fail "internal headers installed: $internal"
CONFIG=$(find "$PREFIX" -name etsdreConfig.cmake | head -n1)
[ -n "$CONFIG" ] || fail "etsdreConfig.cmake not installed"

cmake -S "$SRC/tests/consumer" -B "$TMP/consumer" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$PREFIX" >"$TMP/configure.log" 2>&1 || { cat "$TMP/configure.log"; fail "configure"; }
cmake --build "$TMP/consumer" --target etsdre_consumer -j2 >"$TMP/build.log" 2>&1 || { cat "$TMP/build.log"; fail "build"; }

EXE=$TMP/consumer/etsdre_consumer
# The consumer must use the installed library, not the build tree's.
ldd "$EXE" >"$TMP/ldd.txt"
grep -qF "libetsdre_models.so => $PREFIX/" "$TMP/ldd.txt" || { cat "$TMP/ldd.txt"; fail "libetsdre_models not resolved from the prefix"; }

OUT=$("$EXE" "$PREFIX/share/etsdre/models/rov.yaml") || fail "consumer exited with $?: $OUT"
echo "$OUT"
grep -q "model=rov states=4 inputs=1 factorizations=3 parameters=23 " <<<"$OUT" || fail "unexpected output"
# The installed command line runs the paper pipeline (libetsdre_paper, the shipped data and plot
# scripts from share/etsdre).
"$PREFIX/bin/etsdre" reproduce-paper --runs 2 --out "$TMP/paper" >"$TMP/paper.log" 2>&1 \
  || { cat "$TMP/paper.log"; fail "installed etsdre reproduce-paper"; }
for f in report.md table3/table3.csv fig3_depth.png fig4_fin.png fig5_eta.png fig7/tracking.png; do
  [ -s "$TMP/paper/$f" ] || fail "installed reproduce-paper did not write $f"
done
! grep -q "warning" "$TMP/paper.log" || { cat "$TMP/paper.log"; fail "installed reproduce-paper warned"; }
# The Python package (ETSDRE_PYTHON=ON): importable from the prefix's site-packages with the
# interpreter CMake found, resolving the installed libraries, and giving the installed CLI's run.
if grep -q '^ETSDRE_PYTHON:BOOL=ON' "$BUILD/CMakeCache.txt"; then
  PY=$(sed -n 's/^Python3_EXECUTABLE:[A-Z]*=//p' "$BUILD/CMakeCache.txt")
  PYDIR=$(sed -n 's/^ETSDRE_PYTHON_INSTALL_DIR:[A-Z]*=//p' "$BUILD/CMakeCache.txt")
  [ -f "$PREFIX/$PYDIR/etsdre/__init__.py" ] || fail "Python package not installed in $PREFIX/$PYDIR"
  MOD=$(find "$PREFIX/$PYDIR/etsdre" -name '_etsdre*.so' | head -n1)
  [ -n "$MOD" ] || fail "_etsdre module not installed"
  ldd "$MOD" >"$TMP/ldd_py.txt"
  grep -qF "libetsdre_models.so => $PREFIX/" "$TMP/ldd_py.txt" || { cat "$TMP/ldd_py.txt"; fail "the Python module does not resolve libetsdre_models from the prefix"; }
  "$PREFIX/bin/etsdre" simulate "$PREFIX/share/etsdre/scenarios/rov-paper.yaml" --out "$TMP/sim" >"$TMP/sim.log" 2>&1 \
    || { cat "$TMP/sim.log"; fail "installed etsdre simulate"; }
  (cd "$TMP" && PYTHONPATH="$PREFIX/$PYDIR" "$PY" - "$PREFIX" "$TMP/sim/summary.json" <<'PY') || fail "installed Python package"
import json, sys
import etsdre
prefix, summary = sys.argv[1], json.load(open(sys.argv[2]))
assert etsdre.__file__.startswith(prefix), etsdre.__file__
r = etsdre.simulate(prefix + "/share/etsdre/scenarios/rov-paper.yaml")
assert r.transmissions == summary["transmissions"] and r.cost == summary["cost"], (r, summary)
print("install_consumer: python: etsdre", etsdre.__version__, "from", etsdre.__file__, r)
PY
fi
echo "install_consumer: OK"
