#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""The sensor-outage campaign of docs/reliability.md 6, in one command (it needs vcan0: run it in the VM):

    bash scripts/vcan-vm.sh -- /usr/bin/python3 tools/outage_campaign.py [--out build/outage_campaign] [--set KEY=VALUE ...]

Every scenario in scenarios/ with the flyable profile and the servo model, lockstep over vcan (`svsim hil`),
the sensor node silenced (`--fault silence:at=T,for=L`): outage lengths 0.2, 0.5, 1 and 2 s at t = 2 s, and
onsets 1.5, 3 and 4 s for 0.5 s; each scenario's clean run first. Each row: how the run ended (completed, or
the exit code and the time of divergence), the steps the firmware flew on its prediction (coasting) and its
failsafe entries, the roll, pitch and yaw RMS after 1 s against the flyable reference (deg) and their norm
against the clean run's. `--set` passes firmware or simulator keys to every run (e.g. --set node.coast_ms=0 for the
firmware without coasting). Writes OUT/results.md (the table) and OUT/results.json; prints the table. A
progress line per run.
"""
import json
import math
import os
import sys
import time

import hil_run

LENGTHS_AT_2 = (0.2, 0.5, 1.0, 2.0)
ONSETS_FOR_HALF = (1.5, 3.0, 4.0)


def deg(x):
    return x * 180.0 / math.pi


def cases(scenario):
    c = [(scenario, None, None)]
    c += [(scenario, 2.0, length) for length in LENGTHS_AT_2]
    c += [(scenario, onset, 0.5) for onset in ONSETS_FOR_HALF]
    return c


def main():
    parsed = hil_run.scenario_campaign("outage_campaign", __doc__)
    if parsed is None:
        return 2
    a, scenarios, extra = parsed
    all_cases = [c for s in scenarios for c in cases(s)]
    rows, clean = [], {}
    t0 = time.time()
    for i, (scenario, onset, length) in enumerate(all_cases):
        name = f"{scenario}-clean" if onset is None else f"{scenario}-at{onset:g}-for{length:g}"
        d = os.path.join(a.out, name)
        end = 5.0 if onset is None else max(5.0, onset + length + 2.5)
        cmd = [a.svsim, "hil", "--scenario", scenario, "--profile", "flyable", "--actuator", "servo",
               "--duration", f"{end:g}", "--quiet", "--no-candump", "--out-dir", d] + extra
        if onset is not None:
            cmd += ["--fault", f"silence:at={onset:g},for={length:g}"]
        code, msg = hil_run.run(cmd, i, len(all_cases), name, t0, width=34)
        row = {"scenario": scenario, "onset_s": onset, "length_s": length, "exit": code, "message": msg,
               "command": " ".join(cmd)}
        sp = os.path.join(d, "summary.json")
        if code == 0 and os.path.exists(sp):
            s = json.load(open(sp))
            row["coasting"] = s.get("coasting_steps", 0)
            row["failsafe"] = s.get("held_steps", {}).get("failsafe", 0)
            row["rms_deg"] = [deg(x) for x in s["rms_error_flyable_after_1s"]]
            row["rms_norm_deg"] = math.sqrt(sum(x * x for x in row["rms_deg"]))
            if onset is None:
                clean[scenario] = row
        rows.append(row)

    lines = ["| scenario | outage | outcome | coasting steps / failsafe | RMS after 1 s, roll / pitch / yaw (deg) "
             "| RMS norm (deg) | x clean |",
             "|---|---|---|---:|---:|---:|---:|"]
    for r in rows:
        what = "none" if r["onset_s"] is None else f"{r['length_s'] * 1e3:g} ms at {r['onset_s']:g} s"
        if "rms_deg" not in r:
            lines.append(f"| {r['scenario']} | {what} | exit {r['exit']}: {r['message']} | - | - | - | - |")
            continue
        c = clean.get(r["scenario"])
        x = f"{r['rms_norm_deg'] / c['rms_norm_deg']:.2f}" if c and c["rms_norm_deg"] > 0 else "-"
        m = " / ".join(f"{v:.4f}" for v in r["rms_deg"])
        lines.append(f"| {r['scenario']} | {what} | completed | {r['coasting']} / {r['failsafe']} | {m} "
                     f"| {r['rms_norm_deg']:.4f} | {x} |")
    hil_run.write_results(a.out, lines, rows, t0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
