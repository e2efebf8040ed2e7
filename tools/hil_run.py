# SPDX-License-Identifier: BSD-3-Clause
"""What the HIL campaigns (fault_campaign.py, outage_campaign.py, actuator_campaign.py) share: one `svsim hil`
run with its progress line (run(): the exit code and the message that says how it ended), the results written
(write_results()), and the command line of a per-scenario campaign (scenario_campaign())."""
import argparse
import json
import os
import subprocess
import sys
import time


def run(cmd, i, n, name, t0, width=22):
    """Runs cmd (a list) as run i (0-based) of n of a campaign started at time.time() == t0 and prints its progress
    line (elapsed time, and the time left at the mean rate so far). Returns (exit code, message): the message is
    the divergence's first line ("... diverged at t = ..."), else the last line of stderr."""
    p = subprocess.run(cmd, capture_output=True, text=True)
    el = time.time() - t0
    left = el / (i + 1) * (n - i - 1)
    print(f"[{i + 1:2d}/{n}] {name:{width}s} exit {p.returncode}  ({el:5.0f} s, about {left:4.0f} s left)",
          file=sys.stderr, flush=True)
    err = p.stderr.strip().splitlines()
    diverged = [l for l in err if "diverged at" in l]
    msg = diverged[0].split("svsim: ")[-1].split(":")[0] if diverged else (err[-1] if err else "")
    return p.returncode, msg


def write_results(out, lines, rows, t0):
    """Writes the table (markdown lines) to OUT/results.md and the rows to OUT/results.json; prints both paths."""
    table = "\n".join(lines) + "\n"
    with open(os.path.join(out, "results.md"), "w") as f:
        f.write(table)
    with open(os.path.join(out, "results.json"), "w") as f:
        json.dump(rows, f, indent=1)
    print(table)
    print(f"wrote {out}/results.md and results.json ({time.time() - t0:.0f} s)")


def scenario_campaign(name, doc):
    """The command line every per-scenario campaign takes: --svsim, --out (default build/NAME), --set KEY=VALUE
    (repeatable, passed to every run) and --scenario (repeatable; default every scenario in scenarios/). Returns
    (arguments, scenarios, the --set options as svsim arguments), or None when there is no svsim (said on stderr:
    the caller exits 2). Creates the output folder."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=doc.split("\n")[0])
    ap.add_argument("--svsim", default=os.path.join(root, "build/host-release/sim_host/svsim"))
    ap.add_argument("--out", default=os.path.join(root, "build", name))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--scenario", action="append", default=[], help="only these (default: every scenario)")
    a = ap.parse_args()
    if not os.access(a.svsim, os.X_OK):
        print(f"{name}: no svsim at {a.svsim} (build the host-release preset)", file=sys.stderr)
        return None
    scenarios = a.scenario or sorted(f[:-5] for f in os.listdir(os.path.join(root, "scenarios")) if f.endswith(".toml"))
    os.makedirs(a.out, exist_ok=True)
    return a, scenarios, sum((["--set", s] for s in a.set), [])
