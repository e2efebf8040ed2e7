#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""Turn svsim traces into the paper's figures (PNG).

Usage: /usr/bin/python3 tools/plot_figures.py RUNS_DIR OUT_DIR
RUNS_DIR holds the run directories that scripts/main.sh writes: hil-paper-4.1, hil-paper-4.1-no-trigger,
hil-paper-4.2-case1, hil-paper-4.2-case2 (each with trace.csv; the same names without hil- are taken too).
Missing runs are reported and their figures skipped; with none of them it draws nothing and exits 1.
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DEG = 180.0 / math.pi
ANGLES = ("phi", "theta", "psi")
ACTUATORS = ("delta_c", "delta_f1", "delta_f2", "delta_f3", "delta_f4")


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    return {name: data[:, i] for i, name in enumerate(header)}


def save(fig, out_dir, name):
    path = os.path.join(out_dir, name)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print("wrote", path)


def angles(first, second, labels, title, out_dir, name):
    """Attitude of two runs against the reference (taken from the first)."""
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for ax, a in zip(axes, ANGLES):
        ax.plot(first["t"], first[a + "_d"] * DEG, "k--", lw=1, label="reference")
        ax.plot(first["t"], first[a] * DEG, lw=1.2, label=labels[0])
        ax.plot(second["t"], second[a] * DEG, lw=1.0, label=labels[1])
        ax.set_ylabel(a + " (deg)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(title)
    save(fig, out_dir, name)


def control_signals(trig, base, out_dir, window=None, name="fig09_10_control.png"):
    if window is not None:
        trig = clip(trig, *window)
        base = clip(base, *window)
    fig, axes = plt.subplots(3, 2, figsize=(12, 8), sharex=True)
    for i in range(3):
        ax = axes[i][0]
        ax.plot(base["t"], base["tau_%d" % (i + 1)], lw=1, label="tau, no trigger")
        ax.step(trig["t"], trig["eta_%d" % (i + 1)], where="post", lw=1, label="eta (held), trigger")
        ax.set_ylabel("tau_%d (rad/s^2)" % (i + 1))
        ax.set_ylim(*robust_limits(np.concatenate([base["tau_%d" % (i + 1)], trig["eta_%d" % (i + 1)]])))
        ax.grid(alpha=0.3)
    axes[0][0].legend(loc="upper right")
    for i, a in enumerate(("delta_c", "delta_f1", "delta_f2")):
        ax = axes[i][1]
        ax.plot(base["t"], base[a] * DEG, lw=1, label="no trigger")
        ax.step(trig["t"], trig[a] * DEG, where="post", lw=1, label="trigger (held)")
        ax.set_ylabel(a + " (deg)")
        ax.set_ylim(*robust_limits(np.concatenate([base[a], trig[a]]) * DEG))
        ax.grid(alpha=0.3)
    axes[0][1].legend(loc="upper right")
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    span = "" if window is None else ", t in [%g, %g] s" % window
    fig.suptitle("Sec. 4.1: control and deflections, held as square waves by the trigger (Fig. 9/10%s)\n"
                 "y range: 1st-99th percentile (the t = 0 transient is off-scale)" % span)
    save(fig, out_dir, name)


def clip(run, t0, t1):
    keep = (run["t"] >= t0) & (run["t"] <= t1)
    return {k: v[keep] for k, v in run.items()}


def robust_limits(x):
    lo, hi = np.percentile(x, 1), np.percentile(x, 99)
    pad = 0.1 * (hi - lo) + 1e-9
    return lo - pad, hi + pad


def inter_event(run, title, out_dir, name):
    t = run["t"][run["event"] > 0.5]
    gaps = np.diff(t)
    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.plot(t[1:], gaps * 1e3, "r.", ms=3)
    ax.set_xlabel("event time (s)")
    ax.set_ylabel("inter-event time (ms)")
    ratio = 100.0 * len(t) / len(run["t"])
    ax.set_title("%s: %d events in %d steps (%.2f %%), no Zeno: min gap %.1f ms"
                 % (title, len(t), len(run["t"]), ratio, gaps.min() * 1e3 if len(gaps) else float("nan")))
    ax.grid(alpha=0.3)
    save(fig, out_dir, name)


def observer(run, out_dir):
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for i, ax in enumerate(axes):
        ax.plot(run["t"], run["hmf_%d" % (i + 1)], "k--", lw=1.2, label="H Mf (true)")
        ax.plot(run["t"], run["z2_%d" % (i + 1)], lw=1, label="z2 (observer)")
        ax.set_ylabel("axis %d (rad/s^2)" % (i + 1))
        ax.set_ylim(*robust_limits(np.concatenate([run["hmf_%d" % (i + 1)], run["z2_%d" % (i + 1)]])))
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle("Sec. 4.2 case 1: observer output z2 against the true H Mf (Fig. 15)")
    save(fig, out_dir, "fig15_observer.png")


def main(argv):
    if len(argv) != 3:
        sys.exit(__doc__)
    runs_dir, out_dir = argv[1], argv[2]
    os.makedirs(out_dir, exist_ok=True)
    runs = {}
    for name in ("paper-4.1", "paper-4.1-no-trigger", "paper-4.2-case1", "paper-4.2-case2"):
        # scripts/main.sh names its runs hil-NAME; a folder of svsim run outputs may use NAME itself.
        paths = [os.path.join(runs_dir, d, "trace.csv") for d in ("hil-" + name, name)]
        found = [p for p in paths if os.path.exists(p)]
        if found:
            runs[name] = load(found[0])
        else:
            print("missing", " and ".join(paths), "- its figures are skipped", file=sys.stderr)
    if not runs:
        print("plot_figures: no run of the paper's scenarios in %s: nothing drawn" % runs_dir, file=sys.stderr)
        return 1
    if "paper-4.1" in runs and "paper-4.1-no-trigger" in runs:
        angles(runs["paper-4.1-no-trigger"], runs["paper-4.1"], ("without trigger", "with trigger"),
               "Sec. 4.1: attitude vs reference with and without the event trigger (Fig. 7/8)", out_dir,
               "fig07_08_angles.png")
        control_signals(runs["paper-4.1"], runs["paper-4.1-no-trigger"], out_dir)
        control_signals(runs["paper-4.1"], runs["paper-4.1-no-trigger"], out_dir, (2.0, 2.3),
                        "fig09_10_control_zoom.png")
    if "paper-4.1" in runs:
        inter_event(runs["paper-4.1"], "Sec. 4.1 (Fig. 11)", out_dir, "fig11_inter_event.png")
    if "paper-4.2-case1" in runs and "paper-4.2-case2" in runs:
        angles(runs["paper-4.2-case1"], runs["paper-4.2-case2"],
               ("case 1: X1(0) = [0.1, 0, 0]", "case 2: X1(0) = [0.2, 0, 0.2]"),
               "Sec. 4.2 under the disturbance: the two initial conditions (Fig. 12-14)", out_dir, "fig12_14_cases.png")
    if "paper-4.2-case1" in runs:
        observer(runs["paper-4.2-case1"], out_dir)
        inter_event(runs["paper-4.2-case1"], "Sec. 4.2 case 1 (Fig. 16)", out_dir, "fig16_inter_event.png")


if __name__ == "__main__":
    sys.exit(main(sys.argv))
