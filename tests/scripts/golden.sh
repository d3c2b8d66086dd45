#!/usr/bin/env bash
# Golden check: reproduce-paper, the shipped tuning front and the shipped ROA scenarios give the
# same files as the golden copies in tests/golden/ (tests/golden/MANIFEST lists them and the
# tolerance of each; timing fields aside). A refactoring that moves a digit shows here.
#   golden.sh SRC BUILD ETSDRE            check
#   golden.sh SRC BUILD ETSDRE --update   write new golden copies (after a deliberate change)
set -u
SRC=$(realpath "$1"); BUILD=$2; ETSDRE=$(realpath "$3"); mode=${4:-check}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1
run() { "$@" >"$tmp/log" 2>&1 || { echo "FAIL: $* exited $?"; tail -20 "$tmp/log"; exit 1; }; }
run "$ETSDRE" reproduce-paper --out "$tmp/out/paper"
run "$ETSDRE" tune "$SRC/scenarios/rov-tune.yaml" --out "$tmp/out/tune"
for f in rov-roa roa/cubic roa/vanderpol-reversed roa/vanderpol-reversed-fitted; do
  run "$ETSDRE" roa "$SRC/scenarios/$f.yaml" --out "$tmp/out/roa-$(basename "$f")"
done
if [ "$mode" = "--update" ]; then
  grep -v '^#' "$SRC/tests/golden/MANIFEST" | while read -r rel _; do
    [ -n "$rel" ] || continue
    mkdir -p "$SRC/tests/golden/$(dirname "$rel")"
    cp "$tmp/out/$rel" "$SRC/tests/golden/$rel"
  done
  echo "golden: copies updated"; exit 0
fi
python3 "$SRC/tests/golden/compare.py" "$SRC/tests/golden/MANIFEST" "$SRC/tests/golden" "$tmp/out"
