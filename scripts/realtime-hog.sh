#!/bin/sh
# SPDX-License-Identifier: BSD-3-Clause
# The realtime host-in-the-loop run N times in a row with a CPU hog (`yes > /dev/null`) running beside it,
# where vcan0 exists (inside scripts/vcan-vm.sh); prints each run's exit code and firmware deadline misses,
# its RMS attitude error, then how many exited 0 and how many tracked (NO_HOG=1: without the hog). The run is the realtime hil test's (tests/sim_host/hil_test.cpp): pitch-sine from
# its own initial condition, flyable profile, servo model, 2 s; extra arguments go to every svsim call
# (e.g. --dynamics full). svfc runs at SCHED_FIFO 50 and svsim at nice -20 (svsim hil --rt-priority) as on a
# realtime bench; NO_RT=1 runs them at normal priority, beside the hog. SVSIM=path runs another build's svsim (and the svfc
# beside it), for side-by-side comparisons. docs/reliability.md 4.
#   bash scripts/vcan-vm.sh -- sh scripts/realtime-hog.sh 20 [--dynamics attitude-only|full]
set -u
n=${1:-20}
[ $# -gt 0 ] && shift
case "$n" in ''|*[!0-9]*|0) echo "realtime-hog: N must be a positive whole number, not '$n'" >&2; exit 2 ;; esac
cd "$(dirname "$0")/.."
svsim=${SVSIM:-build/host-release/sim_host/svsim}
rt=--rt-priority
[ "${NO_RT:-0}" = 1 ] && rt=
[ $# -gt 0 ] || set -- --dynamics attitude-only
hog=
if [ "${NO_HOG:-0}" != 1 ]; then  # NO_HOG=1: the same runs without the hog, for comparison
  yes > /dev/null &
  hog=$!
  trap 'kill $hog 2>/dev/null' EXIT
fi
out=$(mktemp -d)
pass=0 tracked=0 i=1
while [ "$i" -le "$n" ]; do
  "$svsim" hil --timing realtime --scenario pitch-sine --profile flyable --actuator servo \
    --duration 2 --out-dir "$out/$i" --quiet --no-candump $rt "$@" >"$out/$i.log" 2>&1
  rc=$?
  misses=$(grep -o '"deadline_misses": [0-9]*' "$out/$i/summary.json" 2>/dev/null | head -1 | cut -d' ' -f2)
  simmiss=$(grep -o '"simulator_deadline_misses": [0-9]*' "$out/$i/summary.json" 2>/dev/null | head -1 | cut -d' ' -f2)
  why=$(grep -o 'diverged at t = [0-9.]* s' "$out/$i.log" | head -1)
  # Tracking: the RMS attitude error after 1 s per axis, in degrees; tracked when every axis is below the
  # realtime hil test's bound of 0.2 deg (an attitude-only plant never stops on divergence, so the exit status
  # alone does not say it flew).
  rms=$(/usr/bin/python3 -c "import json,sys; s=json.load(open(sys.argv[1])); print(' '.join('%.3g' % (57.29578 * x) for x in s['rms_error_after_1s']))" "$out/$i/summary.json" 2>/dev/null)
  ok=$(/usr/bin/python3 -c "import sys; print(int(all(float(x) < 0.2 for x in sys.argv[1:]) and len(sys.argv) == 4))" $rms)
  echo "run $i: exit $rc, deadline misses ${misses:--} (firmware) ${simmiss:--} (simulator) of 2000, RMS error ${rms:--} deg ${why}"
  [ "$rc" -eq 0 ] && pass=$((pass + 1))
  [ "$rc" -eq 0 ] && [ "$ok" = 1 ] && tracked=$((tracked + 1))
  i=$((i + 1))
done
rm -rf "$out"
echo "realtime-hog: $pass of $n exited 0, $tracked of $n tracked (RMS error < 0.2 deg on every axis), $([ -n "$hog" ] && echo with || echo without) a CPU hog (${rt:-normal priority} $*)"
[ "$pass" -eq "$n" ]
