#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The cross-built aarch64 svfc (a Linux autopilot board's binary) flies against the host svsim over a real
# SocketCAN vcan0, in lockstep, under qemu-aarch64-static, and agrees with the host's own svfc. Runs, 2 s each:
#   paper-4.1 and flyable pitch-sine with the servo model in double (svfc's default arithmetic): both runs
#   carry the same traffic exactly (every count of summary.json's can section, candump's frames byte for byte
#   with timestamps aside, candump's frames per ID = summary.json's) and the same events, and their traces
#   agree to 1e-9 of each column's scale (its largest magnitude, at least 1). Provenance of the bound
#   (docs/pil.md): built with -ffp-contract=off, the two differ only where Eigen's NEON kernels fuse a
#   multiply-add by intrinsic, 1 ulp at a time, which the loop carries at some 1e-12 of scale at most
#   (measured 2.3e-12, the sliding variable z2_1); one event more or less moves the torques by a trigger
#   threshold, 1e-6 of their scale and more.
#   paper-4.1 in float (the board's arithmetic): held to the board self-test's tolerances (below).
# The refusals of a missing --firmware or emulator are in bad_input_test.sh.
# Runs where vcan0 exists: bash scripts/vcan-vm.sh -- bash tests/scripts/aarch64_hil_test.sh SVSIM SVFC_AARCH64
set -euo pipefail
svsim=$(realpath "${1:?usage: aarch64_hil_test.sh SVSIM SVFC_AARCH64}")
svfc=$(realpath "${2:?usage: aarch64_hil_test.sh SVSIM SVFC_AARCH64}")
fail() {
  echo "aarch64_hil_test: FAIL: $*" >&2
  exit 1
}
[[ -x $svsim ]] || fail "'$svsim' is not an executable"
[[ -x $svfc ]] || fail "'$svfc' is not an executable (cmake --workflow --preset aarch64 builds it)"
command -v qemu-aarch64-static >/dev/null || fail "qemu-aarch64-static not found (bash scripts/setup.sh all)"
[[ -d /sys/class/net/vcan0 ]] || fail "no vcan0: run through scripts/vcan-vm.sh"
emulator="qemu-aarch64-static -L /usr/aarch64-linux-gnu"
tmp=$(mktemp -d /tmp/svsim-aarch64-hil.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

# fly NAME exact|float SVSIM-ARGS...
fly() {
  local name=$1 mode=$2
  shift 2
  local t0 t1
  t0=$(date +%s.%N)
  "$svsim" hil --duration 2 --quiet "$@" --out-dir "$tmp/$name.x86" >"$tmp/$name.x86.log" 2>&1 ||
    fail "$name: the host svfc's run failed: $(tail -3 "$tmp/$name.x86.log")"
  t1=$(date +%s.%N)
  "$svsim" hil --duration 2 --quiet "$@" --out-dir "$tmp/$name.a64" --firmware "$svfc" \
    --firmware-emulator "$emulator" >"$tmp/$name.a64.log" 2>&1 ||
    fail "$name: the aarch64 svfc's run failed: $(tail -3 "$tmp/$name.a64.log")"
  local t2
  t2=$(date +%s.%N)
  grep -q "refused its receive-side options" "$tmp/$name.a64.log" ||
    fail "$name: svfc under qemu-user did not report the receive-side options it went without"
  /usr/bin/python3 - "$tmp/$name.x86" "$tmp/$name.a64" "$name" "$mode" "$t0" "$t1" "$t2" <<'PY' || exit 1
import csv, json, re, sys
x86, a64, name, mode = sys.argv[1:5]
t0, t1, t2 = map(float, sys.argv[5:8])
def fail(msg):
    print(f"aarch64_hil_test: FAIL: {name}: {msg}", file=sys.stderr)
    sys.exit(1)
sx, sa = (json.load(open(f"{d}/summary.json")) for d in (x86, a64))
if mode == "float":
    # Float: the last bits differ (libm, Eigen's fused NEON kernels) and the trigger's threshold turns that
    # into other event instants, so the runs are compared as the board self-test compares a target with the
    # x86-64 float reference (firmware/selftest's kBoardTolerances): events within 5 %, each axis's RMS error
    # after 1 s within 15 %; the flight must complete with every frame accounted for.
    ex, ea = sx["events"], sa["events"]
    if abs(ea - ex) > 0.05 * ex:
        fail(f"float events: host {ex}, aarch64 {ea} (more than 5 % apart)")
    for axis, (p, q) in enumerate(zip(sx["rms_error_after_1s"], sa["rms_error_after_1s"])):
        if abs(q - p) > 0.15 * p:
            fail(f"float RMS error of axis {axis}: host {p:.3g}, aarch64 {q:.3g} rad (more than 15 % apart)")
    acc = sa["can"]["accounting"]["firmware_to_simulator"]
    if acc["lost_on_bus"] != 0 or acc["sent"] != acc["received"]:
        fail(f"float: frames lost between the aarch64 svfc and the simulator: {acc}")
    print(f"aarch64_hil_test: {name}: events {ex} host, {ea} aarch64; RMS after 1 s "
          f"{[f'{v:.3g}' for v in sx['rms_error_after_1s']]} / {[f'{v:.3g}' for v in sa['rms_error_after_1s']]} rad")
    sys.exit(0)
for key in ("steps", "events", "trigger_ratio"):
    if sx[key] != sa[key]:
        fail(f"summary.json {key}: host {sx[key]}, aarch64 {sa[key]}")
# Every traffic figure: the whole 'can' section, counters and bit counts alike, but the wall clock's
# (lockstep speed, the latency's median and p99; its sample count is a frame count and must agree).
wall = ("lockstep_steps_per_s", "latency_sensor_to_actuator_us")
diff = [k for k in sx["can"] if k not in wall and sx["can"].get(k) != sa["can"].get(k)]
if diff:
    fail(f"summary.json can.{diff}: the traffic differs")
lx, la = (s["can"]["latency_sensor_to_actuator_us"]["samples"] for s in (sx, sa))
if lx != la:
    fail(f"latency samples: host {lx}, aarch64 {la}")
def frames(d):
    out = []
    for line in open(f"{d}/candump.log"):
        m = re.match(r"\(\d+\.\d+\) (\S+) (\S+)$", line.strip())
        if not m:
            fail(f"{d}/candump.log: not a candump -l line: {line!r}")
        out.append(m.group(2))
    return out
fx, fa = frames(x86), frames(a64)
if fx != fa:
    i = next((i for i, (p, q) in enumerate(zip(fx, fa)) if p != q), min(len(fx), len(fa)))
    fail(f"candump differs at frame {i} of {len(fx)}/{len(fa)}: "
         f"{fx[i] if i < len(fx) else '-'} against {fa[i] if i < len(fa) else '-'}")
# candump against summary.json: every ID's frame count both ways.
by_id = {}
for f in fx:
    i = int(f.split("#")[0], 16)
    by_id[i] = by_id.get(i, 0) + 1
want = {int(k, 16): v["frames"] for k, v in sx["can"]["frames_by_id"].items()}
if by_id != want:
    fail(f"candump's frames by ID {by_id} against summary.json's {want}")
rx, ra = (list(csv.reader(open(f"{d}/trace.csv"))) for d in (x86, a64))
if rx[0] != ra[0] or len(rx) != len(ra):
    fail("the traces' columns or lengths differ")
head = rx[0]
worst = (0.0, "", 0)
for j, col in enumerate(head):
    a = [float(r[j]) for r in rx[1:]]
    b = [float(r[j]) for r in ra[1:]]
    scale = max(1.0, max(abs(v) for v in a))
    d, i = max((abs(p - q), i) for i, (p, q) in enumerate(zip(a, b)))
    if col == "event" and d != 0:
        fail(f"the event column differs at step {i}")
    if d > 1e-9 * scale:
        fail(f"trace column {col} differs by {d:.3g} at step {i} (bound {1e-9 * scale:.3g})")
    if d / scale > worst[0]:
        worst = (d / scale, col, i)
steps = sx["steps"]
print(f"aarch64_hil_test: {name}: {steps} steps, {sx['events']} events, {len(fx)} frames identical; "
      f"trace within {worst[0]:.2g} of scale (worst {worst[1]} at step {worst[2]}); "
      f"lockstep: host {sx['can']['lockstep_steps_per_s']:.0f} steps/s, aarch64 under qemu-user "
      f"{sa['can']['lockstep_steps_per_s']:.0f} steps/s (whole runs {t1 - t0:.1f} s and {t2 - t1:.1f} s)")
PY
}
fly paper-4.1 exact --scenario paper-4.1
fly flyable-pitch-sine-servo exact --scenario pitch-sine --profile flyable --actuator servo
fly paper-4.1-float float --scenario paper-4.1 --scalar float
echo "aarch64_hil_test: passed"
