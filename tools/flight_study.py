#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""Regenerate every table and figure of docs/flight.md (flight with real actuators).

Usage:
  /usr/bin/python3 tools/flight_study.py [--svsim PATH] [--out-dir DIR] [--img-dir DIR] [--jobs N]
                                         [--duration S] [--doa-duration S] [--doa-n N] [--reuse]

It runs svsim (in-process, the `servo` actuator model at its defaults unless a row says otherwise) and writes:
  DIR/flight_tables.md            every table of docs/flight.md, each row with the command that produced it;
                                  the same tables replace those between the markers in --doc (docs/flight.md)
  DIR/runs/NAME/                  trace.csv and summary.json of each run (kept for inspection)
  DIR/doa.csv, DIR/doa_lag_*.csv  the svsim sweep campaigns of the domain-of-attraction maps
  IMG/flight_*.png                the figures (default IMG = docs/img/flight)
Progress goes to stderr, one line per run or campaign. --reuse skips runs whose outputs already exist with
the same command (for editing the document without re-running everything).
Only /usr/bin/python3 with Debian's python3-matplotlib and python3-numpy.
"""
import argparse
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
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

DEG = 180.0 / math.pi
AX = ("phi", "theta", "psi")
ACT = ("c", "f1", "f2", "f3", "f4")
ACT_NAMES = ("cavitator", "fin 1", "fin 2", "fin 3", "fin 4")
# The plant's servo at its defaults (svsim keys actuator.cavitator.*, actuator.fin.*), read from svsim keys.
PAPER_SCENARIOS = ("paper-4.1", "paper-4.2-case1", "paper-4.2-case2")
FLY_SCENARIOS = ("pitch-sine", "pitch-sine-dist", "roll-step", "roll-step-dist")

T0 = time.time()


def log(msg):
    print("[%6.1f s] %s" % (time.time() - T0, msg), file=sys.stderr, flush=True)


class Study:
    def __init__(self, args):
        self.svsim = args.svsim
        self.out = args.out_dir
        self.img = args.img_dir
        self.jobs = args.jobs
        self.duration = args.duration
        self.reuse = args.reuse
        self.args = args
        os.makedirs(os.path.join(self.out, "runs"), exist_ok=True)
        os.makedirs(self.img, exist_ok=True)
        self.keys = self.read_keys()
        self.tables = []
        self.ids = []

    # ----------------------------------------------------------------- svsim
    def read_keys(self):
        """Defaults of every configuration key, from `svsim keys` (KEY [fw|sim] default VALUE meaning)."""
        r = subprocess.run([self.svsim, "keys"], capture_output=True, text=True, check=True)
        keys = {}
        for line in r.stdout.splitlines():
            parts = line.split()
            if len(parts) >= 4 and "." in parts[0] and parts[2] == "default":
                keys[parts[0]] = parts[3]
        return keys

    def key(self, name):
        return float(self.keys[name].split(",")[0])

    @staticmethod
    def profile_key(profile, name):
        """A key's value in profiles/PROFILE.toml (section.key), as svsim's TOML reader reads it."""
        import tomllib
        path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "profiles", profile + ".toml")
        with open(path, "rb") as f:
            data = tomllib.load(f)
        section, key = name.split(".", 1)
        v = data.get(section, {}).get(key)
        if v is None:
            raise SystemExit("%s does not set %s" % (path, name))
        return ",".join("%g" % x for x in v) if isinstance(v, list) else str(v)

    def run(self, name, scenario, profile, actuator="servo", sets=(), flags=(), duration=None):
        """One svsim run. Returns a dict: cmd (as shown), status ok|diverged|failed, t_div, summary, trace."""
        d = os.path.join(self.out, "runs", name)
        duration = self.duration if duration is None else duration
        cmd = [self.svsim, "run", "--scenario", scenario, "--profile", profile, "--actuator", actuator,
               "--duration", "%g" % duration]
        for s in sets:
            cmd += ["--set", s]
        cmd += list(flags)
        shown = " ".join(["svsim"] + [shlex.quote(c) for c in cmd[1:]] + ["--out-dir", "D"])
        full = cmd + ["--out-dir", d, "--quiet"]
        stamp = os.path.join(d, "cmd.txt")
        res = {"name": name, "cmd": shown, "scenario": scenario, "profile": profile, "trace": None,
               "summary": None, "status": "failed", "t_div": None, "message": ""}
        if self.reuse and os.path.exists(stamp) and open(stamp).read() == " ".join(full):
            with open(os.path.join(d, "result.json")) as f:
                saved = json.load(f)
            res.update(saved)
            log("reused %-34s %s" % (name, self.describe(res)))
            return res
        os.makedirs(d, exist_ok=True)
        t = time.time()
        r = subprocess.run(full, capture_output=True, text=True)
        if r.returncode == 0:
            res["status"] = "ok"
            with open(os.path.join(d, "summary.json")) as f:
                res["summary"] = json.load(f)
        elif r.returncode == 3 and "diverged at t =" in r.stderr:
            res["status"] = "diverged"
            res["t_div"] = float(r.stderr.split("diverged at t =")[1].split()[0])
            res["message"] = r.stderr.strip().splitlines()[0]
        else:
            res["message"] = (r.stderr.strip().splitlines() or ["exit %d" % r.returncode])[0]
        if os.path.exists(os.path.join(d, "trace.csv")):
            res["trace"] = os.path.join(d, "trace.csv")
            res["metrics"] = self.trace_metrics(res["trace"])
        with open(os.path.join(d, "result.json"), "w") as f:
            json.dump({k: v for k, v in res.items() if k != "cmd"}, f)
        with open(stamp, "w") as f:
            f.write(" ".join(full))
        log("ran    %-34s %s (%.1f s wall)" % (name, self.describe(res), time.time() - t))
        return res

    @staticmethod
    def describe(res):
        if res["status"] == "ok":
            rms = res["summary"]["rms_error_after_1s"]
            return "ok, RMS after 1 s %.4f / %.4f / %.3f deg" % tuple(x * DEG for x in rms)
        if res["status"] == "diverged":
            return "diverged at %.3f s" % res["t_div"]
        return "FAILED: " + res["message"]

    def sweep(self, name, scenario, profile, grid, sets=(), duration=None):
        """An svsim sweep campaign; returns the CSV rows as dicts."""
        out = os.path.join(self.out, name + ".csv")
        duration = self.args.doa_duration if duration is None else duration
        cmd = [self.svsim, "sweep", "--scenario", scenario, "--profile", profile, "--actuator", "servo",
               "--duration", "%g" % duration, "--jobs", str(self.jobs)]
        for s in sets:
            cmd += ["--set", s]
        for g in grid:
            cmd += ["--grid", g]
        shown = " ".join(["svsim"] + [shlex.quote(c) for c in cmd[1:]] + ["--out", "F.csv"])
        stamp = out + ".cmd"
        if not (self.reuse and os.path.exists(stamp) and open(stamp).read() == " ".join(cmd) and
                os.path.exists(out)):
            if os.path.exists(out):
                os.remove(out)
            log("sweep  %s: %s" % (name, shown))
            t = time.time()
            # svsim sweep's own progress lines (a bar on a terminal) go straight to our stderr.
            r = subprocess.run(cmd + ["--out", out], stdout=sys.stderr, stderr=sys.stderr)
            if r.returncode != 0:
                raise SystemExit("svsim sweep failed (exit %d): %s" % (r.returncode, shown))
            with open(stamp, "w") as f:
                f.write(" ".join(cmd))
            log("sweep  %s done in %.0f s" % (name, time.time() - t))
        else:
            log("reused sweep %s" % name)
        return read_csv(out), shown

    # --------------------------------------------------------------- traces
    def trace_metrics(self, path):
        """What the summary cannot give for a diverged run, and the command's own limits, from the trace."""
        tr = load_trace(path)
        travel = self.travel()
        slew = self.slew()
        t = tr["t"]
        dt = t[1] - t[0] if len(t) > 1 else 1e-3
        cmd = np.stack([tr["delta_" + a] for a in ACT], axis=1)
        dem = np.stack([tr["dem_" + a] for a in ACT], axis=1)
        app = np.stack([tr["app_" + a] for a in ACT], axis=1)
        m = {"t_end": float(t[-1]) if len(t) else 0.0}
        m["peak_cmd_over_travel"] = float(np.max(np.abs(cmd) / travel)) if len(t) else 0.0
        m["peak_dem_over_travel"] = float(np.max(np.abs(dem) / travel)) if len(t) else 0.0
        m["peak_app_over_travel"] = float(np.max(np.abs(app) / travel)) if len(t) else 0.0
        m["peak_cmd_deg"] = float(np.max(np.abs(cmd)) * DEG) if len(t) else 0.0
        at = np.abs(app) >= travel * (1 - 1e-9)
        m["time_at_travel"] = float(np.max(np.mean(at, axis=0))) if len(t) else 0.0
        # The command's own rate: |change| over the time since the previous change, against the slew limit.
        worst = 0.0
        if len(t) > 1:
            for i in range(5):
                ch = np.nonzero(np.diff(cmd[:, i]) != 0)[0] + 1
                if len(ch) > 1:
                    gaps = np.diff(np.concatenate(([0], ch))) * dt
                    rate = np.abs(np.diff(np.concatenate(([cmd[0, i]], cmd[ch, i])))) / gaps
                    worst = max(worst, float(np.max(rate[1:]) / slew[i]))
        m["cmd_rate_over_slew"] = worst
        return m

    def travel(self):
        c = self.key("actuator.cavitator.travel_rad")
        f = self.key("actuator.fin.travel_rad")
        return np.array([c, f, f, f, f])

    def slew(self):
        c = self.key("actuator.cavitator.slew_rad_s")
        f = self.key("actuator.fin.slew_rad_s")
        return np.array([c, f, f, f, f])

    def save(self, fig, name):
        path = os.path.join(self.img, name)
        fig.savefig(path, dpi=100)
        plt.close(fig)
        log("wrote %s" % path)

    def table(self, title, header, rows, note=""):
        self.ids.append(title.split(":")[0].split()[-1])
        lines = ["**" + title.split(":")[0] + ":**" + title.split(":", 1)[1], ""]
        if note:
            lines += [note, ""]
        lines.append("| " + " | ".join(header) + " |")
        lines.append("|" + "---|" * len(header))
        for r in rows:
            lines.append("| " + " | ".join(r) + " |")
        self.tables.append("\n".join(lines) + "\n")

    # ---------------------------------------------------------- (a) matrix
    def comparison(self):
        rows = []
        cases = []
        for sc in PAPER_SCENARIOS + FLY_SCENARIOS:
            for prof in ("paper", "flyable"):
                for trig in ((True, False) if prof == "flyable" else (True,)):
                    cases.append((sc, prof, trig))
        results = {}
        for sc, prof, trig in cases:
            name = "cmp_%s_%s_%s" % (sc, prof, "trig" if trig else "notrig")
            flags = () if trig else ("--no-trigger",)
            results[(sc, prof, trig)] = r = self.run(name, sc, prof, flags=flags)
            rows.append(self.matrix_row(sc, prof, trig, r))
        self.table(
            "Table A: paper profile vs flyable profile, servo actuators, %g s" % self.duration,
            ["scenario", "profile", "trigger", "result", "RMS error after 1 s, roll / pitch / yaw (deg)",
             "yaw RMS vs governed ref (deg)", "peak command / travel", "peak deflection / travel",
             "time at travel", "servo slew-limited", "command rate / slew", "trigger ratio", "command"],
            rows,
            "peak command / travel: the largest |command| the firmware sent, over the actuator's travel (worst "
            "actuator). peak deflection: the same for the servo's real deflection. time at travel: the largest "
            "fraction of steps any servo sat at its travel. servo slew-limited: the largest fraction of periods in which a servo was slew-limited (svsim's summary; '-' for a diverged run). command rate / slew: the largest |change of a "
            "command| over the time since that command last changed, over the slew limit.")
        rows = []
        for sc in PAPER_SCENARIOS + FLY_SCENARIOS:
            for prof in ("paper", "flyable"):
                r = self.run("cmp_%s_%s_ideal" % (sc, prof), sc, prof, actuator="ideal")
                results[(sc, prof, "ideal")] = r
                rows.append(self.matrix_row(sc, prof, True, r))
        self.table(
            "Table A2: the same with ideal actuators (actuator.model=ideal), trigger on, %g s" % self.duration,
            ["scenario", "profile", "trigger", "result", "RMS error after 1 s, roll / pitch / yaw (deg)",
             "yaw RMS vs governed ref (deg)", "peak command / servo travel", "peak deflection / servo travel",
             "time at travel", "servo slew-limited", "command rate / servo slew", "trigger ratio", "command"],
            rows, "Ratios are against the servo's travel and slew (what a real vehicle has), although the "
            "simulated actuators here have none; time at travel is the time at or beyond the servo's travel.")
        # every command of every flyable run inside travel and slew
        bad, n = [], 0
        for key, r in results.items():
            if key[1] != "flyable" or "metrics" not in r:
                continue
            n += 1
            m = r["metrics"]
            if m["peak_cmd_over_travel"] > 1 + 1e-9 or m["cmd_rate_over_slew"] > 1 + 1e-6:
                bad.append(r["name"])
        self.ids.append("limits")
        self.tables.append("Limits check over the trace of every flyable run of Tables A and A2 (%d runs): every "
                           "command within travel and within the slew limit: %s\n"
                           % (n, "yes" if not bad else "NO: " + ", ".join(bad)))
        return results

    def matrix_row(self, sc, prof, trig, r):
        m = r.get("metrics", {})
        res = "diverged at %.2f s" % r["t_div"] if r["status"] == "diverged" else (
            "flies" if r["status"] == "ok" else "failed: " + r["message"])
        if r["status"] == "ok":
            s = r["summary"]
            rms = "%.4f / %.4f / %.3f" % tuple(x * DEG for x in s["rms_error_after_1s"])
            fly = s.get("rms_error_flyable_after_1s")
            flyt = "%.3f" % (fly[2] * DEG) if fly and fly[2] is not None else "-"
            tr = "%.1f %%" % (100 * s["trigger_ratio"])
            sl = "%.1f %%" % (100 * max(s["actuators"]["time_slew_limited"]))
        else:
            rms, flyt = "-", "-"
            tr = sl = "-"
        return [sc, prof, "on" if trig else "off", res, rms, flyt,
                "%.2f" % m.get("peak_cmd_over_travel", float("nan")),
                "%.2f" % m.get("peak_app_over_travel", float("nan")),
                "%.1f %%" % (100 * m.get("time_at_travel", 0.0)), sl,
                "%.2f" % m.get("cmd_rate_over_slew", float("nan")), tr, "`%s`" % r["cmd"]]

    # ------------------------------------------------------ physics
    def physics(self):
        """Table B: the numbers the design rests on, from the model's parameters (docs/model.md 2, 3.1, 4.2)."""
        k = self.key
        rho, v, rn, cx0, sig = (k("vehicle.water_density_kg_m3"), k("vehicle.speed_m_s"),
                                k("vehicle.cavitator_radius_m"), k("vehicle.cavitator_drag_coeff"),
                                k("vehicle.cavitation_number"))
        s_fin, n_fin, rs = k("vehicle.fin_area_m2"), k("vehicle.fin_effectiveness"), k("vehicle.roll_arm_m")
        m, g, lc, length = k("vehicle.mass_kg"), k("vehicle.gravity_m_s2"), k("vehicle.cavitator_arm_m"), \
            k("vehicle.length_m")
        jx, jy, jz = k("vehicle.jx_kg_m2"), k("vehicle.jy_kg_m2"), k("vehicle.jz_kg_m2")
        imm = [k("vehicle.immersion_ratio_%d" % i) for i in range(1, 5)]
        lf = length - lc
        c1 = 0.5 * rho * v * v * math.pi * rn * rn * cx0 * (1 + sig)
        c2 = 0.5 * rho * v * v * s_fin * cx0 * n_fin
        f = [c2 * i for i in imm]
        e = np.array([[0, f[0] * rs / jx, f[1] * rs / jx, f[2] * rs / jx, f[3] * rs / jx],
                      [c1 * lc / jy, 0, f[1] * lf / jy, 0, -f[3] * lf / jy],
                      [0, -f[0] * lf / jz, 0, f[2] * lf / jz, 0],
                      [-c1 / m, 0, f[1] / m, 0, -f[3] / m]])
        ep = e.T @ np.linalg.inv(e @ e.T)
        trim = ep @ np.array([0, 0, 0, -g])
        travel = self.travel()
        lim = np.array([math.sin(travel[0])] + list(travel[1:]))
        heave_max = float(np.min(lim / np.maximum(np.abs(ep[:, 3]), 1e-12)))
        athr = cavity_onset(self)
        rows = [
            ["C1 (cavitator force per unit sin(delta_c))", "%.2f N" % c1],
            ["C2 I (fin force per rad)", "%.2f N/rad" % f[1]],
            ["weight m g", "%.2f N" % (m * g)],
            ["effectiveness matrix E (rows roll, pitch, yaw in rad/s^2, heave in m/s^2; columns cavitator, fins 1-4)",
             "<br>".join("[" + ", ".join("%.2f" % x for x in row) + "]" for row in e)],
            ["moment-free trim E^+ (0, 0, 0, -g): cavitator (sin), fins 1-4 (rad)",
             "[" + ", ".join("%.4f" % x for x in trim) + "]"],
            ["largest moment-free heave acceleration inside travel (along the heave column of E^+)",
             "%.1f m/s^2 (%.1f g)" % (heave_max, heave_max / g)],
            ["pitch authority at full travel: cavitator / fins 2+4", "%.0f / %.0f rad/s^2"
             % (c1 * math.sin(travel[0]) * lc / jy, (f[1] + f[3]) * travel[2] * lf / jy)],
            ["yaw authority at full travel (fins 1+3) and its side force", "%.0f rad/s^2, %.0f N (%.1f m/s^2)"
             % ((f[0] + f[2]) * travel[1] * lf / jz, (f[0] + f[2]) * travel[1], (f[0] + f[2]) * travel[1] / m)],
            ["roll authority at full travel (4 fins)", "%.0f rad/s^2" % (sum(f) * travel[1] * rs / jx)],
            ["planing onset alpha_thr; the same as w - Lc q", "%.5f rad (%.2f deg); %.2f m/s" % (athr, athr * DEG,
                                                                                               athr * v)],
        ]
        for a in (0.025, 0.03, 0.05):
            fp = planing_force(self, a)
            rows.append(["planing force at alpha_nt = %g rad (%.2f x onset), and its pitch acceleration Lf F / Jy"
                         % (a, a / athr), "%.0f N, %.0f rad/s^2" % (fp, lf * fp / jy)])
        self.table("Table B: the numbers the design rests on, computed from the model's defaults (svsim keys)",
                   ["quantity", "value"], rows)

    def paper_servo_plot(self, results):
        r = results[("paper-4.1", "paper", True)]
        if not r.get("trace"):
            return
        tr = load_trace(r["trace"])
        w = tr["t"] <= 0.4
        t = tr["t"][w]
        travel = self.travel()
        fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
        axes[0].plot(t, tr["theta_d"][w] * DEG, "k--", lw=1.5, label="theta_d")
        axes[0].plot(t, tr["theta"][w] * DEG, lw=1.4, label="theta")
        axes[0].plot(t, tr["phi"][w] * DEG, lw=1.0, label="phi")
        axes[0].set_ylabel("attitude (deg)")
        axes[0].set_ylim(-90, 90)
        axes[1].plot(t, tr["q"][w], lw=1.2, label="q (pitch rate)")
        axes[1].set_ylabel("rad/s")
        axes[1].set_ylim(-60, 60)
        axes[2].plot(t, tr["delta_c"][w], lw=0.9, color="C1", label="cavitator command (clipped in the plot)")
        axes[2].plot(t, tr["app_c"][w], lw=1.6, color="C0", label="cavitator deflection (servo)")
        axes[2].axhline(travel[0], color="r", ls=":", lw=1.2, label="travel")
        axes[2].axhline(-travel[0], color="r", ls=":", lw=1.2)
        axes[2].set_ylim(-2.5, 2.5)
        axes[2].set_ylabel("rad")
        axes[2].set_xlabel("t (s)")
        for ax in axes:
            ax.grid(alpha=0.3)
            ax.legend(loc="upper left", fontsize=8)
        fig.suptitle("the paper profile with the servo model (paper-4.1): first 0.4 s; the run diverges at %.2f s\n"
                     "the cavitator is commanded up to %.0f rad against %.3f rad of travel; %s"
                     % (r["t_div"] or float("nan"), np.max(np.abs(tr["delta_c"])), travel[0], r["cmd"]), fontsize=9)
        fig.tight_layout()
        self.save(fig, "flight_paper_servo.png")

    # ----------------------------------------------------- (b) histories
    def histories(self, results):
        r = results[("pitch-sine-dist", "flyable", True)]
        tr = load_trace(r["trace"])
        t = tr["t"]
        w = t <= 10.0
        fig, axes = plt.subplots(4, 1, figsize=(10, 10), sharex=True)
        for ax, a in zip(axes[:3], AX):
            ax.plot(t[w], tr[a + "_d"][w] * DEG, "k--", lw=2.0, label="reference")
            ax.plot(t[w], tr[a][w] * DEG, lw=1.2, color="C0", label="attitude")
            ax.set_ylabel(a + " (deg)")
            ax.grid(alpha=0.3)
        axes[0].legend(loc="upper right")
        for a, c in zip(AX[:2], ("C0", "C1")):
            err = wrap(tr[a] - tr[a + "_d"]) * DEG
            axes[3].plot(t[w], err[w], lw=1.0, color=c, label=a + " error")
        axes[3].set_ylim(-0.02, 0.02)
        axes[3].set_ylabel("error (deg)")
        axes[3].grid(alpha=0.3)
        axes[3].legend(loc="upper right")
        axes[3].set_xlabel("t (s)")
        axes[2].set_title("yaw: the reference holds 0, the Mf yaw disturbance turns the path "
                          "(tail-only authority, see the yaw section)", fontsize=9)
        fig.suptitle("flyable profile, servo actuators, pitch-sine-dist (first 10 s of %g s)\n%s"
                     % (self.duration, r["cmd"]), fontsize=9)
        fig.tight_layout()
        self.save(fig, "flight_history_attitude.png")

        travel = self.travel()
        fig, axes = plt.subplots(5, 1, figsize=(10, 11), sharex=True)
        for i, ax in enumerate(axes):
            ax.plot(t[w], tr["dem_" + ACT[i]][w] * DEG, lw=0.8, color="0.6", label="allocated demand")
            ax.step(t[w], tr["delta_" + ACT[i]][w] * DEG, where="post", lw=1.0, color="C1", label="command sent")
            ax.plot(t[w], tr["app_" + ACT[i]][w] * DEG, lw=1.2, color="C0", label="servo deflection")
            for sgn in (1, -1):
                ax.axhline(sgn * travel[i] * DEG, color="r", lw=1.0, ls=":")
            ax.set_ylabel(ACT_NAMES[i] + " (deg)")
            ax.set_ylim(-travel[i] * DEG * 1.15, travel[i] * DEG * 1.15)
            ax.grid(alpha=0.3)
        axes[0].legend(loc="lower right", fontsize=8, ncol=3)
        axes[0].text(0.01, 0.9, "dotted red: travel", transform=axes[0].transAxes, fontsize=8, color="r",
                     va="top")
        axes[-1].set_xlabel("t (s)")
        fig.suptitle("flyable profile, servo actuators, pitch-sine-dist: actuator deflections against travel",
                     fontsize=10)
        fig.tight_layout()
        self.save(fig, "flight_history_actuators.png")

        # a zoom on the event-triggered command
        z = (t >= 2.0) & (t <= 2.3)
        fig, axes = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True)
        for ax, i in zip(axes, (0, 2)):
            ax.plot(t[z], tr["dem_" + ACT[i]][z] * DEG, lw=0.8, color="0.6", label="allocated demand")
            ax.step(t[z], tr["delta_" + ACT[i]][z] * DEG, where="post", lw=1.2, color="C1", label="command sent")
            ax.plot(t[z], tr["app_" + ACT[i]][z] * DEG, lw=1.2, color="C0", label="servo deflection")
            ev = z & (tr["event"] > 0)
            ax.plot(t[ev], tr["delta_" + ACT[i]][ev] * DEG, "k|", ms=8, label="event")
            ax.set_ylabel(ACT_NAMES[i] + " (deg)")
            ax.grid(alpha=0.3)
        axes[0].legend(loc="best", fontsize=8, ncol=4)
        axes[-1].set_xlabel("t (s)")
        fig.suptitle("zoom 2.0-2.3 s: the command is held between events; the lead makes it run ahead of "
                     "the servo", fontsize=10)
        fig.tight_layout()
        self.save(fig, "flight_history_zoom.png")

    # --------------------------------------------------------------- (c) DOA
    def doa(self):
        n = self.args.doa_n
        rows, shown = self.sweep("doa", "pitch-sine-dist", "flyable",
                                 ["init.dphi_rad=-0.6:0.6:%d" % n, "init.dtheta_rad=-0.6:0.6:%d" % n])
        self.doa_plot(rows, "init_dphi_rad", "init_dtheta_rad", "initial roll offset (rad)",
                      "initial pitch offset (rad)", shown, "flight_doa_roll_pitch.png",
                      "pitch-sine-dist, flyable, servo (lag 20 ms): initial roll x pitch offset")
        ext, ext_shown = self.sweep("doa_ext", "pitch-sine-dist", "flyable",
                                    ["init.dphi_rad=-1.5:1.5:13", "init.dtheta_rad=-1.2:1.2:13", "init.dpsi_rad=0.6"])
        self.doa_plot(ext, "init_dphi_rad", "init_dtheta_rad", "initial roll offset (rad)",
                      "initial pitch offset (rad)", ext_shown, "flight_doa_extended.png",
                      "beyond the target: roll +-1.5 rad x pitch +-1.2 rad, with a 0.6 rad yaw offset")
        conv = sum(1 for r in rows if r["converged"] == "1")
        div = [r for r in rows if r["status"] != "ok"]
        worst = max((max(float(r["final_max_phi_deg"]), float(r["final_max_theta_deg"]))
                     for r in rows if r["status"] == "ok"), default=float("nan"))
        tab = [["%d x %d roll x pitch offsets, +-0.6 rad" % (n, n), "20 ms", "%d / %d" % (conv, len(rows)),
                "%d" % len(div), "%.4f" % worst, "`%s`" % shown]]
        ec = sum(1 for r in ext if r["converged"] == "1")
        ed = [r for r in ext if r["status"] != "ok"]
        ew = max((max(float(r["final_max_phi_deg"]), float(r["final_max_theta_deg"]))
                  for r in ext if r["status"] == "ok"), default=float("nan"))
        tab.append(["13 x 13 roll +-1.5 x pitch +-1.2 rad, yaw offset 0.6 rad", "20 ms", "%d / %d" % (ec, len(ext)),
                    "%d (%s)" % (len(ed), ", ".join("(%.2f, %.2f) at %.2f s" % (float(r["init_dphi_rad"]), float(r["init_dtheta_rad"]),
                                                                           float(r["t_diverged_s"])) for r in ed)),
                    "%.4f" % ew, "`%s`" % ext_shown])
        # lag x pitch offset (the plant's servo lag; the firmware's servo model stays at 20 ms)
        lag_rows = []
        lags = [float(x) for x in self.args.doa_lags.split(",")]
        for lag in lags:
            rr, sh = self.sweep("doa_lag_%03d" % round(lag * 1000), "pitch-sine-dist", "flyable",
                                ["init.dtheta_rad=-0.6:0.6:%d" % self.args.doa_lag_n],
                                sets=("actuator.cavitator.lag_s=%g" % lag, "actuator.fin.lag_s=%g" % lag))
            for r in rr:
                r["lag_ms"] = "%g" % (lag * 1000)
            lag_rows += rr
            c = sum(1 for r in rr if r["converged"] == "1")
            d = sum(1 for r in rr if r["status"] != "ok")
            w = max((max(float(r["final_max_phi_deg"]), float(r["final_max_theta_deg"]))
                     for r in rr if r["status"] == "ok"), default=float("nan"))
            tab.append(["%d pitch offsets, +-0.6 rad" % self.args.doa_lag_n, "%g ms" % (lag * 1000),
                        "%d / %d" % (c, len(rr)), "%d" % d, "%.4f" % w if not math.isnan(w) else "-",
                        "`%s`" % sh])
        self.doa_plot(lag_rows, "lag_ms", "init_dtheta_rad", "plant servo lag (ms; firmware model: 20 ms)",
                      "initial pitch offset (rad)", "svsim sweep ... --set actuator.*.lag_s=LAG "
                      "--grid init.dtheta_rad=-0.6:0.6:%d (one campaign per lag)" % self.args.doa_lag_n,
                      "flight_doa_lag_pitch.png", "pitch-sine-dist, flyable: servo lag x initial pitch offset")
        self.table("Table C: domain of attraction (pitch-sine-dist, flyable, servo, %g s runs)"
                   % self.args.doa_duration,
                   ["grid", "plant servo lag", "converged", "diverged", "worst final roll/pitch error (deg)",
                    "command"], tab,
                   "Converged: no divergence, and roll and pitch within 0.1 deg over the last 10 s (svsim sweep's "
                   "`converged` column). Yaw is not part of it: it cannot converge (yaw section).")
        return rows

    def offsets(self):
        """Every scenario from every combination of -0.3, 0, +0.3 rad offsets on roll, pitch and yaw."""
        tab = []
        for lag in (0.02, 0.04):
            for sc in PAPER_SCENARIOS + FLY_SCENARIOS:
                rows, shown = self.sweep("offsets_%s_%02d" % (sc, round(lag * 1000)), sc, "flyable",
                                         ["init.dphi_rad=-0.3,0,0.3", "init.dtheta_rad=-0.3,0,0.3",
                                          "init.dpsi_rad=-0.3,0,0.3"],
                                         sets=("actuator.cavitator.lag_s=%g" % lag, "actuator.fin.lag_s=%g" % lag),
                                         duration=self.duration)
                ok = [r for r in rows if r["status"] == "ok"]
                conv = sum(1 for r in rows if r["converged"] == "1")
                f = lambda k: max((float(r[k]) for r in ok), default=float("nan"))
                tab.append([sc, "%g ms" % (lag * 1000), "%d" % len(rows), "%d" % (len(rows) - len(ok)),
                            "%d" % conv, "%.4f / %.4f" % (f("final_max_phi_deg"), f("final_max_theta_deg")),
                            "%.1f" % f("final_max_psi_deg"), "%.2f" % f("peak_over_travel_max"),
                            "%.1f %%" % (100 * f("trigger_ratio")), "`%s`" % shown])
        self.table("Table C2: every scenario from offsets of -0.3, 0, +0.3 rad on roll, pitch and yaw (27 starts), "
                   "flyable, servo, %g s" % self.duration,
                   ["scenario", "plant servo lag", "runs", "diverged", "converged (roll, pitch within 0.1 deg, last "
                    "10 s)", "worst roll / pitch error, last 10 s (deg)", "worst yaw error, last 10 s (deg)",
                    "worst peak deflection / travel", "worst trigger ratio", "command"], tab,
                   "The yaw error is the initial yaw offset, which the vehicle keeps (it cannot turn its path "
                   "without bank: the yaw section); on roll-step it is the turn the held bank makes.")

    def doa_plot(self, rows, xk, yk, xl, yl, shown, name, title):
        fig, ax = plt.subplots(figsize=(8.5, 7))
        xs = np.array([float(r[xk]) for r in rows])
        ys = np.array([float(r[yk]) for r in rows])
        ok = np.array([r["status"] == "ok" for r in rows])
        conv = np.array([r["converged"] == "1" for r in rows])
        err = np.array([max(float(r["final_max_phi_deg"]), float(r["final_max_theta_deg"])) if r["status"] == "ok"
                        else np.nan for r in rows])
        ux, uy = np.unique(xs), np.unique(ys)
        dx = (ux[1] - ux[0]) if len(ux) > 1 else 1.0
        dy = (uy[1] - uy[0]) if len(uy) > 1 else 1.0
        sq = 230 * min(1.0, 15.0 / max(len(ux), len(uy)))
        if ok.any():
            e = np.clip(err[ok], 1e-4, None)
            sc = ax.scatter(xs[ok], ys[ok], c=e, cmap="viridis", marker="s", s=sq * 1.6,
                            norm=LogNorm(vmin=min(1e-3, e.min()), vmax=max(0.1, e.max())))
            cb = fig.colorbar(sc, ax=ax)
            cb.set_label("max |roll|, |pitch| error over the last 10 s (deg)")
        nc = ok & ~conv
        if nc.any():
            ax.scatter(xs[nc], ys[nc], facecolors="none", edgecolors="orange", marker="s", s=sq * 1.6, lw=2,
                       label="runs, but not within 0.1 deg")
        if (~ok).any():
            ax.scatter(xs[~ok], ys[~ok], c="red", marker="x", s=sq * 0.6, lw=2.5, label="diverged")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_xlim(ux[0] - dx * 0.7, ux[-1] + dx * 0.7)
        ax.set_ylim(uy[0] - dy * 0.7, uy[-1] + dy * 0.7)
        ax.set_title("%s\n%d/%d converged, %d diverged" % (title, conv.sum(), len(rows), (~ok).sum()),
                     fontsize=10)
        if nc.any() or (~ok).any():
            ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.1), fontsize=8, ncol=2)
        fig.text(0.01, 0.005, shown, fontsize=6.5, wrap=True)
        fig.tight_layout(rect=(0, 0.04, 1, 1))
        self.save(fig, name)

    # -------------------------------------------------------------- (d) yaw
    def yaw(self):
        m = self.key("vehicle.mass_kg")
        jz = self.key("vehicle.jz_kg_m2")
        length = self.key("vehicle.length_m")
        lc = self.key("vehicle.cavitator_arm_m")
        v = self.key("vehicle.speed_m_s")
        g = self.key("vehicle.gravity_m_s2")
        lf = length - lc
        athr = cavity_onset(self)
        frac = 0.55
        phys = [
            ["path heading change per unit yaw-rate change, dchi/dr = -Jz/(m Lf V)", "%.5f s" % (-jz / (m * lf * v))],
            ["planing onset alpha_thr = (Rc - R)/L: the largest crab of body against path",
             "%.5f rad (%.2f deg)" % (athr, athr * DEG)],
            ["governor limit 0.55 alpha_thr (profile: governor.fraction)",
             "%.5f rad (%.2f deg)" % (frac * athr, frac * athr * DEG)],
            ["paper psi_d = 0.1 sin t: lateral acceleration V psi_d_dot (peak)", "%.2f m/s^2" % (v * 0.1)],
            ["bank angle for it, atan(V psi_d_dot / g)", "%.1f deg" % (math.degrees(math.atan(v * 0.1 / g)))],
            ["heading rate of a held 0.2 rad bank, g tan(phi)/V", "%.4f rad/s (%.2f deg/s)"
             % (g * math.tan(0.2) / v, g * math.tan(0.2) / v * DEG)],
        ]
        self.table("Table D1: the yaw balance (tail-only authority), from the model's parameters",
                   ["quantity", "value"], phys)
        d = self.duration
        # Yaw steps: roll-step's rate-limited step (at 1 s, 1 rad/s peak rate) moved to the yaw axis, from X1 = 0.
        # The step's peak rate is 0.2 rad/s here (the scenario's 1 rad/s is too fast for small yaw steps: Table D3).
        ys = lambda a: ["reference.step_rad=0,0,%g" % a, "reference.step_rate_rad_s=1,1,0.2"]
        cases = [
            ("yaw step 0.01 rad (inside the crab band)", "yaw_step_small", "roll-step", ys(0.01)),
            ("yaw step 0.2 rad", "yaw_step", "roll-step", ys(0.2)),
            ("yaw step 0.2 rad, yaw governor off", "yaw_step_nogov", "roll-step", ys(0.2) + ["governor.yaw=off"]),
            ("yaw step 0.2 rad, bank-to-turn", "yaw_step_btt", "roll-step", ys(0.2) + ["guidance.bank_to_turn=on"]),
            ("paper psi_d = 0.1 sin t (paper-4.1)", "yaw_paper", "paper-4.1", []),
            ("paper psi_d = 0.1 sin t, yaw governor off", "yaw_paper_nogov", "paper-4.1", ["governor.yaw=off"]),
            ("paper psi_d = 0.1 sin t, bank-to-turn", "yaw_paper_btt", "paper-4.1", ["guidance.bank_to_turn=on"]),
            ("paper psi_d = 0.1 sin t, bank-to-turn, guidance.phi_max 0.9 rad", "yaw_paper_btt09", "paper-4.1",
             ["guidance.bank_to_turn=on", "guidance.phi_max=0.9"]),
            ("initial yaw 0.3 rad, psi_d = 0", "yaw_offset", "roll-step", ys(0), ("--initial-attitude", "0,0,0.3")),
            ("initial yaw 0.3 rad, psi_d = 0, bank-to-turn", "yaw_offset_btt", "roll-step",
             ys(0) + ["guidance.bank_to_turn=on"], ("--initial-attitude", "0,0,0.3")),
            ("roll-step (0.2 rad bank held, psi_d = 0)", "yaw_rollstep", "roll-step", []),
            ("roll-step, psi_d = integral of g tan(phi_d)/V (a 0.2 rad coordinated turn)", "yaw_turn", "roll-step",
             ["reference.table=%s" % self.turn_table()]),
        ]
        rows, runs = [], {}
        for c in cases:
            label, name, sc, sets = c[:4]
            flags = c[4] if len(c) > 4 else ()
            r = self.run(name, sc, "flyable", sets=sets, flags=flags)
            runs[name] = r
            if r["status"] != "ok":
                res = "diverged at %.2f s" % r["t_div"] if r["status"] == "diverged" else "failed"
                rows.append([label, res, "-", "-", "-", "-", "`%s`" % r["cmd"]])
                continue
            tr = load_trace(r["trace"])
            t = tr["t"]
            e = wrap(tr["psi"] - tr["psi_d"]) * DEG
            after = t >= 1.0
            last = t >= t[-1] - 10.0
            rows.append([label, "flies", "%.3f / %.3f" % (rms(e[after]), np.max(np.abs(e[after]))),
                         "%.3f" % np.mean(np.abs(e[last])), "%.1f" % (np.max(np.abs(tr["phi"])) * DEG),
                         "%.4f" % (r["summary"]["rms_error_after_1s"][1] * DEG), "`%s`" % r["cmd"]])
        self.table("Table D2: what yaw reference the flyable profile can follow (servo, %g s)" % d,
                   ["case", "result", "yaw error RMS / max after 1 s (deg)", "mean yaw error, last 10 s (deg)",
                    "max |roll| (deg)", "pitch RMS (deg)", "command"], rows)
        self.yaw_plot(runs)
        rows = []
        bound = float(self.profile_key("flyable", "reference.step_accel_rad_s2").split(",")[2])
        for a in (0.005, 0.01, 0.02, 0.05, 0.1, 0.2):
            cells = []
            for rate, acc_bound in ((0.2, None), (1.0, 0.0), (1.0, None)):
                sets = ["reference.step_rad=0,0,%g" % a, "reference.step_rate_rad_s=1,1,%g" % rate]
                if acc_bound is not None:
                    sets.append("reference.step_accel_rad_s2=0,0,%g" % acc_bound)
                name = "yaw_amp_%g_rate_%g%s" % (a, rate, "" if acc_bound is None else "_acc_%g" % acc_bound)
                r = self.run(name, "roll-step", "flyable", sets=sets)
                acc = 2 * rate ** 2 / a  # the rate-limited cosine ramp's peak acceleration
                if acc_bound is None and bound > 0:
                    acc = min(acc, bound)
                if r["status"] == "ok":
                    tr = load_trace(r["trace"])
                    e = wrap(tr["psi"] - tr["psi_d"]) * DEG
                    last = tr["t"] >= tr["t"][-1] - 10.0
                    cells.append("flies, yaw error last 10 s %.3f deg (ramp accel. %.1f rad/s^2)"
                                 % (np.mean(np.abs(e[last])), acc))
                else:
                    cells.append("**diverged at %.2f s** (ramp accel. %.1f rad/s^2)"
                                 % (r["t_div"] if r["t_div"] else float("nan"), acc))
            rows.append(["%g rad (%.2f deg)" % (a, a * DEG)] + cells)
        self.table("Table D3: yaw steps against the step's rate and acceleration limits (roll-step scenario, step "
                   "on yaw, flyable, servo)",
                   ["yaw step", "reference.step_rate_rad_s = 0.2 (yaw)",
                    "= 1 rad/s (the scenarios' rate), no acceleration bound (reference.step_accel_rad_s2=0,0,0)",
                    "= 1 rad/s with the profile's bound (%g rad/s^2 on yaw)" % bound],
                   rows, "Command: `svsim run --scenario roll-step --profile flyable --actuator servo --duration %g "
                   "--set reference.step_rad=0,0,A --set reference.step_rate_rad_s=1,1,RATE "
                   "[--set reference.step_accel_rad_s2=0,0,0] --out-dir D`. The rate-limited ramp's acceleration at "
                   "its ends is (A/2)(pi/T)^2 = 2 RATE^2 / A (T = pi A / (2 RATE)); with the bound the ramp is "
                   "stretched to T >= pi sqrt(A / (2 bound)). The yaw authority at full fin travel is about "
                   "103 rad/s^2." % self.duration)
        return runs

    def turn_table(self):
        """A CSV reference: the roll-step bank and the heading it turns at, psi_d = integral g tan(phi_d) / V."""
        path = os.path.relpath(os.path.join(self.out, "turn_reference.csv"))
        v = self.key("vehicle.speed_m_s")
        g = self.key("vehicle.gravity_m_s2")
        a, t0, rate = 0.2, 1.0, 1.0
        tt = pi_t = math.pi * a / (2 * rate)
        dt = 0.01
        psi = 0.0
        with open(path, "w") as f:
            f.write("t,phi,theta,psi\n")
            n = int(round(self.duration / dt))
            for k in range(n + 1):
                t = k * dt
                if t <= t0:
                    phi = 0.0
                elif t - t0 < tt:
                    phi = a / 2 * (1 - math.cos(math.pi * (t - t0) / pi_t))
                else:
                    phi = a
                f.write("%.4f,%.9f,0,%.9f\n" % (t, phi, psi))
                psi += g * math.tan(phi) / v * dt
        return path

    def yaw_plot(self, runs):
        fig, axes = plt.subplots(2, 2, figsize=(12, 9))
        panels = [
            (axes[0][0], (("yaw_step_small", "step 0.01 rad, governor", "C0"),), (0, 20),
             "yaw step 0.01 rad (0.57 deg): inside the crab band, followed"),
            (axes[0][1], (("yaw_step", "step 0.2 rad, governor", "C1"),
                          ("yaw_step_btt", "step 0.2 rad, bank-to-turn", "C2")), (0, 20),
             "yaw step 0.2 rad: the governor stops at 0.69 deg; bank-to-turn turns"),
            (axes[1][0], (("yaw_paper", "governor (no bank)", "C0"), ("yaw_paper_btt", "bank-to-turn, phi_max 0.6", "C1"),
                          ("yaw_paper_btt09", "bank-to-turn, phi_max 0.9", "C2")), (0, 20),
             "the paper's psi_d = 0.1 sin t (paper-4.1)"),
        ]
        for ax, items, win, title in panels:
            for j, (n, lab, c) in enumerate(items):
                r = runs.get(n)
                if not r or r["status"] != "ok":
                    continue
                tr = load_trace(r["trace"])
                w = (tr["t"] >= win[0]) & (tr["t"] <= win[1])
                ax.plot(tr["t"][w], tr["psi_d"][w] * DEG, "--", color=c if len(items) < 3 else "k", lw=1.6, alpha=0.8,
                        label="psi_d" if j == 0 else None)
                ax.plot(tr["t"][w], tr["psi"][w] * DEG, "-", color=c, lw=1.3, label="psi: " + lab)
            ax.set_ylabel("yaw (deg)")
            ax.set_xlabel("t (s)")
            ax.set_title(title, fontsize=10)
            ax.grid(alpha=0.3)
            if len(items) == 3:
                ax.set_ylim(-14, 7.5)
                ax.legend(loc="lower center", fontsize=8, ncol=2)
            else:
                ax.legend(loc="best", fontsize=8)
        ax = axes[1][1]
        for n, lab, c in (("yaw_step_btt", "step 0.2 rad, bank-to-turn", "C2"),
                          ("yaw_paper_btt", "paper psi_d, bank-to-turn 0.6", "C1"),
                          ("yaw_paper_btt09", "paper psi_d, bank-to-turn 0.9", "C3")):
            r = runs.get(n)
            if r and r["status"] == "ok":
                tr = load_trace(r["trace"])
                w = tr["t"] <= 20.0
                ax.plot(tr["t"][w], tr["phi"][w] * DEG, lw=1.2, color=c, label="roll: " + lab)
        ax.set_ylabel("roll (deg)")
        ax.set_xlabel("t (s)")
        ax.set_title("the bank that bank-to-turn takes to turn the path", fontsize=10)
        ax.set_ylim(-50, 62)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=2)
        fig.suptitle("yaw with tail-only authority: flyable profile, servo actuators (first 20 s of %g s; dashed: "
                     "psi_d)" % self.duration, fontsize=11)
        fig.tight_layout()
        self.save(fig, "flight_yaw.png")

    def ablation(self):
        variants = [
            ("flyable (full)", []),
            ("lag compensation off (controller.lag_target_s=0)", ["controller.lag_target_s=0"]),
            ("observer fed with the law's tau (observer.input=eta): windup", ["observer.input=eta"]),
            ("slew guard off (controller.slew_guard=off)", ["controller.slew_guard=off"]),
            ("heave law off (heave.enabled=off)", ["heave.enabled=off"]),
            ("heave feed-forward off (heave.feedforward=off)", ["heave.feedforward=off"]),
            ("pitch governor off (governor.pitch=off)", ["governor.pitch=off"]),
            ("yaw governor off (governor.yaw=off)", ["governor.yaw=off"]),
            ("both governors off", ["governor.pitch=off", "governor.yaw=off"]),
            ("exact allocation B^+ H^-1 eta (allocation.mode=exact; needs heave off, trigger on tau)",
             ["allocation.mode=exact", "heave.enabled=off", "trigger.space=tau"]),
            ("servo model off (servo_model.lag_s=0: no lag model, no lead)", ["servo_model.lag_s=0,0,0,0,0"]),
            ("the paper's gains in the flyable structure",
             ["controller.p=120,90,120", "controller.chi2=250,180,180", "controller.chi3=1,0.5,0.5"]),
            ("trigger off", ["trigger.enabled=off"]),
        ]
        conds = [
            ("pitch-sine-dist", "from X1(0)", ()),
            ("pitch-sine-dist", "from X1(0) + (0.3, 0.4, 0.3)", ("--initial-attitude", "0.4,0.4,0.3")),
            ("pitch-sine-dist, plant lag 40 ms", "from X1(0) + (0.3, 0.4, 0.3)",
             ("--initial-attitude", "0.4,0.4,0.3")),
        ]
        rows = []
        for label, sets in variants:
            cells = []
            cmds = []
            for ci, (sc_label, init_label, flags) in enumerate(conds):
                s = list(sets)
                if ci == 2:
                    s += ["actuator.cavitator.lag_s=0.04", "actuator.fin.lag_s=0.04"]
                name = "abl_%02d_%d" % (variants.index((label, sets)), ci)
                r = self.run(name, "pitch-sine-dist", "flyable", sets=s, flags=flags)
                if r["status"] == "ok":
                    sm = r["summary"]
                    rr = sm["rms_error_after_1s"]
                    m = r.get("metrics", {})
                    cell = "%.4f / %.4f (%.1f %%, peak %.2f)" % (rr[0] * DEG, rr[1] * DEG, 100 * sm["trigger_ratio"],
                                                                m.get("peak_app_over_travel", float("nan")))
                elif r["status"] == "diverged":
                    cell = "**diverges at %.2f s**" % r["t_div"]
                else:
                    cell = "invalid: " + r["message"][:80]
                cells.append(cell)
                cmds.append(r["cmd"])
            rows.append([label] + cells + ["`%s`" % cmds[0]])
        self.table(
            "Table E: ablation, pitch-sine-dist, servo, %g s" % self.duration,
            ["variant (flyable minus one ingredient)", "from X1(0)", "from X1(0) + (0.3, 0.4, 0.3)",
             "same, plant servo lag 40 ms", "command (first column; the others add --initial-attitude 0.4,0.4,0.3 "
             "and --set actuator.cavitator.lag_s=0.04 --set actuator.fin.lag_s=0.04)"],
            rows,
            "Cells: RMS error after 1 s, roll / pitch (deg) (trigger ratio, peak servo deflection / travel). "
            "With the offset start the pitch RMS is dominated by the transient of the offset itself.")

    # ---------------------------------------------------------- allocation priority and redistribution
    def allocation(self):
        """Table E3: the allocation's priority and redistribution under heavy saturation (fins cut, plant and
        firmware alike), the flyable profile's choice against the other three combinations."""
        combos = [("pitch,roll,heave,yaw", "on"), ("pitch,roll,heave,yaw", "off"), ("pitch,heave,roll,yaw", "on"),
                  ("pitch,heave,roll,yaw", "off")]
        cases = [("pitch-sine-dist", 0.18), ("pitch-sine-dist", 0.16), ("pitch-sine-dist", 0.12),
                 ("pitch-sine-dist", 0.1), ("roll-step-dist", 0.15), ("roll-step-dist", 0.1)]
        rows = []
        for sc, tv in cases:
            cells, cmd = [], ""
            for prio, red in combos:
                sets = ["actuator.fin.travel_rad=%g" % tv, "limits.travel_rad=0.349,%g,%g,%g,%g" % (tv, tv, tv, tv),
                        "allocation.priority=" + prio, "allocation.redistribute=" + red]
                r = self.run("alloc_%s_%g_%s_%s" % (sc, tv, prio.replace(",", ""), red), sc, "flyable", sets=sets)
                if r["status"] == "ok":
                    sm = r["summary"]
                    cells.append("%.4f / %.4f (at travel %.0f %%)" % (
                        sm["rms_error_after_1s"][0] * DEG, sm["rms_error_after_1s"][1] * DEG,
                        100 * max(sm["actuators"]["time_at_travel"])))
                elif r["status"] == "diverged":
                    cells.append("**diverges at %.2f s**" % r["t_div"])
                else:
                    cells.append("invalid: " + r["message"][:80])
                if not cmd:
                    cmd = r["cmd"]
            rows.append(["%s, fins %g rad" % (sc, tv)] + cells + ["`%s`" % cmd])
        self.table(
            "Table E3: allocation priority and redistribution under saturation, flyable, servo, %g s" % self.duration,
            ["case (fin travel cut in the plant and in limits.travel_rad)"] +
            ["%s, redistribute %s%s" % (p, r, " (the profile)" if (p, r) == combos[0] else "") for p, r in combos] +
            ["command (first column)"], rows,
            "Cells: RMS error after 1 s, roll / pitch (deg) (largest fraction of steps any actuator spent at travel).")

    # ---------------------------------------------------------- windup
    def windup(self):
        """observer.input applied vs eta when the allocator clips: the fins' travel reduced (plant and firmware)."""
        rows, runs = [], {}
        for tv in (0.22, 0.2, 0.18, 0.16):
            cells, cmd = [], ""
            for inp in ("applied", "eta"):
                # Heave served before roll, no redistribution: the allocation that lets roll saturate (Table E3),
                # so that an observer fed with the demand can wind up.
                sets = ["actuator.fin.travel_rad=%g" % tv, "limits.travel_rad=0.349,%g,%g,%g,%g" % (tv, tv, tv, tv),
                        "allocation.priority=pitch,heave,roll,yaw", "allocation.redistribute=off",
                        "observer.input=" + inp]
                r = self.run("windup_%g_%s" % (tv, inp), "pitch-sine-dist", "flyable", sets=sets)
                runs[(tv, inp)] = r
                if r["status"] == "ok":
                    sm = r["summary"]
                    cells.append("%.4f / %.4f (max %.3f / %.3f; at travel %.1f %%)" % (
                        sm["rms_error_after_1s"][0] * DEG, sm["rms_error_after_1s"][1] * DEG,
                        sm["max_error_after_1s"][0] * DEG, sm["max_error_after_1s"][1] * DEG,
                        100 * max(sm["actuators"]["time_at_travel"])))
                else:
                    cells.append("**diverged at %.2f s**" % r["t_div"] if r["status"] == "diverged" else "failed")
                if inp == "eta":
                    cmd = r["cmd"]
            rows.append(["%g rad" % tv] + cells + ["`%s`" % cmd])
        self.table("Table E2: anti-windup, pitch-sine-dist with the fins' travel reduced (servo and limits.travel_rad), "
                   "heave served before roll without redistribution (the allocation under which roll saturates)",
                   ["fin travel", "observer.input = applied (flyable)", "observer.input = eta (the law's tau)",
                    "command (eta column)"], rows,
                   "Cells: RMS error after 1 s roll / pitch (deg) (max after 1 s; largest time at travel). The weight "
                   "alone needs 0.099 rad on fins 2 and 4; the disturbance and the pitch sine the rest.")
        fig, axes = plt.subplots(3, 1, figsize=(10, 8.5), sharex=True)
        for inp, c in (("applied", "C0"), ("eta", "C3")):
            r = runs[(0.18, inp)]
            if not r.get("trace"):
                continue
            tr = load_trace(r["trace"])
            w = tr["t"] <= 4.0
            t = tr["t"][w]
            axes[0].plot(t, wrap(tr["phi"] - tr["phi_d"])[w] * DEG, color=c, lw=1.1, label="observer.input=" + inp)
            axes[1].plot(t, tr["z2_1"][w], color=c, lw=1.0, label="observer z2 (roll), input=" + inp)
            axes[1].plot(t, tr["hmf_1"][w], "k--", lw=0.8, label="true H Mf (roll)" if inp == "eta" else None)
            axes[2].plot(t, tr["app_f2"][w] * DEG, color=c, lw=1.0, label="fin 2, input=" + inp)
        axes[2].axhline(0.18 * DEG, color="r", ls=":", lw=1)
        axes[2].axhline(-0.18 * DEG, color="r", ls=":", lw=1)
        axes[0].set_ylabel("roll error (deg)")
        axes[1].set_ylabel("rad/s^2")
        axes[2].set_ylabel("fin 2 (deg)")
        axes[2].set_xlabel("t (s)")
        for ax in axes:
            ax.grid(alpha=0.3)
            ax.legend(loc="upper right", fontsize=8)
        fig.suptitle("windup: fins' travel 0.18 rad, pitch-sine-dist, flyable with the observer fed the applied "
                     "deflection or the law's demand (first 4 s)", fontsize=10)
        fig.tight_layout()
        self.save(fig, "flight_windup.png")

    # ------------------------------------------------------------- driver
    # ---------------------------------------------------------- (f) actuator feedback
    def feedback(self):
        """Table F: the actuators' position reports (ACT_FB over the in-process bus, --codec) against the
        firmware's open-loop servo model, as the plant's servo lag moves away from the 20 ms the model assumes."""
        lags = (0.02, 0.04, 0.06, 0.08, 0.1, 0.12)
        rates = (None, 20, 5, 1)
        conds = [("from X1(0)", ()), ("from X1(0) + (0.3, 0.4, 0.3)", ("--initial-attitude", "0.4,0.4,0.3"))]
        rows, loads = [], {}
        for lag in lags:
            for ci, (cond, flags) in enumerate(conds):
                cells, cmd = [], ""
                for ms in rates:
                    sets = ["actuator.cavitator.lag_s=%g" % lag, "actuator.fin.lag_s=%g" % lag]
                    if ms is not None:
                        sets += ["actuator.feedback_ms=%g" % ms, "node.actuator_feedback=on"]
                    name = "fb_%g_%d_%s" % (lag, ci, "none" if ms is None else "%gms" % ms)
                    r = self.run(name, "pitch-sine-dist", "flyable", sets=sets, flags=("--codec",) + tuple(flags))
                    if r["status"] == "ok":
                        sm = r["summary"]
                        rr = sm["rms_error_after_1s"]
                        can = sm.get("can", {})
                        if ms is not None:
                            loads[ms] = can.get("feedback_bus_load_percent", float("nan"))
                        cells.append("%.4f / %.4f (%.1f %%, %.1f %%)" % (
                            rr[0] * DEG, rr[1] * DEG, 100 * sm["trigger_ratio"],
                            can.get("actuator_frames_percent_of_periodic", float("nan"))))
                    elif r["status"] == "diverged":
                        cells.append("**diverges at %.2f s**" % r["t_div"])
                    else:
                        cells.append("invalid: " + r["message"][:80])
                    cmd = r["cmd"]
                rows.append(["%g ms" % (lag * 1e3), cond] + cells + ["`%s`" % cmd])
        head = ["plant servo lag", "start", "no reports (servo model open loop)"]
        head += ["reports every %g ms (bus load %.1f %%)" % (ms, loads.get(ms, float("nan"))) for ms in rates[1:]]
        head.append("command (last column)")
        self.table(
            "Table F: actuator feedback, pitch-sine-dist, flyable, servo, over the in-process bus (--codec), %g s"
            % self.duration, head, rows,
            "Cells: RMS error after 1 s, roll / pitch (deg) (trigger ratio, actuator frames in % of the periodic "
            "baseline). The firmware's servo model assumes 20 ms throughout (`servo_model.lag_s`); the reports "
            "(`actuator.feedback_ms`, used with `node.actuator_feedback=on`) replace its estimate when they arrive. "
            "The bus load of the reports is the five ACT_FB frames at that period on 1 Mbit/s.")

    def write_tables(self):
        path = os.path.join(self.out, "flight_tables.md")
        with open(path, "w") as f:
            f.write("<!-- generated by tools/flight_study.py -->\n\n")
            f.write("\n".join(self.tables))
        log("wrote %s" % path)
        doc = self.args.doc
        if not doc or not os.path.exists(doc):
            return
        with open(doc) as f:
            text = f.read()
        done = []
        for tid, body in zip(self.ids, self.tables):
            begin, end = "<!-- BEGIN table %s -->" % tid, "<!-- END table %s -->" % tid
            a, b = text.find(begin), text.find(end)
            if a < 0 or b < a:
                continue
            text = text[:a + len(begin)] + "\n" + body.rstrip("\n") + "\n" + text[b:]
            done.append(tid)
        with open(doc, "w") as f:
            f.write(text)
        log("updated tables %s in %s" % (", ".join(done), doc))


