#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""The actuator-failure campaign of docs/reliability.md 7, in one command (it needs vcan0: run it in the VM):

    bash scripts/vcan-vm.sh -- /usr/bin/python3 tools/actuator_campaign.py [--out build/actuator_campaign] [--set KEY=VALUE ...]

Every scenario in scenarios/ with the flyable profile and the servo model, lockstep over vcan (`svsim hil`),
the actuator nodes reporting their position every 10 ms (actuator.feedback_ms) and the firmware's failure
detection as the profile sets it (node.actuator_fault_ms = 30): each actuator (cavitator, fins 1-4) in turn fails at t = 2 s in
each of three ways: its node dies (`--fault death`: no frames, the surface stays where it was), its surface
sticks where it is (`stuck:pos=last`, the node still reports) or at neutral (`stuck:pos=neutral`); each
scenario's clean run first. Then the same failures on pitch-sine without the detection (node.actuator_fault_ms =
0), for comparison. Each row: how the run ended (completed, or the exit code and the time of divergence), the
actuator FC_STATUS reported failed and when, the roll, pitch and yaw RMS after 1 s against the flyable
reference (deg) and their norm against the clean run's. `--set` passes firmware or simulator keys to every
run. Writes OUT/results.md (the table) and OUT/results.json; prints the table. A progress line per run.
"""
import json
import math
import os
import sys
import time

import hil_run

ACTUATORS = ("cavitator", "fin1", "fin2", "fin3", "fin4")
KINDS = (("death", "node dies"), ("stuck:pos=last", "stuck where it is"), ("stuck:pos=neutral", "stuck at neutral"))
ONSET_S, END_S = 2.0, 5.0


def deg(x):
    return x * 180.0 / math.pi


def fault(kind, node):
    name, _, pos = kind.partition(":")
    return f"{name}:node={node},at={ONSET_S:g}" + (f",{pos}" if pos else "")


def cases(scenarios):
    c = []
    for s in scenarios:
        c.append((s, None, None, True))
        c += [(s, kind, node, True) for node in range(5) for kind, _ in KINDS]
    c += [("pitch-sine", kind, node, False) for node in range(5) for kind, _ in KINDS]
    return c


def main():
    parsed = hil_run.scenario_campaign("actuator_campaign", __doc__)
    if parsed is None:
        return 2
    a, scenarios, extra = parsed
    all_cases = cases(scenarios)
    rows, clean = [], {}
    t0 = time.time()
    for i, (scenario, kind, node, detect) in enumerate(all_cases):
        what = "clean" if kind is None else f"{ACTUATORS[node]}-{kind.replace(':pos=', '-')}"
        name = f"{scenario}-{what}" + ("" if detect else "-undetected")
        d = os.path.join(a.out, name)
        cmd = [a.svsim, "hil", "--scenario", scenario, "--profile", "flyable", "--actuator", "servo",
               "--duration", f"{END_S:g}", "--quiet", "--no-candump", "--out-dir", d,
               "--set", "actuator.feedback_ms=10"] + ([] if detect else ["--set", "node.actuator_fault_ms=0"]) + extra
        if kind is not None:
            cmd += ["--fault", fault(kind, node)]
        code, msg = hil_run.run(cmd, i, len(all_cases), name, t0, width=40)
        row = {"scenario": scenario, "actuator": None if node is None else ACTUATORS[node], "kind": kind,
               "detection": detect, "exit": code, "message": msg, "command": " ".join(cmd)}
        sp = os.path.join(d, "summary.json")
        if code == 0 and os.path.exists(sp):
            s = json.load(open(sp))
            f = s["can"]["firmware_failed_actuator"]
            row["reported"] = f["last_status"]
            row["reported_at_s"] = f["first_reported_s"]
            row["rms_deg"] = [deg(x) for x in s["rms_error_flyable_after_1s"]]
            row["rms_norm_deg"] = math.sqrt(sum(x * x for x in row["rms_deg"]))
            if kind is None:
                clean[scenario] = row
        rows.append(row)

    kinds = dict(KINDS)
    lines = ["| scenario | failure at 2 s | detection | outcome | FC_STATUS reports (at) | RMS after 1 s, roll / pitch "
             "/ yaw (deg) | RMS norm (deg) | x clean |",
             "|---|---|---|---|---|---:|---:|---:|"]
    for r in rows:
        what = "none" if r["kind"] is None else f"{r['actuator']}: {kinds[r['kind']]}"
        det = "on" if r["detection"] else "off"
        if "rms_deg" not in r:
            lines.append(f"| {r['scenario']} | {what} | {det} | exit {r['exit']}: {r['message']} | - | - | - | - |")
            continue
        c = clean.get(r["scenario"])
        x = f"{r['rms_norm_deg'] / c['rms_norm_deg']:.1f}" if c and c["rms_norm_deg"] > 0 else "-"
        rep = r["reported"] + (f" ({r['reported_at_s']:.2f} s)" if r["reported_at_s"] >= 0 else "")
        m = " / ".join(f"{v:.4f}" for v in r["rms_deg"])
        lines.append(f"| {r['scenario']} | {what} | {det} | completed | {rep} | {m} | {r['rms_norm_deg']:.4f} | {x} |")
    hil_run.write_results(a.out, lines, rows, t0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
