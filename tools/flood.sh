#!/bin/sh
# SPDX-License-Identifier: BSD-3-Clause
# A full-rate random flood on vcan0 (can-utils' cangen, no gap) during a short lockstep run and a short
# realtime run of svsim hil with svfc, as docs/reliability.md 3 measures it. Needs vcan0: run it in the VM,
#     bash scripts/vcan-vm.sh -- sh tools/flood.sh [OUT]
# Writes OUT/lockstep and OUT/realtime (default build/flood), prints each run's exit status, wall time and
# the counters the flood shows in.
set -u
cd "$(dirname "$0")/.."
out=${1:-build/flood}
bin=build/host-release
cangen vcan0 -g 0 -p 10 >/dev/null 2>&1 &
flood=$!
trap 'kill $flood 2>/dev/null' EXIT
sleep 0.5
for timing in lockstep realtime; do
  start=$(date +%s%N)
  if [ "$timing" = lockstep ]; then extra="--duration 0.3 --grace 0.05"; else extra="--duration 1"; fi
  # shellcheck disable=SC2086
  timeout 300 "$bin/sim_host/svsim" hil --timing "$timing" $extra --firmware "$bin/firmware/app/svfc" \
    --out-dir "$out/$timing" --quiet 2>"$out-$timing.stderr"
  rc=$?
  end=$(date +%s%N)
  echo "$timing: exit $rc, $(( (end - start) / 1000000 )) ms wall"
  /usr/bin/python3 - "$out/$timing/summary.json" <<'PY'
import json, sys
try:
    s = json.load(open(sys.argv[1]))
except OSError:
    sys.exit(0)
c = s["can"]
a = c["accounting"]
print("  simulator: %d frames lost to its receive queue's overflow, %d drains cut at their budget, %d strangers' frames"
      % (c["simulator_bus"]["rx_overflow"], c["drain_budget_hits"], a["unknown_received"]))
print("  firmware: %d frames rejected, intrusion flagged in %d status frames; its frames sent %d, received %d, lost %d"
      % (a["simulator_to_firmware"]["firmware_rejected"], c["firmware_intrusion_status_frames"],
         a["firmware_to_simulator"]["sent"], a["firmware_to_simulator"]["received"],
         a["firmware_to_simulator"]["lost_on_bus"]))
PY
  grep -o "[0-9]* lost to receive-queue overflow" "$out-$timing.stderr" | sed 's/^/  svfc: /'
done
