#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Line and branch coverage of firmware/ and hal/ (GCC --coverage -fprofile-update=atomic, Debug, no
# sanitizers: preset coverage; atomic counters because svsim sweep runs threads, and racing counter updates
# once gave gcov a negative branch count that gcovr refuses).
# Builds the preset, runs its unit and closed-loop tests (workflow preset coverage), then the hil tests
# inside scripts/vcan-vm.sh when it can run here (test preset coverage-hil; --no-hil skips them), and
# reports with gcovr: a table per folder on stdout, gcovr's totals, and
#   build/coverage/report/index.html   the HTML report, file by file and line by line
#   build/coverage/report/lines.txt    gcovr's line table, build/coverage/report/summary.json its numbers
# Branches: those GCC adds for exception paths and those it proves unreachable are left out
# (--exclude-throw-branches --exclude-unreachable-branches); the rest count.
# Usage: scripts/coverage.sh [--no-hil]
set -euo pipefail
cd "$(dirname "$0")/.."
hil=1
case "${1:-}" in
  '') ;;
  --no-hil) hil=0 ;;
  *) echo "coverage: unknown option $1 (usage: $0 [--no-hil])" >&2; exit 2 ;;
esac
bash scripts/setup.sh host
export CMAKE_BUILD_PARALLEL_LEVEL=${CMAKE_BUILD_PARALLEL_LEVEL:-$(nproc)}
export CTEST_PARALLEL_LEVEL=${CTEST_PARALLEL_LEVEL:-$(nproc)}
build=build/coverage
report=$build/report
# Counters of an earlier run would add to this one's.
if [ -d "$build" ]; then find "$build" -name '*.gcda' -delete; fi
rm -rf "$report"

echo "=== coverage: configure, build, unit and closed-loop tests"
cmake --workflow --preset coverage
hil_note="hil tests included"
if [ "$hil" -eq 0 ]; then
  hil_note="hil tests not run (--no-hil)"
elif bash scripts/vcan-vm.sh --check; then
  echo "=== coverage: host-in-the-loop tests over vcan"
  # The Debug build under emulation is slow: about 6 minutes for the hil tests on a busy host (the realtime
  # one is left out: see the coverage-hil preset).
  bash scripts/vcan-vm.sh --timeout 3600 -- ctest --preset coverage-hil
else
  hil_note="hil tests not run (scripts/vcan-vm.sh cannot run here: see above)"
fi

echo "=== coverage: report (firmware/ and hal/)"
mkdir -p "$report"
# (CMakeFiles/<version>/: CMake's compiler identification, built with --coverage too, never run.)
gcovr --root . --object-directory "$build" --exclude-directories '(.*/)?CMakeFiles/[0-9][0-9.]*' \
  --filter 'firmware/' --filter 'hal/' \
  --exclude-throw-branches --exclude-unreachable-branches -j "$(nproc)" \
  --html-details "$report/index.html" --html-title "svfc coverage: firmware/ and hal/" \
  --txt "$report/lines.txt" --json-summary-pretty --json-summary "$report/summary.json" --print-summary
/usr/bin/python3 scripts/coverage-table.py "$report/summary.json" "$hil_note"
