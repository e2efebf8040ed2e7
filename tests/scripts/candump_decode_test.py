#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""`svsim run --codec --candump` decoded by another project's parser (tools/candump_decode.py, through Debian's
python3-canmatrix and hal/can/svfc.dbc) against what the simulator itself recorded in trace.csv and
summary.json: the log is checked by the numbers of a different program, not by the codec that wrote it.

    /usr/bin/python3 tests/scripts/candump_decode_test.py SVSIM SOURCE_DIR

1. pitch-sine, flyable, servo, ideal sensors, 1 s: every sensor frame carries the state of its step (the
   trace's phi, theta, psi, p, q, r are the plant's at t_k; it has no v, w) to half an LSB of its signal; every command
   frame carries the deflection the actuator node then holds (the trace's delta_*) to half an LSB (5e-6
   rad); frames without the keepalive flag come at event steps only; the counts of command, keepalive and
   status frames are the summary's; every CRC and alive counter checks.
2. The same under the mems sensor with the 10 ms minimum interval, 3 s (keepalives appear): the command
   frames as in 1.
3. Bad input: a log that does not exist, an unwritable --out and `--candump` without `--codec` exit 2; a log
   without frames, and a frame on a described ID in another length, exit 1.
"""
import collections
import csv
import json
import os
import subprocess
import sys
import tempfile

svsim, source = sys.argv[1], sys.argv[2]
decoder = os.path.join(source, "tools", "candump_decode.py")
dbc = os.path.join(source, "hal", "can", "svfc.dbc")
failures = []
counts = collections.Counter()
ACT = ["ACT_CMD_CAV", "ACT_CMD_FIN1", "ACT_CMD_FIN2", "ACT_CMD_FIN3", "ACT_CMD_FIN4"]
DELTA = ["delta_c", "delta_f1", "delta_f2", "delta_f3", "delta_f4"]


def check(cond, what):
    if not cond:
        failures.append(what)


def run_and_decode(work, name, extra):
    out = os.path.join(work, name)
    subprocess.run([svsim, "run", "--scenario", "pitch-sine", "--profile", "flyable", "--actuator", "servo", "--codec",
                    "--candump", "--out-dir", out, "--quiet", *extra], check=True, capture_output=True)
    p = subprocess.run(["/usr/bin/python3", decoder, os.path.join(out, "candump.log"), "--dbc", dbc, "--out",
                        os.path.join(out, "values.csv")], capture_output=True, text=True)
    check(p.returncode == 0, "%s: the decoder exited %d: %s" % (name, p.returncode, p.stderr.strip()))
    with open(os.path.join(out, "trace.csv")) as f:
        trace = list(csv.DictReader(f))
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    frames = collections.OrderedDict()  # (t, message, occurrence) -> {signal: value}
    seen = collections.Counter()
    with open(os.path.join(out, "values.csv")) as f:
        for r in csv.DictReader(f):
            check(r["crc_ok"] == "1" and r["counter_ok"] == "1", "%s: %s at %s fails a check" % (name, r["message"],
                                                                                              r["t_s"]))
            if r["signal"] == "CRC":  # the first signal of every frame: a new frame starts
                seen[(r["t_s"], r["message"])] += 1
            key = (r["t_s"], r["message"], seen[(r["t_s"], r["message"])])
            frames.setdefault(key, {})[r["signal"]] = r["value"]
    return trace, summary, frames


def step_of(t_s, trace):
    k = round(float(t_s) / 1e-3)
    check(0 <= k < len(trace), "a frame at %s s outside the run" % t_s)
    return min(max(k, 0), len(trace) - 1)


def check_commands(name, trace, summary, frames):
    fw = summary["can"]["firmware"]
    cmd = collections.Counter()
    keep = collections.Counter()
    for (t, msg, _), sig in frames.items():
        if msg not in ACT:
            continue
        i = ACT.index(msg)
        k = step_of(t, trace)
        held = float(trace[k][DELTA[i]])
        check(abs(float(sig["Deflection"]) - held) <= 5e-6 + 1e-12,
              "%s: %s at %s s carries %s rad, the node then holds %r" % (name, msg, t, sig["Deflection"], held))
        if sig["Keepalive"] == "1":
            keep[i] += 1
        else:
            cmd[i] += 1
            check(trace[k]["event"] == "1", "%s: %s at %s s without the keepalive flag at a step without an event"
                  % (name, msg, t))
    check([cmd[i] for i in range(5)] == fw["command_frames_by_actuator"],
          "%s: command frames in the log %s, summary %s" % (name, [cmd[i] for i in range(5)],
                                                           fw["command_frames_by_actuator"]))
    counts["command frames"] += sum(cmd.values()) + sum(keep.values())
    check([keep[i] for i in range(5)] == fw["keepalive_frames_by_actuator"],
          "%s: keepalive frames in the log %s, summary %s" % (name, [keep[i] for i in range(5)],
                                                             fw["keepalive_frames_by_actuator"]))
    return sum(keep.values())


with tempfile.TemporaryDirectory() as work:
    # 1. Ideal sensors: the sensor frames against the state.
    trace, summary, frames = run_and_decode(work, "ideal", ["--duration", "1"])
    check_commands("ideal", trace, summary, frames)
    half = {"Phi": 5e-6, "Theta": 5e-6, "Psi": 5e-6, "P": 5e-4, "Q": 5e-4, "R": 5e-4}
    column = {"Phi": "phi", "Theta": "theta", "Psi": "psi", "P": "p", "Q": "q", "R": "r"}
    n_sensor = collections.Counter()
    n_status = 0
    for (t, msg, _), sig in frames.items():
        if msg.startswith("SENS_"):
            n_sensor[msg] += 1
            k = step_of(t, trace)
            counts["sensor frames"] += 1
            for s, c in column.items():
                if s in sig:
                    check(abs(float(sig[s]) - float(trace[k][c])) <= half[s] + 1e-12,
                          "ideal: %s %s at %s s is %s, the state %s" % (msg, s, t, sig[s], trace[k][c]))
        elif msg == "FC_STATUS":
            n_status += 1
            check(sig["NodeMode"] == "normal", "ideal: FC_STATUS at %s s in mode %s" % (t, sig["NodeMode"]))
    steps = len(trace)
    check(n_sensor == {"SENS_ATTITUDE": steps, "SENS_RATES": steps, "SENS_PSI_VELOCITY": steps},
          "ideal: sensor frames %s for %d steps" % (dict(n_sensor), steps))
    check(n_status == summary["can"]["status_frames"], "ideal: %d FC_STATUS frames in the log, summary %s"
          % (n_status, summary["can"]["status_frames"]))
    # 2. The mems sensor with the minimum interval: keepalives too.
    trace, summary, frames = run_and_decode(work, "mems", ["--duration", "3", "--set", "sensor.preset=mems", "--set",
                                                          "trigger.min_interval_s=0.01"])
    keepalives = check_commands("mems", trace, summary, frames)
    check(keepalives > 0, "mems: no keepalive in the log (the case is meant to have some)")
    # 3. Bad input.
    p = subprocess.run(["/usr/bin/python3", decoder, os.path.join(work, "none.log")], capture_output=True, text=True)
    check(p.returncode == 2 and "none.log" in p.stderr, "a missing log: exit %d, %r" % (p.returncode, p.stderr))
    good = os.path.join(work, "ideal", "candump.log")
    p = subprocess.run(["/usr/bin/python3", decoder, good, "--out", os.path.join(work, "no", "such", "x.csv")],
                       capture_output=True, text=True)
    check(p.returncode == 2 and "--out" in p.stderr, "an unwritable --out: exit %d, %r" % (p.returncode, p.stderr))
    empty = os.path.join(work, "empty.log")
    open(empty, "w").close()
    p = subprocess.run(["/usr/bin/python3", decoder, empty, "--out", os.path.join(work, "e.csv")], capture_output=True,
                       text=True)
    check(p.returncode == 1 and "no frame" in p.stderr, "an empty log: exit %d, %r" % (p.returncode, p.stderr))
    with open(good) as f:
        first = f.readline()
    cut = os.path.join(work, "cut.log")
    with open(cut, "w") as f:  # the first frame with its last byte cut off, then the rest as it was
        f.write(first.rstrip()[:-2] + "\n")
        f.write(open(good).read().split("\n", 1)[1])
    p = subprocess.run(["/usr/bin/python3", decoder, cut, "--out", os.path.join(work, "c.csv")], capture_output=True,
                       text=True)
    check(p.returncode == 1 and "another length or format 1" in p.stderr,
          "a frame one byte short: exit %d, %r" % (p.returncode, p.stderr))
    p = subprocess.run([svsim, "run", "--candump", "--out-dir", os.path.join(work, "x"), "--duration", "0.01"],
                       capture_output=True, text=True)
    check(p.returncode == 2 and "--candump" in p.stderr and not os.path.exists(os.path.join(work, "x")),
          "--candump without --codec: exit %d, %r" % (p.returncode, p.stderr))

if failures:
    for f in failures[:20]:
        print("FAIL:", f)
    print("%d failures" % len(failures))
    sys.exit(1)
print("candump_decode: %d command and %d sensor frames of the in-process bus's logs decode through canmatrix to the "
      "trace's commands and state" % (counts["command frames"], counts["sensor frames"]))