def cavity_onset(st):
    """alpha_thr of docs/model.md section 2.3, from svsim keys' defaults."""
    sig = st.key("vehicle.cavitation_number")
    rn = st.key("vehicle.cavitator_radius_m")
    r = st.key("vehicle.tail_radius_m")
    length = st.key("vehicle.length_m")
    cx0 = st.key("vehicle.cavitator_drag_coeff")
    a = math.sqrt(cx0 * (1 + sig) / sig)
    s = 1.92 / sig - 3
    k1 = (length / rn) / s - 1
    c = 1 - 4.5 * sig / (1 + sig)
    k2 = 1 - c * k1 ** (40.0 / 17.0)
    rc = rn * a * math.sqrt(k2)
    return (rc - r) / length


def planing_force(st, alpha_nt):
    """F of docs/model.md section 2.6 (k_im = +1), from svsim keys' defaults."""
    sig = st.key("vehicle.cavitation_number")
    rn = st.key("vehicle.cavitator_radius_m")
    r = st.key("vehicle.tail_radius_m")
    length = st.key("vehicle.length_m")
    cx0 = st.key("vehicle.cavitator_drag_coeff")
    rho = st.key("vehicle.water_density_kg_m3")
    v = st.key("vehicle.speed_m_s")
    a = math.sqrt(cx0 * (1 + sig) / sig)
    s = 1.92 / sig - 3
    k1 = (length / rn) / s - 1
    c = 1 - 4.5 * sig / (1 + sig)
    k2 = 1 - c * k1 ** (40.0 / 17.0)
    rc = rn * a * math.sqrt(k2)
    rc_dot = (20.0 / 17.0) * a * v * c * k1 ** (23.0 / 17.0) / (math.sqrt(k2) * s)
    gap = rc - r
    h = length * alpha_nt - gap
    if h <= 0:
        return 0.0
    aim = alpha_nt + rc_dot / v
    return (rho * v * v * math.pi * r * r * math.sin(aim) * math.cos(aim) * (1 - (gap / (h + gap)) ** 2)
            * (r + h) / (r + 2 * h))


