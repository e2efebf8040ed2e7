#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# svsim sweep from the command line, as a user drives it:
#  1. a campaign killed (SIGTERM) partway and restarted with --resume ends with exactly the rows of an
#     uninterrupted one;
#  2. the rerun command of a row, run alone, reproduces that row's figures;
#  3. a bad option is refused with exit 2 before any output file exists.
# Usage: sweep_cli_test.sh SVSIM
set -euo pipefail
svsim=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
args=(sweep --scenario pitch-sine --profile flyable --actuator servo --duration 2 --mc 24 --seed 3
      --dist 'plant.scale.mass_kg=uniform(0.8,1.2)' --dist 'init.dtheta_rad=uniform(-0.2,0.2)' --quiet)

"$svsim" "${args[@]}" --out whole.csv --jobs 2 >/dev/null

# 1. kill partway: wait until some rows are written, then SIGTERM; resume.
"$svsim" "${args[@]}" --out cut.csv --jobs 1 >/dev/null 2>&1 &
pid=$!
for _ in $(seq 1 400); do
  [[ -f cut.csv && $(wc -l <cut.csv) -ge 4 ]] && break
  sleep 0.01
done
kill -TERM "$pid" 2>/dev/null || true
wait "$pid" && status=0 || status=$?
rows_before=$(($(wc -l <cut.csv) - 1))
echo "killed with $rows_before of 24 rows written (exit $status)"
"$svsim" "${args[@]}" --out cut.csv --resume --jobs 2 >resume.out
grep -q "already done" resume.out || [[ $rows_before -eq 24 ]] || { echo "FAIL: resume redid everything"; cat resume.out; exit 1; }
cmp whole.csv cut.csv || { echo "FAIL: resumed campaign differs from the uninterrupted one"; exit 1; }

# 2. a row's rerun command reproduces it.
/usr/bin/python3 - "$svsim" <<'PY'
import csv, json, math, shlex, subprocess, sys
svsim = sys.argv[1]
rows = list(csv.DictReader(open("whole.csv")))
assert len(rows) == 24, len(rows)
for row in (rows[5], rows[17]):
    cmd = shlex.split(row["rerun"].replace(" OUT", " rerun" + row["index"]))
    assert cmd[0] == "svsim"
    subprocess.run([svsim] + cmd[1:] + ["--quiet"], check=True, stdout=subprocess.DEVNULL)
    s = json.load(open("rerun%s/summary.json" % row["index"]))
    for axis, name in enumerate(("phi", "theta", "psi")):
        got = s["rms_error_after_1s"][axis] * 180.0 / math.pi  # the row converts as rad * 180 / pi
        want = float(row["rms_%s_deg" % name])
        assert got == want, (row["index"], name, got, want)
    assert s["trigger_ratio"] == float(row["trigger_ratio"]), (s["trigger_ratio"], row["trigger_ratio"])
print("rerun commands reproduce their rows")
PY

# 3. refused before output.
for bad in "--grid nosuch.key=1,2" "--grid trigger.a_et=0.1,7" "--dist trigger.a_et=uniform(1,0) --mc 2" \
           "--shard 3/2" "--mc 5"; do
  set +e
  # shellcheck disable=SC2086
  "$svsim" sweep --scenario pitch-sine --duration 1 $bad --out refused.csv >/dev/null 2>err.txt
  rc=$?
  set -e
  [[ $rc -eq 2 ]] || { echo "FAIL: '$bad' exit $rc, want 2"; cat err.txt; exit 1; }
  [[ ! -e refused.csv ]] || { echo "FAIL: '$bad' created its output"; exit 1; }
done
echo "sweep CLI: resume, rerun and refusals OK"
