#!/bin/sh
# SPDX-License-Identifier: BSD-3-Clause
# The realtime host-in-the-loop run N times in a row with a CPU hog (`yes > /dev/null`) running beside it,
# where vcan0 exists (inside scripts/vcan-vm.sh); prints each run's exit code and firmware deadline misses,
# its RMS and median attitude error, then how many exited 0 and how many tracked (NO_HOG=1: without the
# hog). The run is the realtime hil test's (tests/sim_host/hil_test.cpp): pitch-sine from its own initial
# condition, flyable profile, servo model, mems sensor suite, 2 s; extra arguments go to every svsim call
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
    --set sensor.preset=mems --duration 2 --out-dir "$out/$i" --quiet --no-candump $rt "$@" >"$out/$i.log" 2>&1
  rc=$?
  misses=$(grep -o '"deadline_misses": [0-9]*' "$out/$i/summary.json" 2>/dev/null | head -1 | cut -d' ' -f2)
  simmiss=$(grep -o '"simulator_deadline_misses": [0-9]*' "$out/$i/summary.json" 2>/dev/null | head -1 | cut -d' ' -f2)
  why=$(grep -o 'diverged at t = [0-9.]* s' "$out/$i.log" | head -1)
  # Tracking: the RMS and the median of the attitude error after 1 s per axis, in degrees (the median from
  # trace.csv); tracked under the realtime hil test's bounds, a median below 1 deg and an RMS below 3 deg on
  # every axis (an attitude-only plant never stops on divergence, so the exit status alone does not say it flew).
  err=$(/usr/bin/python3 - "$out/$i" <<'PY' 2>/dev/null
import csv, json, math, statistics, sys
d = sys.argv[1]
rms = [math.degrees(x) for x in json.load(open(d + "/summary.json"))["rms_error_after_1s"]]
rows = [r for r in csv.DictReader(open(d + "/trace.csv")) if float(r["t"]) + 5e-4 >= 1.0]
med = [math.degrees(statistics.median(abs(math.remainder(float(r[a]) - float(r[a + "_d"]), 2 * math.pi)) for r in rows))
       for a in ("phi", "theta", "psi")]
ok = all(m < 1.0 for m in med) and all(x < 3.0 for x in rms)
print(" ".join("%.3g" % x for x in rms), "/", " ".join("%.3g" % x for x in med), "/", int(ok))
PY
)
  ok=${err##*/ }
  echo "run $i: exit $rc, deadline misses ${misses:--} (firmware) ${simmiss:--} (simulator) of 2000, RMS / median error ${err% / *} deg ${why}"
  [ "$rc" -eq 0 ] && pass=$((pass + 1))
  [ "$rc" -eq 0 ] && [ "$ok" = 1 ] && tracked=$((tracked + 1))
  i=$((i + 1))
done
rm -rf "$out"
echo "realtime-hog: $pass of $n exited 0, $tracked of $n tracked (median error < 1 deg and RMS < 3 deg on every axis), $([ -n "$hog" ] && echo with || echo without) a CPU hog (${rt:-normal priority} $*)"
[ "$pass" -eq "$n" ]
