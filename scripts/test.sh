#!/usr/bin/env bash
# Runs every test: installs what is missing, configures, builds (warnings are errors) and runs ctest for the
# host presets. Exits non-zero when anything fails.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh host
jobs=$(nproc)
for preset in host-debug host-asan; do
  echo "=== preset $preset: configure, build, test"
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" -j "$jobs"
  ctest --preset "$preset" -j "$jobs"
done
# The benchmarks must keep building (they are run by hand, see docs/performance.md).
cmake --preset host-release >/dev/null
cmake --build --preset host-release -j "$jobs"
echo "all test presets passed"
