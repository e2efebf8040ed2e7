#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""hal/can/svfc.dbc through another project's parser: Debian's python3-canmatrix loads every signal the file
declares (counted here from the SG_ lines themselves) and decodes hand-encoded frames to their physical values.
The frames' bytes are the golden ones of tests/hal/codec_golden_test.cpp, derived there by hand (each byte and
CRC written out next to it); the FC_STATUS frame is built here by hand from docs/model.md 5.2's mode bits.

    /usr/bin/python3 tests/scripts/dbc_external_test.py hal/can/svfc.dbc
"""
import re
import sys
import warnings
from decimal import Decimal

warnings.filterwarnings("ignore")  # canmatrix 0.9.5's own SyntaxWarnings
import canmatrix.formats  # noqa: E402

path = sys.argv[1]
text = open(path, encoding="ascii").read()
db = canmatrix.formats.loadp_flat(path)
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


# Every message and every signal of the file, none dropped (a factor written in exponent notation is what
# another DBC parser, candied, drops silently: the file writes every factor as a plain decimal).
declared = {}
current = None
for line in text.splitlines():
    m = re.match(r"BO_ (\d+) (\w+):", line)
    if m:
        current = int(m.group(1))
        declared[current] = []
    m = re.match(r"\s+SG_ (\w+) (?:(?:M|m\d+) )?:", line)
    if m:
        declared[current].append(m.group(1))
check(not re.search(r"\(\s*[0-9.]+[eE]", text), "a factor in exponent notation")
loaded = {fr.arbitration_id.id: [s.name for s in fr.signals] for fr in db.frames}
check(set(loaded) == set(declared), f"messages: file {sorted(declared)}, canmatrix {sorted(loaded)}")
for mid, names in declared.items():
    check(sorted(loaded.get(mid, [])) == sorted(names), f"message {mid:#x}: file {names}, canmatrix {loaded.get(mid)}")
n_signals = sum(len(v) for v in declared.values())
# Every signed signal's "not available" raw value, -2^(width-1), is a value description "SNA" (VAL_ keys are raw
# values; canmatrix keeps them as written).
n_sna = 0
for fr in db.frames:
    for sg in fr.signals:
        if sg.is_signed:
            n_sna += 1
            check(sg.values == {-(1 << (sg.size - 1)): "SNA"},
                  f"{fr.name}.{sg.name}: value descriptions {sg.values}, expected SNA at {-(1 << (sg.size - 1))}")
check(n_sna == len(re.findall(r'"SNA"', text)), f"{n_sna} signed signals, {len(re.findall(chr(34) + 'SNA', text))} SNA")


def decode(mid, data):
    fr = next(f for f in db.frames if f.arbitration_id.id == mid)
    return fr.decode(bytearray(data))


def expect(mid, data, want):
    got = decode(mid, data)
    for name, value in want.items():
        v = got[name]
        actual = v.named_value if isinstance(value, str) else v.phys_value
        check(actual == (value if isinstance(value, str) else Decimal(str(value))),
              f"{mid:#x} {name}: {actual}, expected {value}")


# ACT_CMD_FIN3, 0.25 rad, counter 7 (CodecGolden.ActuatorCommands).
expect(0x0A3, [0x6F, 0x07, 0xA8, 0x61, 0x00], {"Deflection": 0.25, "AliveCounter": 7, "Keepalive": 0})
# ACT_CMD_CAV keepalive, -1.5 rad, counter 15.
expect(0x0A0, [0x68, 0x1F, 0x10, 0xB6, 0xFD], {"Deflection": -1.5, "AliveCounter": 15, "Keepalive": 1})
# ACT_CRV_FIN2: age 3, u0 0.25 rad, -0.015 rad at T/2, +0.04 rad at T on the fine grid, counter 5
# (CodecGolden.ActuatorCurves): the multiplexer FinePoints = 1 selects DeltaMidFine and DeltaEndFine.
expect(0x0AA, [0xDB, 0x25, 0x03, 0x6A, 0x18, 0xD4, 0x06, 0x32],
       {"Age": 3, "Deflection": 0.25, "FinePoints": 1, "DeltaMidFine": -0.015, "DeltaEndFine": 0.04,
        "AliveCounter": 5, "Keepalive": 0})
check("DeltaMid" not in decode(0x0AA, [0xDB, 0x25, 0x03, 0x6A, 0x18, 0xD4, 0x06, 0x32]),
      "the coarse DeltaMid decoded from a fine-grid frame")
# ACT_CRV_FIN1 on the coarse grid: age 0, u0 0.1 rad, -0.06 rad at T/2, +0.2 rad at T, counter 0.
expect(0x0A9, [0xFC, 0x00, 0x00, 0xC4, 0x09, 0xD4, 0x86, 0x3E],
       {"Age": 0, "Deflection": 0.1, "FinePoints": 0, "DeltaMid": -0.06, "DeltaEnd": 0.2, "AliveCounter": 0})
# ACT_FB_FIN2, -0.4363 rad at its travel stop, counter 5 (CodecGolden.ActuatorFeedback).
expect(0x0B2, [0x30, 0x15, 0x92, 0x55, 0xFF], {"Deflection": -0.4363, "AliveCounter": 5, "AtTravel": 1})
# FC_STATUS: status 41 (spoofed), mode 0x29 = trigger enabled (bit 0) | degraded (1 << 3) | intrusion (bit 5),
# events 0x1234, rejected 7.
expect(0x1F0, [0x00, 0x00, 41, 0x29, 0x34, 0x12, 0x07, 0x00],
       {"Status": "spoofed", "TriggerEnabled": 1, "SampleStale": 0, "CommandHeld": 0, "NodeMode": "degraded",
        "Intrusion": 1, "Events": 4660, "RxRejected": 7})

if failures:
    for f in failures:
        print("FAIL:", f)
    sys.exit(1)
print(f"canmatrix loads all {len(declared)} messages and {n_signals} signals of {path} ({n_sna} with their SNA value) "
      "and decodes the golden frames")
