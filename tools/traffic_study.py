#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""The bus-traffic / accuracy trade-off study of docs/traffic.md, in one command.

Usage: /usr/bin/python3 tools/traffic_study.py [--svsim build/host-release/sim_host/svsim] [--out OUT_DIR]
                                               [--img docs/img/traffic] [--jobs 2]

Every run goes through the CAN codec and the firmware application (`svsim sweep --codec`, byte-identical to
the lockstep host-in-the-loop run over vcan). Sweeps:
  paper    paper-4.1 and paper-4.2-case1, paper profile, ideal actuators: trigger.a_et x trigger.g_et x
           node.deadband_lsb (tau trigger, the paper's).
  flyable  pitch-sine and pitch-sine-dist, flyable profile, servo actuators: trigger.space=effect with
           trigger.a_et x trigger.g_effect (one value for all four axes) x node.deadband_lsb, and
           trigger.space=actuator with trigger.a_et x trigger.g_actuator_rad x node.deadband_lsb.
Each scenario also gets its periodic run (--no-trigger): the reference for the accuracy and 100 % frames.

"Actuator frames" are triggered + keepalive frames in percent of the periodic baseline (5 per step); "RMS
error" is the RMS over t >= 1 s of the attitude error vector, sqrt(rms_phi^2 + rms_theta^2 + rms_psi^2), in
degrees, from the sweep rows. The table gives, per sweep, the point with the fewest frames whose RMS is
within 1.2x the periodic run's (docs/traffic.md's goal: at most 5 % of the periodic frames at that RMS), and the same with the pitch RMS within 1.2x as
well (pitch is the commanded axis of pitch-sine; in pitch-sine-dist the norm is dominated by a yaw drift of
2.2 deg that no trigger setting changes). The plots show the norm. Writes OUT_DIR/<sweep>.csv (the sweep rows), OUT_DIR/results.md (the tables of
docs/traffic.md) and one PNG per scenario in --img.
"""
import argparse
import csv
import math
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PAPER_EXECUTION_PERCENT = 17.39  # the paper's execution frequency (Sec. 4.1: 82.61 % fewer executions)
ACCEPT_FRAMES_PERCENT = 5.0  # docs/traffic.md's goal: actuator frames <= 5 % of periodic
ACCEPT_RMS_FACTOR = 1.2  # ... at an RMS error <= 1.2 x the periodic run's

SWEEPS = {
    # name: (scenario, base arguments, grid arguments)
    "paper-4.1": ("paper-4.1", ["--profile", "paper"],
                  ["trigger.a_et=0,0.05,0.1,0.2,0.4", "trigger.g_et=0.003,0.01,0.03,0.1,0.3,1",
                   "node.deadband_lsb=1,100,1000"]),
    "paper-4.2-case1": ("paper-4.2-case1", ["--profile", "paper"],
                        ["trigger.a_et=0,0.1,0.4", "trigger.g_et=0.01,0.1,1", "node.deadband_lsb=1,100,1000"]),
}
for sc in ("pitch-sine", "pitch-sine-dist"):
    flyable = ["--profile", "flyable", "--actuator", "servo"]
    SWEEPS[sc + "-effect"] = (sc, flyable + ["--set", "trigger.space=effect"],
                              ["trigger.a_et=0,0.1,0.3,0.5", "trigger.g_effect=0.02,0.05,0.1,0.2,0.3,0.5,1",
                               "node.deadband_lsb=1,10,30,100"])
    SWEEPS[sc + "-actuator"] = (sc, flyable + ["--set", "trigger.space=actuator"],
                                ["trigger.a_et=0,0.1,0.3,0.5",
                                 "trigger.g_actuator_rad=0.0001,0.0003,0.001,0.002,0.005,0.01,0.02",
                                 "node.deadband_lsb=1,10,30,100"])


def rms_norm(row):
    return math.sqrt(sum(float(row[k]) ** 2 for k in ("rms_phi_deg", "rms_theta_deg", "rms_psi_deg")))


def run_sweep(svsim, name, out_dir, jobs, periodic=False):
    scenario, base, grid = SWEEPS[name]
    path = os.path.join(out_dir, name + ("-periodic" if periodic else "") + ".csv")
    if os.path.exists(path):
        os.remove(path)
    cmd = [svsim, "sweep", "--scenario", scenario, "--codec", "--quiet", "-j", str(jobs), "--out", path] + base
    if periodic:
        cmd += ["--no-trigger", "--grid", "node.deadband_lsb=1"]
    else:
        for g in grid:
            cmd += ["--grid", g]
    print(" ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)
    with open(path) as f:
        return [r for r in csv.DictReader(f) if r["status"] == "ok"], path


def label(row, keys):
    return ", ".join("%s=%s" % (k.replace("trigger_", "").replace("node_", ""), row[k]) for k in keys)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--svsim", default="build/host-release/sim_host/svsim")
    ap.add_argument("--out", default="build/traffic_study")
    ap.add_argument("--img", default="docs/img/traffic")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    os.makedirs(a.img, exist_ok=True)
    md = []
    by_scenario = {}
    for name in SWEEPS:
        rows, _ = run_sweep(a.svsim, name, a.out, a.jobs)
        scenario = SWEEPS[name][0]
        if scenario not in by_scenario:
            periodic, _ = run_sweep(a.svsim, name, a.out, a.jobs, periodic=True)
            by_scenario[scenario] = {"periodic": periodic[0], "series": []}
        by_scenario[scenario]["series"].append((name, rows))

    md.append("| scenario | sweep | within 1.2x periodic RMS of | runs | periodic RMS (deg) | fewest frames at | "
              "frames (% of periodic) | keepalive share | RMS (deg) | pitch RMS / periodic | trigger ratio | <= 5 % |")
    md.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for scenario, d in by_scenario.items():
        p = d["periodic"]
        p_rms = rms_norm(p)
        fig, ax = plt.subplots(figsize=(8, 5.2))
        markers = {"paper": "o", "effect": "s", "actuator": "^"}
        for name, rows in d["series"]:
            kind = "paper" if name.startswith("paper") else name.rsplit("-", 1)[1]
            keys = [k for k in rows[0] if (k.startswith("trigger_") and k != "trigger_ratio") or k.startswith("node_")]
            for db in sorted({r["node_deadband_lsb"] for r in rows}, key=float):
                sel = [r for r in rows if r["node_deadband_lsb"] == db]
                ax.scatter([float(r["actuator_frames_percent"]) for r in sel], [rms_norm(r) for r in sel],
                           marker=markers[kind], s=22, alpha=0.75,
                           label="%s trigger, deadband %s LSB (%g mrad)" % (kind, db, float(db) * 1e-2))
            for criterion in ("norm", "norm and pitch"):
                ok = [r for r in rows if rms_norm(r) <= ACCEPT_RMS_FACTOR * p_rms and
                      (criterion == "norm" or
                       float(r["rms_theta_deg"]) <= ACCEPT_RMS_FACTOR * float(p["rms_theta_deg"]))]
                best = min(ok, key=lambda r: float(r["actuator_frames_percent"])) if ok else None
                if best is None:
                    md.append("| %s | %s | %s | %d | %.4g | none | - | - | - | - | - | no |" % (
                        scenario, name, criterion, len(rows), p_rms))
                    continue
                frames = float(best["actuator_frames_percent"])
                n = int(best["actuator_frames"]) + int(best["keepalive_frames"])
                keep = int(best["keepalive_frames"]) / max(1, n)
                md.append("| %s | %s | %s | %d | %.4g | %s | %.2f | %.0f %% | %.4g | %.2f | %.2f %% | %s |" % (
                    scenario, name, criterion, len(rows), p_rms, label(best, keys), frames, 100 * keep,
                    rms_norm(best), float(best["rms_theta_deg"]) / float(p["rms_theta_deg"]),
                    100 * float(best["trigger_ratio"]), "yes" if frames <= ACCEPT_FRAMES_PERCENT else "no"))
                if criterion == "norm":
                    ax.annotate("best (%s)" % kind, (frames, rms_norm(best)), textcoords="offset points",
                                xytext=(6, 6), fontsize=7)
        ax.scatter([100.0], [p_rms], marker="*", s=160, color="k", zorder=5, label="periodic (trigger off)")
        ax.axhline(ACCEPT_RMS_FACTOR * p_rms, color="grey", ls="--", lw=0.8, label="1.2 x periodic RMS")
        ax.axvline(PAPER_EXECUTION_PERCENT, color="tab:red", ls=":", lw=1.2, label="paper: 17.39 % executions")
        ax.axvline(ACCEPT_FRAMES_PERCENT, color="tab:green", ls=":", lw=1.2, label="goal: 5 % of periodic")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("actuator frames, % of periodic (triggered + keepalive, over the codec)")
        ax.set_ylabel("RMS attitude error after 1 s, deg (norm over roll, pitch, yaw)")
        ax.set_title("%s: actuator frames against tracking (svsim sweep --codec)" % scenario)
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=6.5, loc="best")
        fig.tight_layout()
        png = os.path.join(a.img, "%s.png" % scenario)
        fig.savefig(png, dpi=110)
        plt.close(fig)
        print("wrote", png)
    with open(os.path.join(a.out, "results.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
