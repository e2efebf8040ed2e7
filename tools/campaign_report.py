#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""Report on a campaign CSV of `svsim sweep` (or `svsim merge`), as Markdown on standard output, and a PNG.

Usage: tools/campaign_report.py CSV [--out-dir DIR] [--title T] [--png NAME] [--worst N]

The text: runs, success rate (status ok and converged), counts of ok / diverged / invalid, the percentiles
p50, p95, p99 and the worst value of the RMS attitude errors (after the first second), of the final-window
errors and of the trigger ratio over the runs that finished (status ok), how each swept value goes with the
error and with failure (Spearman rank correlation), and the worst runs with the command that reruns each.
Worst: diverged runs first (earliest divergence first), then runs that did not converge, then the largest
max(rms_phi_deg, rms_theta_deg). Percentiles are numpy's (linear interpolation between order statistics).

The PNG (DIR/NAME, default DIR/<csv name>.png, DIR default the CSV's folder): histograms of the RMS roll,
pitch and yaw errors and of the trigger ratio, and max(rms_phi, rms_theta) against every swept value,
converged runs in blue, finished but not converged in orange, diverged runs as red crosses along the top.
Needs python3-matplotlib (scripts/setup.sh). A bad option or an unreadable CSV exits 2 before any output.
"""
import argparse
import csv
import math
import os
import sys

import numpy as np

FIXED_BEFORE = ["index", "seed", "status", "t_diverged_s"]
FIRST_FIGURE = "converged"  # the first column after the swept values
ERROR_COLUMNS = [
    ("rms_phi_deg", "RMS roll error after 1 s, deg"),
    ("rms_theta_deg", "RMS pitch error after 1 s, deg"),
    ("rms_psi_deg", "RMS yaw error after 1 s, deg"),
    ("rms_flyable_psi_deg", "RMS yaw error against the flyable reference, deg"),
    ("final_max_phi_deg", "max roll error over the final window, deg"),
    ("final_max_theta_deg", "max pitch error over the final window, deg"),
    ("max_phi_deg", "max roll error after 1 s, deg"),
    ("max_theta_deg", "max pitch error after 1 s, deg"),
    ("trigger_ratio", "trigger ratio (events / periodic samples)"),
    ("peak_over_travel_max", "peak fin/cavitator command over its travel"),
]


def fail(msg):
    print("campaign_report: " + msg, file=sys.stderr)
    sys.exit(2)


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("csv", help="campaign CSV (svsim sweep --out, or svsim merge --out)")
    p.add_argument("--out-dir", help="where the PNG goes (default: the CSV's folder)")
    p.add_argument("--title", help="title of the report (default: the CSV's name)")
    p.add_argument("--png", help="PNG file name in --out-dir (default: the CSV's name with .png)")
    p.add_argument("--worst", type=int, default=5, help="how many worst runs to list (default 5)")
    a = p.parse_args()
    if a.worst < 0:
        p.error("argument --worst: must be >= 0")
    return a


def read_campaign(path):
    try:
        with open(path, newline="") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            rows = [r for r in reader if r]
    except OSError as e:
        fail("cannot read '%s': %s" % (path, e.strerror))
    if header is None or header[: len(FIXED_BEFORE)] != FIXED_BEFORE or FIRST_FIGURE not in header:
        fail("'%s' is not a campaign CSV of svsim sweep (its header differs)" % path)
    for r in rows:
        if len(r) != len(header):
            fail("'%s': run %s has %d fields, the header %d" % (path, r[0], len(r), len(header)))
    swept = header[len(FIXED_BEFORE): header.index(FIRST_FIGURE)]
    return header, rows, swept


def column(header, rows, name):
    i = header.index(name)
    return np.array([float(r[i]) if r[i] != "" else math.nan for r in rows])


def fmt(x):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if x == 0:
        return "0"
    a = abs(x)
    if a >= 1000 or a < 0.001:
        return "%.3g" % x
    return "%.4g" % x


def ranks(x):
    order = np.argsort(x, kind="stable")
    r = np.empty(len(x))
    r[order] = np.arange(len(x))
    # ties: average rank
    vals = x[order]
    i = 0
    while i < len(vals):
        j = i
        while j + 1 < len(vals) and vals[j + 1] == vals[i]:
            j += 1
        if j > i:
            r[order[i: j + 1]] = (i + j) / 2.0
        i = j + 1
    return r


def spearman(x, y):
    m = ~(np.isnan(x) | np.isnan(y))
    if m.sum() < 3:
        return math.nan
    rx, ry = ranks(x[m]), ranks(y[m])
    if rx.std() == 0 or ry.std() == 0:
        return math.nan
    return float(np.corrcoef(rx, ry)[0, 1])


def fifths(x, fails):
    """The share of failed runs in each fifth of the value's range, lowest fifth first."""
    m = np.isfinite(x)
    if m.sum() == 0 or np.nanmax(x) == np.nanmin(x):
        return "-"
    edges = np.linspace(np.nanmin(x), np.nanmax(x), 6)
    b = np.clip(np.searchsorted(edges, x[m], side="right") - 1, 0, 4)
    f = fails[m]
    parts = []
    for i in range(5):
        n = int((b == i).sum())
        parts.append("%.0f %%" % (100.0 * f[b == i].sum() / n) if n else "-")
    return " / ".join(parts)


def main():
    a = parse_args()
    header, rows, swept = read_campaign(a.csv)
    out_dir = a.out_dir or os.path.dirname(a.csv) or "."
    png_name = a.png or (os.path.splitext(os.path.basename(a.csv))[0] + ".png")
    title = a.title or os.path.basename(a.csv)

    n = len(rows)
    status = [r[header.index("status")] for r in rows]
    ok = np.array([s == "ok" for s in status])
    diverged = np.array([s == "diverged" for s in status])
    invalid = np.array([s == "invalid" for s in status])
    converged = column(header, rows, "converged") == 1
    idx = column(header, rows, "index").astype(int)
    t_div = column(header, rows, "t_diverged_s")
    rerun = [r[header.index("rerun")] for r in rows]
    message = [r[header.index("message")] for r in rows]
    cols = {name: column(header, rows, name) for name, _ in ERROR_COLUMNS if name in header}
    params = {k: column(header, rows, k) for k in swept}
    att = np.fmax(cols["rms_phi_deg"], cols["rms_theta_deg"])

    def pct(k, c):
        return 100.0 * k / c if c else math.nan

    out = []
    out.append("## %s" % title)
    out.append("")
    out.append("`%s`: %d runs." % (a.csv, n))
    out.append("")
    out.append("| runs | success (ok and converged) | ok | not converged (ok) | diverged | invalid |")
    out.append("| ---: | ---: | ---: | ---: | ---: | ---: |")
    out.append("| %d | %d (%.2f %%) | %d | %d | %d | %d |" % (
        n, int(converged.sum()), pct(converged.sum(), n), int(ok.sum()), int((ok & ~converged).sum()),
        int(diverged.sum()), int(invalid.sum())))
    out.append("")
    out.append("Over the %d runs that finished (status ok); worst is the largest value:" % int(ok.sum()))
    out.append("")
    out.append("| figure | p50 | p95 | p99 | worst | worst run |")
    out.append("| --- | ---: | ---: | ---: | ---: | ---: |")
    for name, _ in ERROR_COLUMNS:
        if name not in cols:
            continue
        v = cols[name][ok]
        v = v[~np.isnan(v)]
        if len(v) == 0:
            out.append("| %s | - | - | - | - | - |" % name)
            continue
        p50, p95, p99 = np.percentile(v, [50, 95, 99])
        worst_i = idx[ok][~np.isnan(cols[name][ok])][int(np.argmax(v))]
        out.append("| %s | %s | %s | %s | %s | %d |" % (name, fmt(p50), fmt(p95), fmt(p99), fmt(v.max()),
                                                        worst_i))
    out.append("")
    if swept:
        fails = ~converged
        out.append("Swept values against the outcome: Spearman rank correlation with max(rms_phi_deg, "
                   "rms_theta_deg) and with the trigger ratio (runs that finished), and the mean of the value "
                   "over the failed runs (not ok and converged) against the successful ones:")
        out.append("")
        out.append("| value | range | rho(att. RMS) | rho(trigger ratio) | mean if failed | mean if success | "
                   "failed, per fifth of the range |")
        out.append("| --- | --- | ---: | ---: | ---: | ---: | --- |")
        for k in swept:
            x = params[k]
            rng = "%s .. %s" % (fmt(np.nanmin(x)), fmt(np.nanmax(x))) if np.isfinite(x).any() else "-"
            mf = float(np.nanmean(x[fails])) if fails.any() else math.nan
            ms = float(np.nanmean(x[~fails])) if (~fails).any() else math.nan
            out.append("| %s | %s | %s | %s | %s | %s | %s |" % (
                k, rng, fmt(spearman(x[ok], att[ok])), fmt(spearman(x[ok], cols["trigger_ratio"][ok])),
                fmt(mf), fmt(ms), fifths(x, fails)))
        out.append("")

    # Worst runs.
    def badness(i):
        if diverged[i]:
            return (0, t_div[i] if not math.isnan(t_div[i]) else 0.0)
        if invalid[i]:
            return (3, 0.0)
        if not converged[i]:
            return (1, -att[i])
        return (2, -att[i])

    order = sorted((i for i in range(n) if not invalid[i]), key=badness)[: a.worst]
    if order:
        out.append("Worst %d runs (diverged first, then not converged, then the largest attitude RMS):" % len(order))
        out.append("")
        for i in order:
            what = ["run %d" % idx[i], "status %s" % status[i]]
            if diverged[i]:
                what.append("diverged at %s s" % fmt(t_div[i]))
            else:
                what.append("converged" if converged[i] else "not converged")
                what.append("rms phi/theta/psi %s/%s/%s deg" % (
                    fmt(cols["rms_phi_deg"][i]), fmt(cols["rms_theta_deg"][i]), fmt(cols["rms_psi_deg"][i])))
                what.append("trigger ratio %s" % fmt(cols["trigger_ratio"][i]))
            if swept:
                what.append(", ".join("%s=%s" % (k, fmt(params[k][i])) for k in swept))
            out.append("- " + "; ".join(what))
            if message[i]:
                out.append("  - message: %s" % message[i])
            out.append("")
            out.append("  ```sh\n  %s\n  ```" % rerun[i])
        out.append("")
    if invalid.any():
        out.append("Invalid runs (a drawn value outside its key's range): %d; first: run %d: %s" % (
            int(invalid.sum()), idx[invalid][0], message[int(np.argmax(invalid))]))
        out.append("")

    os.makedirs(out_dir, exist_ok=True)
    png = os.path.join(out_dir, png_name)
    plot(png, title, n, cols, ok, converged, diverged, params, att)
    out.append("Figure: `%s`" % png)
    print("\n".join(out))


def plot(png, title, n, cols, ok, converged, diverged, params, att):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    hists = [("rms_phi_deg", "RMS roll error, deg"), ("rms_theta_deg", "RMS pitch error, deg"),
             ("rms_flyable_psi_deg", "RMS yaw error (flyable reference), deg") if "rms_flyable_psi_deg" in cols
             else ("rms_psi_deg", "RMS yaw error, deg"),
             ("trigger_ratio", "trigger ratio")]
    keys = list(params)
    ncol = 4
    nrow = 1 + (len(keys) + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.0 * ncol, 3.3 * nrow), squeeze=False)
    fig.suptitle("%s: %d runs, %d converged (%.1f %%), %d diverged" % (
        title, n, int(converged.sum()), 100.0 * converged.sum() / max(n, 1), int(diverged.sum())), fontsize=12)
    good = ok & converged
    bad = ok & ~converged
    for ax, (name, label) in zip(axes[0], hists):
        v = cols[name]
        data = [v[good & ~np.isnan(v)], v[bad & ~np.isnan(v)]]
        allv = np.concatenate(data)
        if len(allv) == 0:
            ax.set_visible(False)
            continue
        lo, hi = allv.min(), allv.max() if allv.max() > allv.min() else allv.min() + 1
        logx = lo > 0 and hi / lo > 100  # errors spread over decades: log bins
        bins = np.geomspace(lo, hi, 41) if logx else np.linspace(lo, hi, 41)
        if logx:
            ax.set_xscale("log")
        ax.hist(data, bins=bins, stacked=True, color=["tab:blue", "tab:orange"],
                label=["converged", "not converged"])
        ax.set_yscale("log")
        ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
        p50, p95, p99 = np.percentile(allv, [50, 95, 99])
        for p, ls in ((p50, "-"), (p95, "--"), (p99, ":")):
            ax.axvline(p, color="k", lw=0.8, ls=ls)
        ax.set_title("p50 %s  p95 %s  p99 %s" % (fmt(p50), fmt(p95), fmt(p99)), fontsize=9)
    axes[0][0].legend(fontsize=8)
    top = np.nanmax(att[ok]) if ok.any() else 1.0
    for j, k in enumerate(keys):
        ax = axes[1 + j // ncol][j % ncol]
        x = params[k]
        ax.scatter(x[good], att[good], s=3, alpha=0.4, color="tab:blue", label="converged", rasterized=True)
        ax.scatter(x[bad], att[bad], s=6, alpha=0.7, color="tab:orange", label="not converged")
        if diverged.any():
            ax.scatter(x[diverged], np.full(int(diverged.sum()), top * 1.05), marker="x", s=14, color="tab:red",
                       label="diverged")
        ax.set_xlabel(k)
        ax.set_ylabel("max(RMS roll, pitch), deg")
        ax.set_yscale("log")
        if j == 0:
            ax.legend(fontsize=7, markerscale=2)
    for j in range(len(keys), (nrow - 1) * ncol):
        axes[1 + j // ncol][j % ncol].set_visible(False)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(png, dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    main()
