#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""A candump log back to physical values, through the DBC and another project's parser (Debian's
python3-canmatrix), with the protocol's end-to-end checks.

Usage:
  /usr/bin/python3 tools/candump_decode.py LOG [--dbc hal/can/svfc.dbc] [--out values.csv]

LOG is a candump -l file: `svsim hil` writes DIR/candump.log, `svsim run --codec --candump` the same frames
from the in-process bus. Every frame whose ID the DBC describes is decoded by canmatrix; its CRC-8 (SAE J1850
over the data ID and bytes 1..len-1, docs/model.md 5) and its alive counter (+1 per frame per ID) are checked
here. The CSV has one row per signal:

  t_s,id,message,signal,value,unit,crc_ok,counter_ok

t_s is the log's timestamp in s, id hexadecimal, value the physical value (a named value for the DBC's value
tables), crc_ok and counter_ok 1 or 0 (the counter of an ID's first frame counts as ok). Frames the DBC does
not describe (the authenticated layouts, the 29-bit sync frames, a stranger's IDs) are counted per ID on
stderr and not written, as are remote requests; a frame on a described ID in another length or format (classic
or CAN FD) is a failure. A progress line (frames done, rate, time left) goes to stderr. Exit 0 when frames
were decoded and every one passed both checks, 1 when one did not or none was decoded, 2 on a bad argument,
an unreadable file or a DBC without messages.
Only /usr/bin/python3 with Debian's python3-canmatrix.
"""
import argparse
import csv
import logging
import os
import re
import sys
import time
import warnings

LINE = re.compile(r"^\((\d+)\.(\d{6})\)\s+(\S+)\s+([0-9A-Fa-f]{3}|[0-9A-Fa-f]{8})#(#[0-9A-Fa-f])?(R\d*|[0-9A-Fa-f]*)\s*$")


def crc8_j1850(data_id, payload):
    """CRC-8 SAE J1850 (polynomial 0x1D, initial 0xFF, final XOR 0xFF) over the data ID, low byte then high
    byte, and the payload: the protocol's byte 0 (hal/can/include/svfc/hal/can/protocol.hpp)."""
    crc = 0xFF
    for b in [data_id & 0xFF, (data_id >> 8) & 0xFF, *payload]:
        crc ^= b
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def parse_line(text):
    """(t_s, id, extended, fd, rtr, data bytes) of one candump -l line (`ID#DATA`, `ID##FDATA` for CAN FD,
    `ID#R` or `ID#Rn` for a remote request), or None when it is not one."""
    m = LINE.match(text)
    if m is None:
        return None
    payload, rtr = m.group(6), m.group(6).startswith("R")
    if rtr and m.group(5):
        return None  # CAN FD has no remote frames
    if not rtr and len(payload) % 2:
        return None
    t = int(m.group(1)) + int(m.group(2)) * 1e-6
    return t, int(m.group(4), 16), len(m.group(4)) == 8, m.group(5) is not None, rtr, \
        b"" if rtr else bytes.fromhex(payload)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("log")
    ap.add_argument("--dbc", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "hal", "can",
                                                  "svfc.dbc"))
    ap.add_argument("--out", default="-", help="CSV file (default: stdout)")
    a = ap.parse_args()
    for what, path in (("log", a.log), ("--dbc", a.dbc)):
        if not os.path.isfile(path):
            print("candump_decode: %s: '%s' is not a readable file" % (what, path), file=sys.stderr)
            return 2
    warnings.filterwarnings("ignore")  # canmatrix 0.9.5's own SyntaxWarnings
    logging.getLogger("canmatrix").setLevel(logging.ERROR)  # its notes on the formats it cannot read
    import canmatrix.formats

    why = ""
    try:
        db = canmatrix.formats.loadp_flat(a.dbc)
    except Exception as e:  # canmatrix raises what its parser meets
        db, why = None, ": " + str(e)
    frames = {fr.arbitration_id.id: fr for fr in db.frames} if db is not None else {}
    if not frames:
        print("candump_decode: --dbc: '%s' describes no message%s" % (a.dbc, why), file=sys.stderr)
        return 2
    with open(a.log, encoding="ascii", errors="replace") as f:
        lines = f.read().splitlines()
    try:
        out = sys.stdout if a.out == "-" else open(a.out, "w", newline="")
    except OSError as e:
        print("candump_decode: --out: cannot write '%s': %s" % (a.out, e.strerror), file=sys.stderr)
        return 2
    w = csv.writer(out)
    w.writerow(["t_s", "id", "message", "signal", "value", "unit", "crc_ok", "counter_ok"])
    undescribed, unparsed, bad_crc, bad_counter, bad_shape, remote, decoded = {}, 0, 0, 0, 0, 0, 0
    last_counter = {}
    t0, n = time.monotonic(), len(lines)
    for i, text in enumerate(lines):
        p = parse_line(text)
        if p is None:
            unparsed += 1
            continue
        t, fid, extended, fd, rtr, data = p
        if rtr:
            remote += 1  # the protocol sends none: a stranger's
            continue
        fr = None if extended else frames.get(fid)
        if fr is None:
            key = "%X%s" % (fid, " (extended)" if extended else "")
            undescribed[key] = undescribed.get(key, 0) + 1
            continue
        if len(data) != fr.size or fd != bool(getattr(fr, "is_fd", False)):
            bad_shape += 1  # a described ID in another length or format: not this protocol's frame
            continue
        crc_ok = len(data) >= 2 and crc8_j1850(fid, data[1:]) == data[0]
        counter = data[1] & 0x0F if len(data) >= 2 else 0
        counter_ok = fid not in last_counter or counter == (last_counter[fid] + 1) % 16
        last_counter[fid] = counter
        bad_crc += not crc_ok
        bad_counter += not counter_ok
        for name, v in fr.decode(bytearray(data)).items():
            value = v.named_value if v.named_value is not None else v.phys_value
            w.writerow(["%.6f" % t, "%03X" % fid, fr.name, name, value, v.signal.unit or "", int(crc_ok),
                        int(counter_ok)])
        decoded += 1
        if i % 20000 == 0 and i > 0:
            rate = i / (time.monotonic() - t0)
            sys.stderr.write("\rcandump_decode: %d of %d frames, %.0f frames/s, %.0f s left " % (
                i, n, rate, (n - i) / rate))
            sys.stderr.flush()
    if out is not sys.stdout:
        out.close()
    sys.stderr.write("\rcandump_decode: %d frames decoded through %s; CRC failures %d, counter gaps %d, frames of a "
                     "described ID in another length or format %d%s%s%s\n" % (
                         decoded, os.path.basename(a.dbc), bad_crc, bad_counter, bad_shape,
                         "; not in the DBC: " + ", ".join("%s x%d" % kv for kv in sorted(undescribed.items()))
                         if undescribed else "",
                         "; %d remote requests" % remote if remote else "",
                         "; %d lines not candump -l frames" % unparsed if unparsed else ""))
    if decoded == 0:
        print("candump_decode: no frame of %s in %s" % (os.path.basename(a.dbc), a.log), file=sys.stderr)
        return 1
    return 0 if bad_crc == 0 and bad_counter == 0 and bad_shape == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
