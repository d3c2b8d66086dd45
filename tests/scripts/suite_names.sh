#!/usr/bin/env bash
# Every GoogleTest suite is named after its file: tests/foo_test.cc holds only suites `foo`, so
# `ctest -R '^foo\.'` and a failing test's name lead to one file.
set -u
SRC=$1
fail=0
for f in "$SRC"/tests/*_test.cc; do
  base=$(basename "$f" _test.cc)
  bad=$(grep -ohE '^(TEST|TEST_F|TEST_P|TYPED_TEST|TYPED_TEST_P)\([A-Za-z0-9_]+,' "$f" |
        sed -E 's/^[A-Z_]+\(//; s/,$//' | sort -u | grep -vx "$base")
  if [ -n "$bad" ]; then echo "FAIL $(basename "$f"): suite(s) $(echo $bad) should be '$base'"; fail=1; fi
  grep -qE '^(TEST|TEST_F|TEST_P|TYPED_TEST)\(' "$f" || { echo "FAIL $(basename "$f"): no test"; fail=1; }
done
[ "$fail" -eq 0 ] && echo "suite_names: every suite matches its file"
exit "$fail"