def wrap(x):
    return (x + np.pi) % (2 * np.pi) - np.pi


def rms(x):
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else float("nan")


_TRACES = {}


def load_trace(path):
    if path in _TRACES:
        return _TRACES[path]
    with open(path) as f:
        header = f.readline().strip().split(",")
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError:
        data = np.zeros((0, len(header)))
    tr = {h: data[:, i] for i, h in enumerate(header)}
    _TRACES.clear()
    _TRACES[path] = tr
    return tr


def read_csv(path):
    import csv
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--svsim", default="build/host-release/sim_host/svsim")
    ap.add_argument("--out-dir", default="out/flight")
    ap.add_argument("--img-dir", default="docs/img/flight")
    ap.add_argument("--jobs", type=int, default=2, help="svsim sweep worker threads (default 2)")
    ap.add_argument("--duration", type=float, default=60.0, help="length of the single runs (s)")
    ap.add_argument("--doa-duration", type=float, default=30.0, help="length of the DOA runs (s)")
    ap.add_argument("--doa-n", type=int, default=15, help="DOA grid points per axis")
    ap.add_argument("--doa-lags", default="0.001,0.01,0.02,0.03,0.04,0.05,0.06,0.07,0.08",
                    help="plant servo lags of the lag map (s; the servo model needs > 0)")
    ap.add_argument("--doa-lag-n", type=int, default=9, help="pitch offsets of the lag map")
    ap.add_argument("--only", default="a,b,c,d,e,f", help="parts to run (a table, b histories, c DOA, d yaw, e "
                                                           "ablation, f actuator feedback)")
    ap.add_argument("--doc", default="docs/flight.md",
                    help="replace the tables between <!-- BEGIN table X --> and <!-- END table X --> here ('' : none)")
    ap.add_argument("--reuse", action="store_true", help="skip runs whose outputs exist with the same command")
    args = ap.parse_args()
    st = Study(args)
    parts = args.only.split(",")
    log("svsim %s, out %s, figures %s" % (args.svsim, args.out_dir, args.img_dir))
    st.physics()
    if "a" in parts or "b" in parts:
        results = st.comparison()
        st.paper_servo_plot(results)
        if "b" in parts:
            st.histories(results)
    if "d" in parts:
        st.yaw()
    if "e" in parts:
        st.ablation()
        st.allocation()
        st.windup()
    if "f" in parts:
        st.feedback()
    if "c" in parts:
        st.doa()
        st.offsets()
    st.write_tables()


if __name__ == "__main__":
    main()
