#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""The event trigger with real sensors: every table and figure of docs/sensing.md.

Usage:
  /usr/bin/python3 tools/sensing_study.py [--svsim PATH] [--out-dir DIR] [--img-dir DIR] [--jobs N]

It runs svsim (the flyable profile, the `servo` actuator model, the CAN codec: the frames that would go on the
bus, identical to lockstep over vcan) and writes:
  DIR/results.md            the tables, each with the commands that produced it
  DIR/pareto_*.csv          the svsim sweep campaigns of the trade-off (one row per run, with its rerun command)
  DIR/runs/NAME/            summary.json (and trace.csv where a table needs it) of each single run
  IMG/sensing_pareto.png    actuator frames against roll/pitch RMS, per sensor preset
  IMG/sensing_goal.png      frames and RMS per scenario under the mems preset (default IMG = docs/img/sensing)
  IMG/sensing_hold.png      the trigger ratio per scenario under the three holds (mems)
  IMG/sensing_overlay.png   frames and RMS of 100 seeds per scenario with profiles/overlays/real-sensors.toml
Progress goes to stderr as a bar with the rate and the time left.
Only /usr/bin/python3 with Debian's python3-matplotlib.
"""
import argparse
import csv
import json
import math
import os
import shlex
import subprocess
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SCENARIOS = ["paper-4.1", "paper-4.2-case1", "paper-4.2-case2", "pitch-sine", "pitch-sine-dist", "roll-step",
             "roll-step-dist"]
DISTURBED = ["paper-4.2-case1", "paper-4.2-case2", "pitch-sine-dist", "roll-step-dist"]
BASE = ["--profile", "flyable", "--actuator", "servo"]
RECOMMENDED = ["--set", "trigger.min_interval_s=0.01"]  # on top of the profile (docs/sensing.md 3)
KAPPAS = [0, 2, 3, 5, 8, 12, 20]
TMINS = [0, 0.005, 0.01]
DEG = 180.0 / math.pi


class Progress:
    """One line on stderr: a bar, done/total, the rate and the time left."""

    def __init__(self, total, what):
        self.total, self.what, self.done, self.t0 = total, what, 0, time.monotonic()

    def step(self, n=1):
        self.done += n
        elapsed = time.monotonic() - self.t0
        rate = self.done / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else 0.0
        filled = int(30 * self.done / max(self.total, 1))
        sys.stderr.write("\r%-22s [%s%s] %d/%d  %.1f/s  %ds left " % (
            self.what, "#" * filled, "." * (30 - filled), self.done, self.total, rate, left))
        if self.done >= self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def run(svsim, out_dir, name, args, trace=False):
    """svsim run ARGS into out_dir/runs/name; returns (summary or None, the command as text)."""
    d = os.path.join(out_dir, "runs", name)
    os.makedirs(d, exist_ok=True)
    cmd = [svsim, "run", *args, "--out-dir", d, "--quiet"]
    if not trace:
        cmd += ["--trace", "none"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    text = "svsim run " + " ".join(shlex.quote(a) for a in args)
    if p.returncode != 0:
        return None, text, p.stderr.strip().splitlines()[0] if p.stderr.strip() else "exit %d" % p.returncode
    with open(os.path.join(d, "summary.json")) as f:
        return json.load(f), text, ""


def frames_percent(s):
    """Actuator frames (triggered and keepalive) as % of the periodic baseline (5 per step)."""
    fw = s["can"]["firmware"]
    return 100.0 * (sum(fw["command_frames_by_actuator"]) + sum(fw["keepalive_frames_by_actuator"])) / (5 * s["steps"])


def rms_deg(s):
    r = s["rms_error_flyable_after_1s"]
    return r[0] * DEG, r[1] * DEG


def goal_table(svsim, out_dir, md, prog):
    md.append("## Table G: every scenario, periodic and triggered, under the mems preset\n")
    md.append("Flyable profile, servo model, `--codec`, 10 s. Frames: actuator frames (events and keepalives) in "
              "% of the periodic baseline (5 per step: the `--no-trigger` run). RMS: roll and pitch after 1 s "
              "against the flyable reference, deg. Inter-event: min / median, ms. Columns: *uninformed* is the "
              "firmware not told of the sensor (`--set sensor.declare=off`), *declared* the profile as it is "
              "(conditioning and the noise-floor rule), *recommended* declared with a 10 ms minimum inter-event "
              "time (`--set trigger.min_interval_s=0.01`).\n")
    md.append("| scenario | periodic: frames, RMS roll / pitch | uninformed: frames, RMS | declared: frames, RMS, "
              "inter-event | recommended: frames, RMS, inter-event | goal (<= 3 %, <= 0.02 deg) |")
    md.append("|---|---|---|---|---|---|")
    rows = {}
    for sc in SCENARIOS:
        cells = []
        variants = [("periodic", ["--no-trigger"]), ("uninformed", ["--set", "sensor.declare=off"]),
                    ("declared", []), ("recommended", RECOMMENDED)]
        for tag, extra in variants:
            s, cmd, err = run(svsim, out_dir, "goal_%s_%s" % (sc, tag),
                              ["--scenario", sc, *BASE, "--codec", "--set", "sensor.preset=mems", *extra],
                              trace=(tag == "recommended" and sc in DISTURBED))
            prog.step()
            if s is None:
                cells.append("diverged (%s)" % err)
                continue
            f, (r0, r1) = frames_percent(s), rms_deg(s)
            rows[(sc, tag)] = (f, r0, r1, s)
            if tag in ("periodic", "uninformed"):
                cells.append("%.2f %%, %.4f / %.4f" % (f, r0, r1))
            else:
                ie = s["inter_event_s"]
                cells.append("%.2f %%, %.4f / %.4f, %.0f / %.0f" % (f, r0, r1, ie["min"] * 1e3, ie["median"] * 1e3))
        rec = rows.get((sc, "recommended"))
        goal = "-" if rec is None else ("met" if rec[0] <= 3.0 and max(rec[1], rec[2]) <= 0.02 else
                                       "frames %s, RMS %s" % ("ok" if rec[0] <= 3.0 else "over",
                                                             "ok" if max(rec[1], rec[2]) <= 0.02 else "over"))
        md.append("| %s | %s | %s |" % (sc, " | ".join(cells), goal))
    md.append("")
    md.append("Commands: `svsim run --scenario S --profile flyable --actuator servo --codec --set sensor.preset=mems "
              "[--no-trigger | --set sensor.declare=off | --set trigger.min_interval_s=0.01]`.\n")
    return rows


def median(v):
    return (v[len(v) // 2] + v[(len(v) - 1) // 2]) / 2


def seeded_sweep(svsim, path, args, jobs, n=20):
    """svsim sweep ARGS over sensor.seed = 1..n into path; returns (all rows, the ok rows, their sorted
    max(roll, pitch) RMS in deg)."""
    if os.path.exists(path):
        os.remove(path)
    subprocess.run([svsim, "sweep", *args, "--grid", "sensor.seed=1:%d:%d" % (n, n),
                    "--out", path, "--quiet", "--jobs", str(jobs)], check=True, capture_output=True)
    with open(path) as f:
        rows = list(csv.DictReader(f))
    ok = [r for r in rows if r["status"] == "ok"]
    return rows, ok, sorted(max(float(r["rms_phi_deg"]), float(r["rms_theta_deg"])) for r in ok)


def seeds(svsim, out_dir, md, jobs, prog):
    md.append("## Table S: twenty sensor seeds per scenario (svsim sweep)\n")
    md.append("The recommended settings of Table G, 20 runs (`--grid sensor.seed=1,...,20`; the campaign gives "
              "each run its own seed, the CSV's `seed` column, which its rerun command carries): 20 draws of the "
              "noise, the turn-on biases and the INS error. Frames in % of periodic (keepalives included); RMS: the larger of "
              "roll and pitch after 1 s against the reference, deg:\n")
    md.append("| scenario | runs ok | frames median / max | RMS median / max | diverged |")
    md.append("|---|---|---|---|---|")
    worst = [0.0, 0.0]
    for sc in SCENARIOS:
        rows, ok, rm = seeded_sweep(svsim, os.path.join(out_dir, "seeds_%s.csv" % sc),
                                    ["--scenario", sc, *BASE, "--codec", "--set", "sensor.preset=mems", *RECOMMENDED],
                                    jobs)
        prog.step()
        fr = sorted(float(r["actuator_frames_percent"]) for r in ok)
        worst = [max(worst[0], fr[-1]), max(worst[1], rm[-1])]
        md.append("| %s | %d | %.2f / %.2f %% | %.4f / %.4f | %d |" % (sc, len(ok), median(fr), fr[-1], median(rm),
                                                                     rm[-1], len(rows) - len(ok)))
    md.append("")
    md.append("Command: `svsim sweep --scenario S --profile flyable --actuator servo --codec --set sensor.preset=mems "
              "--set trigger.min_interval_s=0.01 --grid sensor.seed=1,2,...,20 --out seeds_S.csv` (each row "
              "carries its rerun command). Over all 140 runs: frames at most %.2f %%, RMS at most %.4f deg.\n"
              % (worst[0], worst[1]))


def disturbance_floor(out_dir, rows, md):
    md.append("## Table F: the disturbance floor\n")
    md.append("Under a zero-order hold, a disturbance d(t) (the true H Mf, rad/s^2) needs at least "
              "integral |d_i'(t)| dt / g_i events on axis i, with g_i the effect threshold in force "
              "(summary.json `trigger.effect_thresholds_in_force`). The recommended runs of Table G:\n")
    md.append("| scenario | thresholds roll / pitch / yaw, rad/s^2 | floor roll / pitch / yaw, events | "
              "floor (largest axis), events | events of the run |")
    md.append("|---|---|---|---|---|")
    for sc in DISTURBED:
        rec = rows.get((sc, "recommended"))
        if rec is None:
            continue
        s = rec[3]
        g = s["trigger"]["effect_thresholds_in_force"]
        path = os.path.join(out_dir, "runs", "goal_%s_recommended" % sc, "trace.csv")
        total = [0.0, 0.0, 0.0]
        prev = None
        with open(path) as f:
            for row in csv.DictReader(f):
                h = [float(row["hmf_%d" % (i + 1)]) for i in range(3)]
                if prev is not None:
                    for i in range(3):
                        total[i] += abs(h[i] - prev[i])
                prev = h
        floor = [total[i] / g[i] for i in range(3)]
        md.append("| %s | %.3f / %.3f / %.3f | %.0f / %.0f / %.0f | %.0f | %d |" % (
            sc, g[0], g[1], g[2], floor[0], floor[1], floor[2], max(floor), s["events"]))
    md.append("")


def pareto(svsim, out_dir, md, jobs, prog):
    md.append("## Table P: the trade-off per sensor preset (svsim sweep)\n")
    md.append("pitch-sine-dist, flyable, servo, `--codec`; the grid: `sensing.trigger_sigmas` = %s and "
              "`trigger.min_interval_s` = %s s. Frames in %% of periodic (keepalives included); RMS roll and "
              "pitch after 1 s against the reference, deg. The Pareto points (no other point has both fewer "
              "frames and a smaller RMS):\n" % (",".join(map(str, KAPPAS)), ",".join(map(str, TMINS))))
    md.append("| preset | kappa | T_min, s | frames | RMS roll / pitch | trigger ratio |")
    md.append("|---|---|---|---|---|---|")
    curves = {}
    for preset in ["ideal", "tactical", "mems"]:
        path = os.path.join(out_dir, "pareto_%s.csv" % preset)
        cmd = [svsim, "sweep", "--scenario", "pitch-sine-dist", *BASE, "--codec", "--set", "sensor.preset=" + preset,
               "--grid", "sensing.trigger_sigmas=" + ",".join(map(str, KAPPAS)),
               "--grid", "trigger.min_interval_s=" + ",".join(map(str, TMINS)), "--out", path, "--quiet",
               "--jobs", str(jobs)]
        if os.path.exists(path):
            os.remove(path)
        subprocess.run(cmd, check=True, capture_output=True)
        prog.step()
        pts = []
        with open(path) as f:
            for r in csv.DictReader(f):
                if r["status"] != "ok":
                    continue
                pts.append((float(r["actuator_frames_percent"]), max(float(r["rms_phi_deg"]), float(r["rms_theta_deg"])),
                            float(r["sensing_trigger_sigmas"]), float(r["trigger_min_interval_s"]),
                            float(r["rms_phi_deg"]), float(r["rms_theta_deg"]), float(r["trigger_ratio"])))
        front = [p for p in pts if not any(q[0] <= p[0] and q[1] <= p[1] and (q[0] < p[0] or q[1] < p[1]) for q in pts)]
        front.sort()
        # Points with the same outcome (the ideal sensor: kappa changes nothing) once, at the smallest kappa.
        seen, unique = set(), []
        for p in sorted(front, key=lambda p: (p[0], p[1], p[2])):
            if (p[0], p[1]) not in seen:
                seen.add((p[0], p[1]))
                unique.append(p)
        front = unique
        curves[preset] = (pts, front)
        for p in front:
            md.append("| %s | %g | %g | %.2f %% | %.4f / %.4f | %.2f %% |" % (preset, p[2], p[3], p[0], p[4], p[5],
                                                                           100 * p[6]))
    md.append("")
    md.append("Command: `svsim sweep --scenario pitch-sine-dist --profile flyable --actuator servo --codec --set "
              "sensor.preset=PRESET --grid sensing.trigger_sigmas=%s --grid trigger.min_interval_s=%s --out "
              "pareto_PRESET.csv`.\n" % (",".join(map(str, KAPPAS)), ",".join(map(str, TMINS))))
    return curves


def paper_under_noise(svsim, out_dir, md, prog):
    md.append("## Table N: the paper's own trigger under noise\n")
    md.append("paper-4.1 with the paper profile (its trigger on tau, ideal actuators), `--codec`, 10 s:\n")
    md.append("| preset | declared to the firmware | trigger ratio | frames | RMS roll / pitch / yaw, deg |")
    md.append("|---|---|---|---|---|")
    for preset in ["ideal", "tactical", "mems"]:
        for declare in (["on", "off"] if preset != "ideal" else ["on"]):
            s, cmd, err = run(svsim, out_dir, "paper_%s_%s" % (preset, declare),
                              ["--scenario", "paper-4.1", "--codec", "--set", "sensor.preset=" + preset, "--set",
                               "sensor.declare=" + declare])
            prog.step()
            if s is None:
                md.append("| %s | %s | diverged (%s) | | |" % (preset, declare, err))
                continue
            r = s["rms_error_after_1s"]
            md.append("| %s | %s | %.2f %% | %.2f %% | %.4f / %.4f / %.4f |" % (
                preset, declare, 100 * s["trigger_ratio"], frames_percent(s), r[0] * DEG, r[1] * DEG, r[2] * DEG))
    md.append("")
    md.append("Command: `svsim run --scenario paper-4.1 --codec --set sensor.preset=PRESET --set sensor.declare=on|off`.\n")


def holds(svsim, out_dir, md, jobs, prog):
    """Table H (the three holds per scenario), Table I (the predicted hold's minimum interval) and Table J (its
    seeds); returns {(scenario, preset, hold): trigger ratio %} for the figure."""
    md.append("## Table H: the hold between events (in-process)\n")
    md.append("What the actuators do between two events: hold the command (`trigger.hold = zero`, the zero-order "
              "hold, what ACT_CMD carries), extrapolate it along a filtered slope of its past change (`first`), or "
              "follow the curve the firmware's own closed loop predicts (`predicted`: the quadratic fitted to the "
              "commands a copy of the controller sends flying its 6-DOF model for 40 ms, ACT_CRV on a bus). The "
              "three are compared in-process here (no `--codec`: `first` has no frame; `predicted` over the bus is "
              "Table K), so the trigger ratio (events in % of the steps; an event sends five frames) stands for the "
              "frames. Flyable, servo, 10 ms minimum inter-event time:\n")
    md.append("| scenario | preset | hold | trigger ratio | RMS roll / pitch, deg | inter-event min / median, ms |")
    md.append("|---|---|---|---|---|---|")
    ratios = {}
    for sc in SCENARIOS:
        for preset in ["ideal", "mems"]:
            for hold in ["zero", "first", "predicted"]:
                s, cmd, err = run(svsim, out_dir, "hold_%s_%s_%s" % (sc, preset, hold),
                                  ["--scenario", sc, *BASE, "--set", "sensor.preset=" + preset, *RECOMMENDED, "--set",
                                   "trigger.hold=" + hold])
                prog.step()
                if s is None:
                    md.append("| %s | %s | %s | diverged (%s) | | |" % (sc, preset, hold, err))
                    continue
                r0, r1 = rms_deg(s)
                ie = s["inter_event_s"]
                ratios[(sc, preset, hold)] = 100 * s["trigger_ratio"]
                md.append("| %s | %s | %s | %.2f %% | %.4f / %.4f | %.0f / %.0f |" % (
                    sc, preset, hold, 100 * s["trigger_ratio"], r0, r1, ie["min"] * 1e3, ie["median"] * 1e3))
    md.append("")
    md.append("Command: `svsim run --scenario S --profile flyable --actuator servo --set sensor.preset=P --set "
              "trigger.min_interval_s=0.01 --set trigger.hold=zero|first|predicted`.\n")

    md.append("## Table I: the predicted hold's minimum inter-event time (in-process, mems)\n")
    md.append("The largest trigger ratio and the largest roll/pitch RMS over the seven scenarios, and how many "
              "diverged:\n")
    md.append("| hold | T_min, ms | trigger ratio per scenario (paper-4.1 ... roll-step-dist) | largest ratio | "
              "largest RMS, deg | diverged |")
    md.append("|---|---|---|---|---|---|")
    for hold, tmins in [("zero", ["0.01", "0.02"]), ("predicted", ["0.01", "0.015", "0.02"])]:
        for tmin in tmins:
            per, worst_r, div = [], 0.0, 0
            for sc in SCENARIOS:
                s, cmd, err = run(svsim, out_dir, "tmin_%s_%s_%s" % (hold, tmin, sc),
                                  ["--scenario", sc, *BASE, "--set", "sensor.preset=mems", "--set",
                                   "trigger.min_interval_s=" + tmin, "--set", "trigger.hold=" + hold])
                prog.step()
                if s is None:
                    div += 1
                    per.append("div.")
                    continue
                per.append("%.2f" % (100 * s["trigger_ratio"]))
                worst_r = max(worst_r, *rms_deg(s))
            ok = [float(p) for p in per if p != "div."]
            md.append("| %s | %.0f | %s | %s | %.4f | %d |" % (
                hold, 1e3 * float(tmin), " / ".join(per), "%.2f %%" % max(ok) if ok else "-", worst_r, div))
    md.append("")
    md.append("Command: `svsim run --scenario S --profile flyable --actuator servo --set sensor.preset=mems --set "
              "trigger.min_interval_s=T --set trigger.hold=H`.\n")

    md.append("## Table J: the predicted hold over twenty sensor seeds (svsim sweep, in-process, mems)\n")
    md.append("| scenario | runs ok | trigger ratio median / max | RMS median / max, deg | diverged |")
    md.append("|---|---|---|---|---|")
    for sc in SCENARIOS:
        rows, ok, rms = seeded_sweep(svsim, os.path.join(out_dir, "seeds_predicted_%s.csv" % sc),
                                     ["--scenario", sc, *BASE, "--set", "sensor.preset=mems", *RECOMMENDED, "--set",
                                      "trigger.hold=predicted"], jobs)
        prog.step()
        ratio = sorted(100 * float(r["trigger_ratio"]) for r in ok)
        if ok:
            md.append("| %s | %d | %.2f / %.2f %% | %.4f / %.4f | %d |" % (
                sc, len(ok), median(ratio), ratio[-1], median(rms), rms[-1], len(rows) - len(ok)))
        else:
            md.append("| %s | 0 | - | - | %d |" % (sc, len(rows)))
    md.append("")
    md.append("Command: `svsim sweep --scenario S --profile flyable --actuator servo --set sensor.preset=mems --set "
              "trigger.min_interval_s=0.01 --set trigger.hold=predicted --grid sensor.seed=1,2,...,20 --out "
              "seeds_predicted_S.csv`.\n")
    return ratios


def over_the_bus(svsim, out_dir, md, prog):
    md.append("## Table K: the predicted hold over the bus (ACT_CRV, `--codec`, mems)\n")
    md.append("The curves as ACT_CRV frames (hal/can/protocol.hpp): the firmware application over the in-process bus "
              "with the simulator's actuator nodes following them, byte-identical to lockstep over vcan. Frames: "
              "actuator frames (events and keepalives; an ACT_CRV is 8 bytes, an ACT_CMD 5) in % of the periodic "
              "baseline; events in % of the steps; RMS roll / pitch after 1 s against the flyable reference, deg. "
              "Flyable, servo, 10 ms minimum inter-event time:\n")
    md.append("| scenario | zero hold: frames, events, RMS | predicted, keepalive 50 ms: frames (keepalives), events, "
              "RMS | predicted, keepalive 100 ms: frames (keepalives), events, RMS |")
    md.append("|---|---|---|---|")
    for sc in SCENARIOS:
        cells = []
        for tag, extra in (("zero", []), ("pred50", ["--set", "trigger.hold=predicted"]),
                           ("pred100", ["--set", "trigger.hold=predicted", "--set", "node.keepalive_ms=100"])):
            s, cmd, err = run(svsim, out_dir, "bus_%s_%s" % (sc, tag),
                              ["--scenario", sc, *BASE, "--codec", "--set", "sensor.preset=mems", *RECOMMENDED, *extra])
            prog.step()
            if s is None:
                cells.append("diverged (%s)" % err)
                continue
            r0, r1 = rms_deg(s)
            ka = sum(s["can"]["firmware"]["keepalive_frames_by_actuator"])
            if tag == "zero":
                cells.append("%.2f %%, %.2f %%, %.4f / %.4f" % (frames_percent(s), 100 * s["trigger_ratio"], r0, r1))
            else:
                cells.append("%.2f %% (%d), %.2f %%, %.4f / %.4f" % (frames_percent(s), ka, 100 * s["trigger_ratio"],
                                                                    r0, r1))
        md.append("| %s | %s |" % (sc, " | ".join(cells)))
    md.append("")
    md.append("Command: `svsim run --scenario S --profile flyable --actuator servo --codec --set sensor.preset=mems --set "
              "trigger.min_interval_s=0.01 [--set trigger.hold=predicted [--set node.keepalive_ms=100]]`.\n")


OVERLAY = ["--config", "profiles/overlays/real-sensors.toml"]
OVERLAY_SEEDS = 100


def overlay(svsim, out_dir, md, jobs, prog):
    """Table R: the real-sensors overlay over the bus, OVERLAY_SEEDS sensor seeds per scenario; returns the ok
    rows per scenario (for the figure)."""
    md.append("## Table R: the real-sensors configuration over the bus, %d sensor seeds per scenario\n" % OVERLAY_SEEDS)
    md.append("The flyable profile with `profiles/overlays/real-sensors.toml` (10 ms minimum inter-event time, the "
              "predicted hold over 60 ms as ACT_CRV, 100 ms keepalive, a_et 0.05) under mems, `--codec` (the frames "
              "that go on the bus, identical to lockstep over vcan), seeds 1 to %d. Frames: actuator frames, "
              "keepalives included, in %% of the periodic baseline; RMS: the larger of roll and pitch after 1 s, deg; "
              "travel: the largest applied deflection over travel; slew: the largest share of steps at the slew "
              "limit:\n" % OVERLAY_SEEDS)
    md.append("| scenario | runs ok | frames median / max | keepalives max | RMS median / max, deg | travel max | "
              "slew max | diverged |")
    md.append("|---|---|---|---|---|---|---|---|")
    per = {}
    for sc in SCENARIOS:
        rows, ok, rms = seeded_sweep(svsim, os.path.join(out_dir, "overlay_%s.csv" % sc),
                                     ["--scenario", sc, *BASE, "--codec", *OVERLAY, "--set", "sensor.preset=mems"],
                                     jobs, OVERLAY_SEEDS)
        prog.step()
        per[sc] = ok
        if not ok:
            md.append("| %s | 0 | - | - | - | - | - | %d |" % (sc, len(rows)))
            continue
        fr = sorted(float(r["actuator_frames_percent"]) for r in ok)
        md.append("| %s | %d | %.2f / %.2f %% | %d | %.4f / %.4f | %.2f | %.1f %% | %d |" % (
            sc, len(ok), median(fr), fr[-1], max(int(r["keepalive_frames"]) for r in ok), median(rms), rms[-1],
            max(float(r["peak_over_travel_max"]) for r in ok), 100 * max(float(r["time_slew_limited_max"]) for r in ok),
            len(rows) - len(ok)))
    md.append("")
    md.append("Command: `svsim sweep --scenario S --profile flyable --actuator servo --codec --config "
              "profiles/overlays/real-sensors.toml --set sensor.preset=mems --grid sensor.seed=1:%d:%d --out "
              "overlay_S.csv`.\n" % (OVERLAY_SEEDS, OVERLAY_SEEDS))
    return per


def bandwidth(svsim, out_dir, md, prog):
    md.append("## Table B: loop bandwidth, lag compensation and keepalive\n")
    md.append("mems, recommended settings, `--codec`, all seven scenarios; the largest frames and the largest "
              "roll/pitch RMS over them, and how many diverged:\n")
    md.append("| P = chi2 (roll, pitch, yaw) | lag target, s | keepalive, ms | largest frames | largest RMS, deg | "
              "diverged |")
    md.append("|---|---|---|---|---|---|")
    for gains in ["30,40,40", "20,20,20", "15,15,15"]:
        for lag in ["0.01", "0.02"]:
            for ka in ["50", "100"]:
                worst_f, worst_r, div = 0.0, 0.0, 0
                for sc in SCENARIOS:
                    s, cmd, err = run(svsim, out_dir, "bw_%s_%s_%s_%s" % (gains, lag, ka, sc),
                                      ["--scenario", sc, *BASE, "--codec", "--set", "sensor.preset=mems", *RECOMMENDED,
                                       "--set", "controller.p=" + gains, "--set", "controller.chi2=" + gains, "--set",
                                       "controller.lag_target_s=" + lag, "--set", "node.keepalive_ms=" + ka])
                    prog.step()
                    if s is None:
                        div += 1
                        continue
                    worst_f = max(worst_f, frames_percent(s))
                    worst_r = max(worst_r, *rms_deg(s))
                md.append("| %s | %s | %s | %.2f %% | %.4f | %d |" % (gains, lag, ka, worst_f, worst_r, div))
    md.append("")
    md.append("Command: `svsim run --scenario S --profile flyable --actuator servo --codec --set sensor.preset=mems "
              "--set trigger.min_interval_s=0.01 --set controller.p=G --set controller.chi2=G --set "
              "controller.lag_target_s=L --set node.keepalive_ms=K`.\n")


def plots(curves, rows, ratios, img_dir):
    os.makedirs(img_dir, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    colors = {"ideal": "tab:green", "tactical": "tab:blue", "mems": "tab:red"}
    for preset, (pts, front) in curves.items():
        ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=12, alpha=0.35, color=colors[preset])
        ax.plot([p[0] for p in front], [p[1] for p in front], "-o", ms=4, color=colors[preset], label=preset)
    ax.axvline(3.0, ls="--", color="grey")
    ax.axhline(0.02, ls="--", color="grey")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("actuator frames, % of periodic (keepalives included)")
    ax.set_ylabel("max(roll, pitch) RMS after 1 s, deg")
    ax.set_title("pitch-sine-dist, flyable, servo, over the codec: kappa x T_min grid")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(img_dir, "sensing_pareto.png"), dpi=110)
    plt.close(fig)

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    x = range(len(SCENARIOS))
    for k, (tag, color) in enumerate([("uninformed", "tab:grey"), ("declared", "tab:orange"),
                                      ("recommended", "tab:red")]):
        f = [rows[(sc, tag)][0] if (sc, tag) in rows else float("nan") for sc in SCENARIOS]
        r = [max(rows[(sc, tag)][1], rows[(sc, tag)][2]) if (sc, tag) in rows else float("nan") for sc in SCENARIOS]
        a1.bar([i + 0.27 * (k - 1) for i in x], f, width=0.27, color=color, label=tag)
        a2.bar([i + 0.27 * (k - 1) for i in x], r, width=0.27, color=color, label=tag)
    a1.axhline(3.0, ls="--", color="k", lw=0.8)
    a2.axhline(0.02, ls="--", color="k", lw=0.8)
    a1.set_yscale("log")
    a1.set_ylabel("actuator frames, % of periodic")
    a2.set_ylabel("max(roll, pitch) RMS, deg")
    for a in (a1, a2):
        a.set_xticks(list(x))
        a.set_xticklabels(SCENARIOS, rotation=30, ha="right", fontsize=8)
        a.grid(True, axis="y", alpha=0.3)
    a1.legend(fontsize=8)
    fig.suptitle("mems preset, flyable, servo, over the codec")
    fig.tight_layout()
    fig.savefig(os.path.join(img_dir, "sensing_goal.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4))
    for k, (hold, color) in enumerate([("zero", "tab:grey"), ("first", "tab:orange"), ("predicted", "tab:red")]):
        v = [ratios.get((sc, "mems", hold), float("nan")) for sc in SCENARIOS]
        ax.bar([i + 0.27 * (k - 1) for i in x], v, width=0.27, color=color, label=hold + " hold")
    ax.axhline(3.0, ls="--", color="k", lw=0.8)
    ax.set_ylabel("events, % of the steps")
    ax.set_xticks(list(x))
    ax.set_xticklabels(SCENARIOS, rotation=30, ha="right", fontsize=8)
    ax.grid(True, axis="y", alpha=0.3)
    ax.set_ylim(0, 1.25 * max([v for v in ratios.values() if v == v] or [1.0]))
    ax.legend(fontsize=8, loc="upper center", ncol=3)
    ax.set_title("mems, flyable, servo, 10 ms minimum interval: the hold between events (in-process)")
    fig.tight_layout()
    fig.savefig(os.path.join(img_dir, "sensing_hold.png"), dpi=110)
    plt.close(fig)


def overlay_plot(per, img_dir):
    os.makedirs(img_dir, exist_ok=True)
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(11, 4.2))
    names = [sc for sc in SCENARIOS if per.get(sc)]
    fr = [[float(r["actuator_frames_percent"]) for r in per[sc]] for sc in names]
    rm = [[max(float(r["rms_phi_deg"]), float(r["rms_theta_deg"])) for r in per[sc]] for sc in names]
    a0.boxplot(fr, labels=names, whis=(0, 100))
    a0.axhline(3.0, color="tab:red", ls="--", lw=1, label="goal: 3 % of periodic")
    a0.set_ylabel("actuator frames, % of periodic (keepalives included)")
    a0.set_ylim(0, 4)
    a0.legend(loc="lower right")
    a1.boxplot(rm, labels=names, whis=(0, 100))
    a1.axhline(0.02, color="tab:red", ls="--", lw=1, label="goal: 0.02 deg")
    a1.set_ylabel("RMS after 1 s, deg (larger of roll, pitch)")
    a1.legend(loc="upper left")
    for a in (a0, a1):
        a.tick_params(axis="x", rotation=35)
        a.grid(axis="y", alpha=0.3)
    fig.suptitle("flyable + real-sensors overlay, mems, over the bus: %d sensor seeds per scenario (whiskers: min/max)"
                 % OVERLAY_SEEDS, fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(img_dir, "sensing_overlay.png"), dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--svsim", default="build/host-release/sim_host/svsim")
    ap.add_argument("--out-dir", default="build/sensing_study")
    ap.add_argument("--img-dir", default="docs/img/sensing")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args()
    if not os.access(a.svsim, os.X_OK):
        print("sensing_study: no svsim at %s (build it: cmake --build --preset host-release --target svsim svfc)"
              % a.svsim, file=sys.stderr)
        return 2
    os.makedirs(a.out_dir, exist_ok=True)
    md = ["# The event trigger with real sensors: results\n",
          "Generated by `/usr/bin/python3 tools/sensing_study.py`; svsim at %s.\n" % a.svsim]
    total = 4 * len(SCENARIOS) + len(SCENARIOS) + 3 + 5 + 6 * len(SCENARIOS) + 5 * len(SCENARIOS) + len(SCENARIOS) + 3 * len(SCENARIOS) \
        + 12 * len(SCENARIOS) + len(SCENARIOS)
    prog = Progress(total, "sensing study")
    rows = goal_table(a.svsim, a.out_dir, md, prog)
    seeds(a.svsim, a.out_dir, md, a.jobs, prog)
    disturbance_floor(a.out_dir, rows, md)
    curves = pareto(a.svsim, a.out_dir, md, a.jobs, prog)
    paper_under_noise(a.svsim, a.out_dir, md, prog)
    ratios = holds(a.svsim, a.out_dir, md, a.jobs, prog)
    over_the_bus(a.svsim, a.out_dir, md, prog)
    per = overlay(a.svsim, a.out_dir, md, a.jobs, prog)
    bandwidth(a.svsim, a.out_dir, md, prog)
    plots(curves, rows, ratios, a.img_dir)
    overlay_plot(per, a.img_dir)
    with open(os.path.join(a.out_dir, "results.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    print("wrote %s and %s/sensing_*.png" % (os.path.join(a.out_dir, "results.md"), a.img_dir))
    return 0


if __name__ == "__main__":
    sys.exit(main())
