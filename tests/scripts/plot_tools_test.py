#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""tools/plot_run.py and tools/plot_figures.py on svsim's own outputs: the figure is written at the size the
tool asks for (1300 x 1100 pixels at 100 dpi) with something drawn in every panel; bad input draws nothing.

    /usr/bin/python3 tests/scripts/plot_tools_test.py SVSIM SOURCE_DIR
"""
import os
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.image  # noqa: E402

svsim, source = sys.argv[1], sys.argv[2]
plot_run = os.path.join(source, "tools", "plot_run.py")
plot_figures = os.path.join(source, "tools", "plot_figures.py")
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


def tool(*args):
    return subprocess.run(["/usr/bin/python3", *args], capture_output=True, text=True)


with tempfile.TemporaryDirectory() as work:
    runs = []
    for name, extra in (("a", []), ("b", ["--set", "sensor.preset=mems"])):
        d = os.path.join(work, name)
        subprocess.run([svsim, "run", "--scenario", "pitch-sine", "--profile", "flyable", "--actuator", "servo",
                        "--duration", "0.5", "--out-dir", d, "--quiet", *extra], check=True, capture_output=True)
        runs.append(d)
    p = tool(plot_run, *runs)
    png = os.path.join(runs[0], "run.png")
    check(p.returncode == 0 and os.path.isfile(png), "plot_run: exit %d, %s" % (p.returncode, p.stderr))
    if os.path.isfile(png):
        img = matplotlib.image.imread(png)
        check(img.shape[:2] == (1100, 1300), "plot_run: %s pixels, expected 1100 x 1300" % (img.shape[:2],))
        # Every one of the 4 x 2 panels has data drawn in it: coloured pixels (a channel spread above 0.3; the
        # background, grid, spines, text and the black reference are grey) inside its box (the panels span about
        # 0.08-0.46 and 0.57-0.97 of the width and four equal bands of the height).
        h, w = img.shape[:2]
        for row in range(4):
            for col, (x0, x1) in enumerate(((0.08, 0.46), (0.57, 0.97))):
                y0, y1 = int(h * (0.06 + 0.235 * row)), int(h * (0.06 + 0.235 * row + 0.17))
                panel = img[y0:y1, int(w * x0):int(w * x1), :3]
                coloured = int(((panel.max(axis=2) - panel.min(axis=2)) > 0.3).sum())
                check(coloured > 50, "plot_run: panel %d,%d has %d coloured pixels" % (row, col, coloured))
    p = tool(plot_run, os.path.join(work, "none"), "--out", os.path.join(work, "x.png"))
    check(p.returncode == 2 and "none" in p.stderr and not os.path.exists(os.path.join(work, "x.png")),
          "plot_run without a trace: exit %d, %r" % (p.returncode, p.stderr))
    p = tool(plot_run, runs[0], "--from", "2", "--to", "1")
    check(p.returncode == 2 and "--from" in p.stderr, "plot_run --from after --to: exit %d" % p.returncode)
    # plot_figures: the main job's folder names (hil-NAME) are found; a folder without any draws nothing.
    figs = os.path.join(work, "figs")
    p = tool(plot_figures, os.path.join(work, "empty"), figs)
    check(p.returncode == 1 and "nothing drawn" in p.stderr, "plot_figures on no runs: exit %d" % p.returncode)
    d = os.path.join(work, "main", "hil-paper-4.1")
    subprocess.run([svsim, "run", "--scenario", "paper-4.1", "--duration", "0.5", "--out-dir", d, "--quiet"],
                   check=True, capture_output=True)
    p = tool(plot_figures, os.path.join(work, "main"), figs)
    check(p.returncode == 0 and os.path.isfile(os.path.join(figs, "fig11_inter_event.png")),
          "plot_figures on hil-paper-4.1: exit %d, %s" % (p.returncode, p.stderr))

if failures:
    for f in failures:
        print("FAIL:", f)
    sys.exit(1)
print("plot_run and plot_figures: figures drawn from svsim's outputs, bad input refused")
