#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""The bus fault campaign of docs/reliability.md, in one command (it needs vcan0: run it in the VM):

    bash scripts/vcan-vm.sh -- /usr/bin/python3 tools/fault_campaign.py [--duration 5] [--out build/fault_campaign] [--auth]

Every fault class of `svsim hil --fault` at three levels (1 %, 5 %, 20 % where it is a probability; three
delays, babble rates and outage lengths otherwise), with the flyable profile and the servo model on
pitch-sine, lockstep, the same fault seed for all. Each row: how the run ended (completed, or the exit code
and message), the firmware's degraded/failsafe steps (its status in every acknowledgement), the tracking
error after 1 s against the clean run's, and the frame accounting of both directions:
  firmware -> simulator:  sent = received + lost on the bus - late (late frames are found again)
  simulator -> firmware:  generated = silenced + lost + sent - duplicated + still delayed at the end
with the residual of each balance (0: every frame accounted). Writes OUT/results.md (the table) and
OUT/<case>/summary.json; prints the table. A progress line per run.
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time

import hil_run

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def cases():
    c = [("clean", [], "no fault")]
    for p in (0.01, 0.05, 0.20):
        c.append((f"loss-sensor-{p:g}", [f"loss:dir=sensor,p={p:g}"], f"Bernoulli loss {p:.0%}, sensor frames"))
    for p in (0.01, 0.05, 0.20):
        c.append((f"loss-actuator-{p:g}", [f"loss:dir=actuator,p={p:g}"], f"Bernoulli loss {p:.0%}, firmware frames"))
    for r in (0.01, 0.05, 0.20):
        # Gilbert-Elliott: bursts of 5 frames on average (p_bg = 0.2), stationary loss r = p_gb / (p_gb + p_bg).
        p_gb = r * 0.2 / (1 - r)
        c.append((f"burst-{r:g}", [f"burst:p_gb={p_gb:.6g},p_bg=0.2,loss_good=0,loss_bad=1"],
                  f"burst loss {r:.0%} (mean burst 5 frames), both directions"))
    for steps, jitter in ((1, 0), (2, 2), (5, 5)):
        c.append((f"delay-{steps}-{jitter}", [f"delay:steps={steps},jitter={jitter}"],
                  f"delay {steps} steps + jitter 0-{jitter}, both directions"))
    for kind, what in (("dup", "duplication"), ("reorder", "reordering"), ("corrupt", "one bit flipped")):
        for p in (0.01, 0.05, 0.20):
            c.append((f"{kind}-{p:g}", [f"{kind}:p={p:g}"], f"{what} {p:.0%}, both directions"))
    for rate in (0.1, 1.0, 5.0):
        c.append((f"babble-{rate:g}", [f"babble:rate={rate:g}"], f"foreign node, {rate:g} random frames per step"))
    for length in (0.05, 0.2, 1.0):
        c.append((f"silence-{length:g}", [f"silence:at=2,for={length:g}"], f"sensor node silent {length * 1e3:g} ms"))
    for length in (0.05, 0.2, 1.0):
        c.append((f"link-{length:g}", [f"link:at=2,for={length:g}"], f"bus down {length * 1e3:g} ms, both directions"))
    c.append(("death-fin1", ["death:node=1,at=2"], "fin 1's node dies at 2 s"))
    c.append(("death-cavitator", ["death:node=0,at=2"], "the cavitator's node dies at 2 s"))
    return c


