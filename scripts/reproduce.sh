#!/usr/bin/env bash
# Sets up (Debian packages, configure, build) and reproduces the paper: every table and figure
# with a report, under out/paper (or the folder given as the first argument).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh build
out="${1:-out/paper}"
build/apps/etsdre reproduce-paper --out "$out"
echo "reproduce: see $out/report.md"
