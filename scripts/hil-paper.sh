#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Runs host-in-the-loop over vcan0 (which must exist: see scripts/vcan-vm.sh) and prints each summary, then
# a one-table digest:
#   the paper's scenarios with the paper's controller and ideal actuators (the reproduction), and
#   pitch-sine and pitch-sine-dist with the flyable profile and the servo model (travel, slew, 20 ms lag),
# each with and without the event trigger. Extra arguments go to every svsim hil call.
set -euo pipefail
cd "$(dirname "$0")/.."
svsim=build/host-release/sim_host/svsim
cases=("paper paper-4.1" "paper paper-4.2-case1" "paper paper-4.2-case2" "flyable pitch-sine" "flyable pitch-sine-dist")
for c in "${cases[@]}"; do
  read -r profile scenario <<<"$c"
  model=(); [ "$profile" = flyable ] && model=(--profile flyable --actuator servo)
  for mode in trigger no-trigger; do
    dir=out/hil-$scenario; flags=()
    [ "$profile" = flyable ] && dir=out/hil-flyable-$scenario
    if [ "$mode" = no-trigger ]; then dir=$dir-no-trigger; flags=(--no-trigger); fi
    echo "=== $scenario, $profile profile ($mode): svfc and svsim over vcan0, lockstep"
    "$svsim" hil --scenario "$scenario" "${model[@]}" "${flags[@]}" --out-dir "$dir" "$@"
  done
done
/usr/bin/python3 - <<'PY'
import json, math
print("\n=== digest (errors after t = 1 s, deg; traffic from the bus)")
print("%-24s %-8s %-7s %8s %9s %9s %10s %8s %8s %8s %8s" % ("scenario", "profile", "trigger", "ratio", "act.frm",
      "baseline", "reduction", "rms phi", "rms th", "rms psi", "psi gov"))
for profile, sc, prefix in (("paper", "paper-4.1", ""), ("paper", "paper-4.2-case1", ""), ("paper", "paper-4.2-case2", ""),
                            ("flyable", "pitch-sine", "flyable-"), ("flyable", "pitch-sine-dist", "flyable-")):
    for suffix, mode in (("", "on"), ("-no-trigger", "off")):
        s = json.load(open("out/hil-%s%s%s/summary.json" % (prefix, sc, suffix)))
        c = s["can"]
        rms = [x * 180 / math.pi for x in s["rms_error_after_1s"]]
        gov = s["rms_error_flyable_after_1s"][2] * 180 / math.pi
        print("%-24s %-8s %-7s %7.2f%% %9d %9d %9.2f%% %8.4f %8.4f %8.4f %8.4f" % (
            sc, profile, mode, 100 * s["trigger_ratio"], c["actuator_frames"] + c["keepalive_frames"],
            c["periodic_baseline"]["actuator_frames"], c["reduction_percent"]["actuator_frames"], *rms, gov))
print("psi gov: yaw error against the governed (flyable) yaw reference the controller follows (docs/flight.md);")
print("the paper's controller follows the scenario's reference itself, so there the two columns agree.")
PY
