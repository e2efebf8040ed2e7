#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# tools/campaign_report.py on a small real campaign: the counts it prints are the file's, the percentiles are
# numpy's of the file's column, the worst runs carry their rerun commands, the PNG is written, and a bad
# option exits 2 before any output.
# Usage: campaign_report_test.sh SVSIM
set -euo pipefail
svsim=$(realpath "$1")
repo=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
"$svsim" sweep --scenario pitch-sine --profile flyable --actuator servo --duration 2 --mc 16 --seed 5 \
  --dist 'plant.scale.cavitation_number=uniform(0.9,1.3)' --dist 'init.dtheta_rad=uniform(-0.3,0.3)' \
  --jobs 2 --quiet --out c.csv >/dev/null
/usr/bin/python3 "$repo/tools/campaign_report.py" c.csv --out-dir img --title "report test" >report.md
[[ -s img/c.png ]] || { echo "FAIL: no PNG"; exit 1; }
/usr/bin/python3 - <<'PY'
import csv, re
import numpy as np
rows = list(csv.DictReader(open("c.csv")))
text = open("report.md").read()
n = len(rows)
conv = sum(r["converged"] == "1" for r in rows)
div = sum(r["status"] == "diverged" for r in rows)
line = "| %d | %d (%.2f %%) |" % (n, conv, 100.0 * conv / n)
assert line in text, (line, text[:400])
assert re.search(r"\| %d \| %d \| %d \|\n" % (sum(r["status"] == "ok" and r["converged"] != "1" for r in rows), div,
                 sum(r["status"] == "invalid" for r in rows)), text), text[:600]
tr = np.array([float(r["trigger_ratio"]) for r in rows if r["status"] == "ok"])
p50 = np.percentile(tr, 50)
row = [l for l in text.splitlines() if l.startswith("| trigger_ratio |")][0]
assert ("%.4g" % p50) in row.split("|")[2], (row, p50)
assert text.count("svsim run --scenario pitch-sine") == 5, "five worst runs with their rerun commands"
print("campaign report: %d runs, %d converged, %d diverged, figures match the file" % (n, conv, div))
PY
set +e
/usr/bin/python3 "$repo/tools/campaign_report.py" c.csv --no-such-option --out-dir refused >/dev/null 2>err.txt
rc=$?
set -e
if [[ $rc -ne 2 ]] || ! grep -q -- "--no-such-option" err.txt || [[ -e refused ]]; then
  echo "FAIL: bad option: exit $rc"; cat err.txt; exit 1
fi
echo "campaign report OK"
