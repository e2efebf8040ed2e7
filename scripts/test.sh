#!/usr/bin/env bash
# Runs every test: installs what is missing, configures, builds (warnings are errors) and runs ctest for the
# host presets, then the host-in-the-loop tests over real SocketCAN vcan (inside the qemu VM of
# scripts/vcan-vm.sh when this kernel has no CAN). Exits non-zero when anything fails.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh host
bash scripts/setup.sh vm
jobs=$(nproc)
for preset in host-debug host-asan; do
  echo "=== preset $preset: configure, build, unit and closed-loop tests"
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" -j "$jobs"
  ctest --preset "$preset" -j "$jobs" -LE hil
done
echo "=== preset host-release: build (benchmarks, svsim, svfc), host-in-the-loop tests over vcan"
cmake --preset host-release >/dev/null
cmake --build --preset host-release -j "$jobs"
bash scripts/vcan-vm.sh -- ctest --test-dir build/host-release -L hil --output-on-failure
echo "all test presets passed"
