#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# A long fuzz run: every libFuzzer target of the fuzz preset for SECONDS each (default 600), one after the
# other from its seed corpus, growing its corpus in WORK_DIR (kept from run to run); then the total of
# executions and findings. Builds the fuzz preset first (clang-14). Exits 1 on any finding.
# Usage: scripts/fuzz.sh [SECONDS] [WORK_DIR]      (default WORK_DIR: build/fuzz/long)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
work=${2:-build/fuzz/long}
case "$seconds" in ''|*[!0-9]*|0) echo "fuzz: SECONDS must be a positive whole number, not '$seconds'" >&2; exit 2 ;; esac
bash scripts/setup.sh host
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz
mkdir -p "$work"
total=0 bad=0
for bin in build/fuzz/tests/fuzz/fuzz_*; do
  [ -x "$bin" ] || continue
  if line=$(bash tests/fuzz/run_target.sh "$bin" "$seconds" "$work"); then :; else bad=1; fi
  echo "$line"
  n=$(echo "$line" | sed -n 's/.*: \([0-9]*\) executions.*/\1/p')
  total=$((total + ${n:-0}))
done
echo "fuzz: $total executions in all, $([ $bad = 0 ] && echo "no findings" || echo "FINDINGS (see above)")"
exit $bad
