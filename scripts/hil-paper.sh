#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Runs host-in-the-loop over vcan0 (which must exist: see scripts/vcan-vm.sh) and prints each summary, then
# a one-table digest:
#   the paper's scenarios with the paper's controller and ideal actuators (the reproduction), and
#   pitch-sine and pitch-sine-dist with the flyable profile and the servo model (travel, slew, 20 ms lag),
#   with ideal sensors and again with the mems sensor suite (sensor.preset=mems, declared to the firmware, with
#   profiles/overlays/real-sensors.toml: docs/sensing.md; the periodic run holds each command, ACT_CMD),
# each with and without the event trigger; paper-4.1 once more on a CAN FD bus (--can-fd), and both with
# authenticated frames (--auth-key), with the bus loads of all four. Extra arguments go to every svsim hil call.
set -euo pipefail
cd "$(dirname "$0")/.."
svsim=build/host-release/sim_host/svsim
cases=("paper paper-4.1" "paper paper-4.2-case1" "paper paper-4.2-case2" "flyable pitch-sine" "flyable pitch-sine-dist"
       "flyable+mems pitch-sine" "flyable+mems pitch-sine-dist")
for c in "${cases[@]}"; do
  read -r profile scenario <<<"$c"
  model=(); [ "$profile" = flyable ] && model=(--profile flyable --actuator servo)
  [ "$profile" = flyable+mems ] && model=(--profile flyable --actuator servo
                                          --config profiles/overlays/real-sensors.toml --set sensor.preset=mems)
  for mode in trigger no-trigger; do
    dir=out/hil-$scenario; flags=()
    [ "$profile" = flyable ] && dir=out/hil-flyable-$scenario
    [ "$profile" = flyable+mems ] && dir=out/hil-flyable-mems-$scenario
    if [ "$mode" = no-trigger ]; then
      dir=$dir-no-trigger; flags=(--no-trigger)
      [ "$profile" = flyable+mems ] && flags+=(--set trigger.hold=zero)
    fi
    echo "=== $scenario, $profile profile ($mode): svfc and svsim over vcan0, lockstep"
    "$svsim" hil --scenario "$scenario" "${model[@]}" "${flags[@]}" --out-dir "$dir" "$@"
  done
done
echo "=== paper-4.1, paper profile, on a CAN FD bus (--can-fd: the sample as one 20-byte FD frame, 1/5 Mbit/s)"
"$svsim" hil --scenario paper-4.1 --can-fd --out-dir out/hil-paper-4.1-can-fd "$@"
# Authenticated frames (hal/can/secured.hpp): a fresh throw-away key and epoch files for this demonstration
# (a vehicle keeps its own: scripts/auth-provision.sh), then paper-4.1 on classic CAN and on CAN FD.
keys=out/auth-demo-keys
rm -rf "$keys"
bash scripts/auth-provision.sh "$keys" >/dev/null
echo "=== paper-4.1, paper profile, authenticated frames (AES-128-CMAC), classic CAN"
"$svsim" hil --scenario paper-4.1 --auth-key "$keys/bus.key" --auth-epoch-dir "$keys" --out-dir out/hil-paper-4.1-auth "$@"
echo "=== paper-4.1, paper profile, authenticated frames, CAN FD"
"$svsim" hil --scenario paper-4.1 --can-fd --auth-key "$keys/bus.key" --auth-epoch-dir "$keys" \
  --out-dir out/hil-paper-4.1-can-fd-auth "$@"
# Processor in the loop: the M7 image (float) and, beside it, the host's svfc in float; 2 s, since the emulated
# board flies some 40 steps per second in this VM. Without the main job's extra arguments (the image carries
# the default configuration, and svsim refuses any other).
echo "=== paper-4.1, 2 s, the Cortex-M7 image under qemu-system-arm over Linux's slcan driver (processor in the loop)"
"$svsim" hil --target m7 --firmware build/cortex-m7/firmware/board/mps2_an500/svfc_m7_pil.elf --scenario paper-4.1 \
  --duration 2 --scalar float --out-dir out/hil-m7-paper-4.1
"$svsim" hil --scenario paper-4.1 --duration 2 --scalar float --quiet --out-dir out/hil-host-float-paper-4.1
/usr/bin/python3 - <<'PY'
import json, math
print("\n=== digest (errors after t = 1 s, deg; traffic from the bus)")
print("%-24s %-12s %-7s %8s %9s %9s %10s %8s %8s %8s %8s" % ("scenario", "profile", "trigger", "ratio", "act.frm",
      "baseline", "reduction", "rms phi", "rms th", "rms psi", "psi gov"))
