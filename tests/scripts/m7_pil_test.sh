#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Processor in the loop: the Cortex-M7 image svfc_m7_pil.elf (the product's node, SLCAN bus and UART driver
# in the lockstep loop) flies paper-4.1 for 2 s against svsim under qemu-system-arm -M mps2-an500, its CAN
# path through Linux's slcan driver (svsim hil --target m7, docs/pil.md), while can-utils' candump records
# every CAN interface. Checks:
#   - the traffic, exactly: candump's frames on the board's interface, per ID, are summary.json's
#     frames_by_id; no frame lost either way (summary.json's accounting); the board's own counts (its console
#     report) are the frames svsim sent it and the frames it sent; no SLCAN line rejected, overlong or broken,
#     no byte or queue overrun;
#   - the flight, against the host's svfc in float (svsim hil --scalar float): events within 5 %, each axis's
#     RMS error after 1 s within 15 %, the board self-test's tolerances (firmware/selftest kBoardTolerances:
#     the M7 fuses multiply-adds and uses newlib's libm, so its float run differs in the last bits, and the
#     trigger turns that into other event instants);
#   - the stack's high-water mark below the image's 4 KiB stack.
# Runs where vcan0 exists, as root (the slcan line discipline): bash scripts/vcan-vm.sh -- bash
# tests/scripts/m7_pil_test.sh SVSIM PIL_ELF
set -euo pipefail
svsim=$(realpath "${1:?usage: m7_pil_test.sh SVSIM PIL_ELF}")
image=$(realpath "${2:?usage: m7_pil_test.sh SVSIM PIL_ELF}")
fail() {
  echo "m7_pil_test: FAIL: $*" >&2
  exit 1
}
[[ -x $svsim ]] || fail "'$svsim' is not an executable"
[[ -f $image ]] || fail "'$image' missing (cmake --workflow --preset cortex-m7 builds it)"
[[ $(id -u) -eq 0 ]] || fail "needs root: the slcan line discipline needs CAP_NET_ADMIN (scripts/vcan-vm.sh runs as root)"
command -v qemu-system-arm >/dev/null || fail "qemu-system-arm not found (bash scripts/setup.sh all)"
command -v candump >/dev/null || fail "candump not found (can-utils; bash scripts/setup.sh all)"
[[ -d /sys/class/net/vcan0 ]] || fail "no vcan0: run through scripts/vcan-vm.sh"
tmp=$(mktemp -d /tmp/svsim-m7-pil.XXXXXX)
candump_pid=
cleanup() {
  [[ -z $candump_pid ]] || kill "$candump_pid" 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT

"$svsim" hil --scenario paper-4.1 --duration 2 --scalar float --quiet --out-dir "$tmp/host" >"$tmp/host.log" 2>&1 ||
  fail "the host svfc's run failed: $(tail -3 "$tmp/host.log")"
# candump on every CAN interface, the board's among them once it exists.
candump -L any >"$tmp/candump-any.log" 2>"$tmp/candump.err" &
candump_pid=$!
sleep 0.5
t0=$(date +%s.%N)
"$svsim" hil --target m7 --firmware "$image" --scenario paper-4.1 --duration 2 --scalar float --quiet \
  --out-dir "$tmp/m7" >"$tmp/m7.log" 2>&1 || fail "the board's run failed: $(tail -5 "$tmp/m7.log")"
t1=$(date +%s.%N)
sleep 0.5
kill "$candump_pid" 2>/dev/null || true
wait "$candump_pid" 2>/dev/null || true
candump_pid=
/usr/bin/python3 - "$tmp/host" "$tmp/m7" "$tmp/candump-any.log" "$t0" "$t1" <<'PY'
import collections, json, re, sys
host, m7, dump = sys.argv[1:4]
wall = float(sys.argv[5]) - float(sys.argv[4])
def fail(msg):
    print(f"m7_pil_test: FAIL: {msg}", file=sys.stderr)
    sys.exit(1)
sh, sm = (json.load(open(f"{d}/summary.json")) for d in (host, m7))
can = sm["can"]
iface = can["interface"]
if iface == "vcan0":
    fail("the board's run used vcan0, not the interface of its serial line")
if sm["steps"] != 2000:
    fail(f"{sm['steps']} steps, not 2000")
# The traffic, exactly.
acc = can["accounting"]
f2s, s2f = acc["firmware_to_simulator"], acc["simulator_to_firmware"]
if f2s["lost_on_bus"] or f2s["late"] or f2s["sent"] != f2s["received"]:
    fail(f"frames from the board lost or late: {f2s}")
if s2f["missing_at_firmware"] or s2f["firmware_rejected"] or s2f["tx_failures"]:
    fail(f"frames to the board missing or rejected: {s2f}")
seen = collections.Counter()
for line in open(dump):
    m = re.match(r"\(\d+\.\d+\) (\S+) ([0-9A-Fa-f]+)#", line)
    if m and m.group(1) == iface:
        seen[int(m.group(2), 16)] += 1
want = {int(k, 16): v["frames"] for k, v in can["frames_by_id"].items()}
if dict(seen) != want:
    fail(f"candump saw {dict(seen)} on {iface}, summary.json says {want}")
report = sm.get("board", {}).get("report", "")
def field(name):
    m = re.search(name + r" (\d+)", report)
    if not m:
        fail(f"the board's report has no '{name}': {report!r}")
    return int(m.group(1))
if field("steps") != 2000:
    fail(f"the board counted {field('steps')} steps")
if field("rx") != s2f["sent"]:
    fail(f"the board received {field('rx')} frames, svsim sent {s2f['sent']}")
if field("tx") != f2s["sent"]:
    fail(f"the board sent {field('tx')} frames, its acknowledgements named {f2s['sent']}")
for name in ("tx dropped", "rx overflow", "lines rejected", "overlong", "broken", "byte overruns"):
    if field(name) != 0:
        fail(f"the board's {name}: {field(name)}")
stack = field("stack high-water")
if not 0 < stack < 4096:
    fail(f"the stack's high-water mark {stack} bytes: beyond the 4 KiB stack")
# The flight against the host's float svfc.
eh, em = sh["events"], sm["events"]
if abs(em - eh) > 0.05 * eh:
    fail(f"events: host float {eh}, board {em} (more than 5 % apart)")
for axis, (p, q) in enumerate(zip(sh["rms_error_after_1s"], sm["rms_error_after_1s"])):
    if abs(q - p) > 0.15 * p:
        fail(f"RMS error of axis {axis}: host float {p:.3g}, board {q:.3g} rad (more than 15 % apart)")
total = sum(want.values())
print(f"m7_pil_test: paper-4.1 2 s on the M7 over {iface}: {total} frames, candump = summary.json per ID; "
      f"board rx {field('rx')} / tx {field('tx')}, no line rejected; events {em} (host float {eh}); RMS after 1 s "
      f"{[f'{v:.3g}' for v in sm['rms_error_after_1s']]} rad (host {[f'{v:.3g}' for v in sh['rms_error_after_1s']]}); "
      f"stack high-water {stack} B; {can['lockstep_steps_per_s']:.0f} steps/s, {wall:.0f} s with qemu's start")
PY
echo "m7_pil_test: passed"
