#!/usr/bin/env bash
# Runs each libFuzzer harness for SECONDS (default 600) on its seed corpus and reports the
# executions and findings; exit 1 when a harness finds a crash, a sanitizer report or a leak.
#   scripts/sanitize.sh (its build, build-sanitize, has the harnesses; --ci runs them 30 s each)
#   FUZZ_TIMEOUT=60 bash tests/fuzz/run.sh . build-sanitize 600 [harness...]
# Seeds: the shipped scenarios (scenarios/, scenarios/roa/), the care inputs of tests/data/care and
# tests/fuzz/corpus/<harness>/. New inputs go to a scratch corpus (removed), crashes to
# $ARTIFACTS (default BUILD/fuzz-artifacts/).
set -u
SRC=$(realpath "$1"); BUILD=$(realpath "$2"); SECONDS_EACH=${3:-600}; shift 3 2>/dev/null || shift $#
harnesses=("$@"); [ ${#harnesses[@]} -gt 0 ] || harnesses=(scenario_fuzz set_override_fuzz care_json_fuzz plugin_descriptor_fuzz)
ARTIFACTS=${ARTIFACTS:-$BUILD/fuzz-artifacts}; mkdir -p "$ARTIFACTS"
# -timeout is wall-clock time: on a loaded host set FUZZ_TIMEOUT (seconds per input) higher.
TIMEOUT=${FUZZ_TIMEOUT:-10}
# Third-party start-up allocations that are never freed (tests/lsan_suppressions.txt).
export LSAN_OPTIONS="suppressions=$SRC/tests/lsan_suppressions.txt${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
status=0
for h in "${harnesses[@]}"; do
  case $h in
    scenario_fuzz) seeds=("$SRC/scenarios" "$SRC/scenarios/roa" "$SRC/tests/fuzz/corpus/scenario") ;;
    set_override_fuzz) seeds=("$SRC/tests/fuzz/corpus/set_override") ;;
    care_json_fuzz) seeds=("$SRC/tests/data/care") ;;
    plugin_descriptor_fuzz) seeds=("$SRC/tests/fuzz/corpus/plugin_descriptor") ;;
    *) echo "unknown harness $h"; exit 2 ;;
  esac
  mkdir -p "$work/$h"
  # -rss_limit_mb: a reader that allocates past the documented limits is a finding too.
  "$BUILD/tests/fuzz/$h" "$work/$h" "${seeds[@]}" -max_total_time="$SECONDS_EACH" \
    -max_len=65536 -rss_limit_mb=2048 -timeout="$TIMEOUT" -print_final_stats=1 \
    -artifact_prefix="$ARTIFACTS/$h-" >"$work/$h.log" 2>&1
  rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$work/$h.log" | grep -o '[0-9]*$')
  corpus=$(ls "$work/$h" | wc -l)
  findings=$(ls "$ARTIFACTS" | grep -c "^$h-" || true)
  echo "$h: ${SECONDS_EACH} s, ${execs:-?} executions, corpus $corpus new inputs, exit $rc, artifacts $findings"
  if [ "$rc" != 0 ]; then status=1; grep -A30 -m1 "ERROR\|==ERROR\|runtime error\|deadly" "$work/$h.log" | head -40; fi
done
exit $status
