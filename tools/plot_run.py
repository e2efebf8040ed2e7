#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""One figure of one or more svsim runs (svsim run, hil or the main job's out/hil-*): attitude against the
reference, the tracking error, the actuator commands, and the inter-event times.

Usage:
  /usr/bin/python3 tools/plot_run.py RUN_DIR [RUN_DIR ...] [--out FILE.png] [--from T0] [--to T1]

Each RUN_DIR holds trace.csv (and summary.json, whose scenario, profile, trigger ratio and RMS go into the
legend when it is there). The reference and the error are the trace's phi_d, theta_d, psi_d: the scenario's
reference (the flyable profile's governors may fly a reference of their own). Several runs are drawn over each other, one colour each. The default output is
the first RUN_DIR's run.png. Angles and deflections in deg, time in s. Exit 0 with the figure written, 2 when
a RUN_DIR has no trace.csv or an option is bad (nothing is written then).
Only /usr/bin/python3 with Debian's python3-matplotlib and python3-numpy.
"""
import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DEG = 180.0 / math.pi
AXES = (("phi", "phi_d", "roll"), ("theta", "theta_d", "pitch"), ("psi", "psi_d", "yaw"))
ACTUATORS = (("delta_c", "cavitator"), ("delta_f1", "fin 1"), ("delta_f2", "fin 2"), ("delta_f3", "fin 3"),
             ("delta_f4", "fin 4"))


def load_trace(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        raise ValueError("%s has no rows" % path)
    header, data = rows[0], np.array(rows[1:], dtype=float)
    return {name: data[:, i] for i, name in enumerate(header)}


def label_of(run_dir):
    """The run's name in the legend: its folder, and from summary.json what it was and how it did."""
    name = os.path.basename(os.path.normpath(run_dir))
    try:
        with open(os.path.join(run_dir, "summary.json")) as f:
            s = json.load(f)
    except (OSError, ValueError):
        return name
    prov = s.get("provenance", {})
    parts = [name]
    if prov:
        parts.append("%s, %s, %s" % (prov.get("scenario", "?"), prov.get("profile", "?"), prov.get("actuator", "?")))
    if "trigger_ratio" in s:
        parts.append("events %.2f %%" % (100 * s["trigger_ratio"]))
    rms = s.get("rms_error_flyable_after_1s") or s.get("rms_error_after_1s")
    if rms:
        parts.append("RMS %.4f / %.4f deg" % (rms[0] * DEG, rms[1] * DEG))
    return "; ".join(parts)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", metavar="RUN_DIR")
    ap.add_argument("--out")
    ap.add_argument("--from", dest="t0", type=float, default=None)
    ap.add_argument("--to", dest="t1", type=float, default=None)
    a = ap.parse_args()
    if a.t0 is not None and a.t1 is not None and not a.t0 < a.t1:
        print("plot_run: --from must be before --to", file=sys.stderr)
        return 2
    runs = []
    for d in a.runs:
        path = os.path.join(d, "trace.csv")
        if not os.path.isfile(path):
            print("plot_run: %s: no trace.csv (a run's folder: svsim run/hil --out-dir)" % d, file=sys.stderr)
            return 2
        try:
            tr = load_trace(path)
        except ValueError as e:
            print("plot_run: %s" % e, file=sys.stderr)
            return 2
        keep = np.ones_like(tr["t"], dtype=bool)
        if a.t0 is not None:
            keep &= tr["t"] >= a.t0
        if a.t1 is not None:
            keep &= tr["t"] <= a.t1
        runs.append(({k: v[keep] for k, v in tr.items()}, label_of(d)))
    out = a.out or os.path.join(a.runs[0], "run.png")
    fig, ax = plt.subplots(4, 2, figsize=(13, 11))
    for i in (1, 2, 3):
        ax[i, 0].sharex(ax[0, 0])  # time on the left column and the three error plots; the histogram its own
    for i in (1, 2):
        ax[i, 1].sharex(ax[0, 1])
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for r, (tr, label) in enumerate(runs):
        c = colors[r % len(colors)]
        t = tr["t"]
        for i, (x, xd, name) in enumerate(AXES):
            ax[i, 0].plot(t, tr[x] * DEG, color=c, lw=1.0, label=label if i == 0 else None)
            if r == 0:
                ax[i, 0].plot(t, tr[xd] * DEG, "k--", lw=0.8, label="reference" if i == 0 else None)
            ax[i, 1].plot(t, (tr[x] - tr[xd]) * DEG, color=c, lw=0.8)
            ax[i, 0].set_ylabel("%s, deg" % name)
            ax[i, 1].set_ylabel("%s error, deg" % name)
        for j, (col, name) in enumerate(ACTUATORS):
            ax[3, 0].step(t, tr[col] * DEG, where="post", lw=0.8, color=c if len(runs) > 1 else colors[j],
                          label=name if r == 0 and len(runs) == 1 else None)
        ev = t[tr["event"] > 0.5]
        if len(ev) > 1:
            gaps_ms = np.diff(ev) * 1e3
            ax[3, 1].hist(gaps_ms, bins=min(60, max(5, len(gaps_ms) // 10)), color=c, alpha=0.6,
                          label="%d events, median %.0f ms" % (len(ev), float(np.median(gaps_ms))))
    ax[3, 0].set_ylabel("command, deg")
    ax[3, 0].set_xlabel("t, s")
    ax[3, 1].set_xlabel("inter-event time, ms")
    ax[3, 1].set_ylabel("events")
    ax[2, 1].set_xlabel("t, s")
    for row in ax:
        for x in row:
            x.grid(True, alpha=0.3)
    ax[0, 0].legend(fontsize=7, loc="best")
    if len(runs) == 1:
        ax[3, 0].legend(fontsize=7, ncol=5, loc="best")
    if ax[3, 1].get_legend_handles_labels()[0]:
        ax[3, 1].legend(fontsize=7)
    fig.suptitle("svsim runs: %s" % ", ".join(os.path.basename(os.path.normpath(d)) for d in a.runs), fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    print("wrote %s" % out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