def deg(x):
    return x * 180.0 / math.pi


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--svsim", default=os.path.join(ROOT, "build/host-release/sim_host/svsim"))
    ap.add_argument("--out", default=os.path.join(ROOT, "build/fault_campaign"))
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--auth", action="store_true",
                    help="authenticated frames (--auth-key): a throw-away key and epoch files in OUT/keys")
    a = ap.parse_args()
    if not (a.duration >= 1.5 and math.isfinite(a.duration)):
        print("fault_campaign: --duration must be at least 1.5 s (errors are taken after 1 s)", file=sys.stderr)
        return 2
    if not os.access(a.svsim, os.X_OK):
        print(f"fault_campaign: no svsim at {a.svsim} (build the host-release preset)", file=sys.stderr)
        return 2
    os.makedirs(a.out, exist_ok=True)
    base = [a.svsim, "hil", "--scenario", "pitch-sine", "--profile", "flyable", "--actuator", "servo",
            "--duration", f"{a.duration:g}", "--fault-seed", str(a.seed), "--quiet", "--no-candump"]
    if a.auth:
        keys = os.path.join(a.out, "keys")
        shutil.rmtree(keys, ignore_errors=True)
        subprocess.run(["bash", os.path.join(ROOT, "scripts/auth-provision.sh"), keys], check=True, capture_output=True)
        base += ["--auth-key", os.path.join(keys, "bus.key"), "--auth-epoch-dir", keys]
    rows, clean = [], None
    all_cases = cases()
    t0 = time.time()
    for i, (name, faults, what) in enumerate(all_cases):
        d = os.path.join(a.out, name)
        cmd = base + ["--out-dir", d] + sum((["--fault", f] for f in faults), [])
        code, msg = hil_run.run(cmd, i, len(all_cases), name, t0)
        row = {"name": name, "what": what, "faults": faults, "exit": code, "message": msg,
               "command": " ".join(cmd)}
        sp = os.path.join(d, "summary.json")
        if code == 0 and os.path.exists(sp):
            s = json.load(open(sp))
            c = s["can"]
            acc, fl = c["accounting"], c["faults"]
            fw, sim = acc["firmware_to_simulator"], acc["simulator_to_firmware"]
            row["fw_balance"] = fw["sent"] - (fw["received"] + fw["lost_on_bus"] - fw["late"])
            row["sim_balance"] = sim["generated"] - (sim["silenced"] + fl["sensor"]["lost"] + sim["sent"] + sim["tx_failures"]
                                                     - fl["sensor"]["duplicated"] + fl["sensor"]["pending_at_end"])
            row["fw_sent"], row["fw_lost"], row["fw_late"] = fw["sent"], fw["lost_on_bus"], fw["late"]
            row["sensor_lost"] = fl["sensor"]["lost"] + sim["silenced"]
            row["missing_at_fw"] = sim["missing_at_firmware"]
            row["fw_rejected"] = sim["firmware_rejected"]
            # With authentication the nodes' rejections include their link's (bad_mac, replayed, ...); the
            # firmware's (its acknowledgements' count) include its link's already.
            row["nodes_rejected"] = c["actuator_nodes"]["rejected_total"] + (
                c["authentication"]["nodes"]["rejected_total"] if "authentication" in c else 0)
            row["timeouts"] = c["actuator_nodes"]["timeouts_to_neutral"]
            held = s.get("held_steps", {})
            row["stale"] = held.get("sample_stale", 0)
            row["failsafe"] = held.get("failsafe", 0)
            row["held_other"] = sum(v for k, v in held.items() if k not in ("sample_stale", "failsafe"))
            rms = [deg(x) for x in s["rms_error_after_1s"]]
            row["rms_norm"] = math.sqrt(sum(x * x for x in rms))
            row["rms_pitch"] = rms[1]
            if name == "clean":
                clean = row
        rows.append(row)

    def ratio(r, k):
        return f"{r[k] / clean[k]:.2f}" if clean and clean.get(k) else "-"

    lines = ["| fault | outcome | stale steps / failsafe entries | RMS norm after 1 s (deg) | x clean | pitch x clean "
             "| firmware frames sent / lost / late | sensor frames lost | missing at the firmware | rejected (firmware / nodes) "
             "| nodes timed out | accounted (residuals) |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        if "rms_norm" not in r:
            lines.append(f"| {r['what']} (`{' '.join(r['faults'])}`) | exit {r['exit']}: {r['message']} "
                         "| - | - | - | - | - | - | - | - | - | - |")
            continue
        ok = r["fw_balance"] == 0 and r["sim_balance"] == 0
        spec = f" (`{' '.join(r['faults'])}`)" if r["faults"] else ""
        lines.append(f"| {r['what']}{spec} | completed | {r['stale']} / {r['failsafe']} | {r['rms_norm']:.4f} | {ratio(r, 'rms_norm')} "
                     f"| {ratio(r, 'rms_pitch')} | {r['fw_sent']} / {r['fw_lost']} / {r['fw_late']} | {r['sensor_lost']} "
                     f"| {r['missing_at_fw']} | {r['fw_rejected']} / {r['nodes_rejected']} | {r['timeouts']} "
                     f"| {'yes' if ok else 'NO'} ({r['fw_balance']}, {r['sim_balance']}) |")
    hil_run.write_results(a.out, lines, rows, t0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