for profile, sc, prefix in (("paper", "paper-4.1", ""), ("paper", "paper-4.2-case1", ""), ("paper", "paper-4.2-case2", ""),
                            ("flyable", "pitch-sine", "flyable-"), ("flyable", "pitch-sine-dist", "flyable-"),
                            ("flyable+mems", "pitch-sine", "flyable-mems-"),
                            ("flyable+mems", "pitch-sine-dist", "flyable-mems-")):
    for suffix, mode in (("", "on"), ("-no-trigger", "off")):
        s = json.load(open("out/hil-%s%s%s/summary.json" % (prefix, sc, suffix)))
        c = s["can"]
        rms = [x * 180 / math.pi for x in s["rms_error_after_1s"]]
        gov = s["rms_error_flyable_after_1s"][2] * 180 / math.pi
        print("%-24s %-12s %-7s %7.2f%% %9d %9d %9.2f%% %8.4f %8.4f %8.4f %8.4f" % (
            sc, profile, mode, 100 * s["trigger_ratio"], c["actuator_frames"] + c["keepalive_frames"],
            c["periodic_baseline"]["actuator_frames"], c["reduction_percent"]["actuator_frames"], *rms, gov))
print("\n=== bus load, paper-4.1 with the trigger: classic CAN against CAN FD (the same run, trace identical)")
for name, d in (("classic CAN, 1 Mbit/s", "out/hil-paper-4.1"), ("CAN FD, 1/5 Mbit/s", "out/hil-paper-4.1-can-fd"),
                ("classic, authenticated", "out/hil-paper-4.1-auth"), ("CAN FD, authenticated", "out/hil-paper-4.1-can-fd-auth")):
    c = json.load(open(d + "/summary.json"))["can"]
    sensor = c.get("sensor_bus_load_percent", 100 * c["bits"]["sensor"] / (c["duration_s"] * c["bitrate_bit_s"]))
    print("%-24s total %6.2f%%  sensor %6.2f%% (%d frames)  actuator %6.2f%%  reduction %5.2f%% frames, %5.2f%% bits" % (
        name, c["bus_load_percent"], sensor, c["sensor_frames"], c["actuator_bus_load_percent"],
        c["reduction_percent"]["actuator_frames"], c["reduction_percent"]["actuator_bits"]))
for d in ("out/hil-paper-4.1-auth", "out/hil-paper-4.1-can-fd-auth"):
    s, p = json.load(open(d + "/summary.json")), json.load(open(d.replace("-auth", "") + "/summary.json"))
    a = s["can"]["authentication"]["nodes"]
    print("%-24s verified %d, rejected %d; tracking as unauthenticated: %s" % (
        d.split("/")[-1], a["verified"], a["rejected_total"], s["rms_error_after_1s"] == p["rms_error_after_1s"]))
print("\n=== processor in the loop, paper-4.1, 2 s, float: the Cortex-M7 image against the host's svfc")
for name, d in (("Cortex-M7 (qemu, slcan)", "out/hil-m7-paper-4.1"), ("host svfc, float", "out/hil-host-float-paper-4.1")):
    s = json.load(open(d + "/summary.json"))
    c = s["can"]
    rms = [x * 180 / math.pi for x in s["rms_error_after_1s"]]
    board = s.get("board", {})
    print("%-24s %-6s events %4d  act.frm %5d  rms %.4f %.4f %.4f deg  %5.0f steps/s%s" % (
        name, c["interface"], s["events"], c["actuator_frames"] + c["keepalive_frames"], *rms,
        c["lockstep_steps_per_s"],
        ("  stack %d B" % board["stack_high_water_bytes"]) if "stack_high_water_bytes" in board else ""))
print("psi gov: yaw error against the governed (flyable) yaw reference the controller follows (docs/flight.md);")
print("the paper's controller follows the scenario's reference itself, so there the two columns agree.")
print("flyable+mems: the mems sensor suite, declared to the firmware, with profiles/overlays/real-sensors.toml (the")
print("predicted hold, ACT_CRV; docs/sensing.md); its periodic baseline holds each command (ACT_CMD).")
PY
