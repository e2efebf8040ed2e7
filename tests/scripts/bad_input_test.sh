#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Ordinary mistakes, as a careless user makes them: each case must end at once (within 20 s, never hang)
# with exit 2, a message that names the option or key the user wrote, and no output created. Prints one row
# per case; fails if any case does not hold. None needs vcan: svsim hil refuses these before it opens the bus.
# Usage: bad_input_test.sh SVSIM SVFC
set -uo pipefail
svsim=$(realpath "$1")
svfc=$(realpath "$2")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
mkfifo fifo
mkdir adir
touch afile
failed=0
n=0
printf '%-62s | %-4s | %s\n' "case" "exit" "message"

# check NAME WORD [ARGS...]: runs ARGS; expects exit 2, WORD in the message, and no out/ created.
check() {
  local name=$1 word=$2
  shift 2
  rm -rf out
  local rc msg
  msg=$(timeout 20 "$@" 2>&1 </dev/null)
  rc=$?
  msg=$(printf '%s' "$msg" | tr '\n' ' ' | cut -c1-150)
  n=$((n + 1))
  local ok=1
  [[ $rc -eq 2 ]] || ok=0
  [[ $msg == *"$word"* ]] || ok=0
  [[ ! -e out ]] || ok=0
  printf '%-62s | %-4s | %s\n' "$name" "$rc" "$msg"
  if [[ $ok -eq 0 ]]; then
    echo "  FAIL: expected exit 2, '$word' in the message and no out/" >&2
    failed=$((failed + 1))
  fi
}

run=("$svsim" run --out-dir out --duration 0.01 --quiet)
check "a hexadecimal number (--duration 0x10)" "--duration" "${run[@]}" --duration 0x10
check "a number with a leading blank (--duration ' 1')" "--duration" "${run[@]}" --duration " 1"
check "inf as a number (--plant-dt inf)" "--plant-dt" "${run[@]}" --plant-dt inf
check "a control period of 1e-300 s (--dt)" "--dt" "${run[@]}" --dt 1e-300
check "a control period of 1e10 s (--set controller.dt_s)" "controller.dt_s" "${run[@]}" --set controller.dt_s=1e10
check "--out-dir is a file" "--out-dir" "$svsim" run --out-dir afile --duration 0.01 --quiet
check "--out-dir under a file" "--out-dir" "$svsim" run --out-dir afile/x --duration 0.01 --quiet
check "--config names a FIFO" "fifo" "${run[@]}" --config fifo
check "--config names a directory" "adir" "${run[@]}" --config adir
check "--scenario names a FIFO" "fifo" "${run[@]}" --scenario ./fifo
check "an element beyond a list key (--set controller.p[3]=1)" "controller.p[3]" "${run[@]}" --set "controller.p[3]=1"
check "a hexadecimal key value (--set controller.chi2=0x10)" "controller.chi2" "${run[@]}" --set controller.chi2=0x10
check "a negative coasting time (--set node.coast_ms=-1)" "node.coast_ms" "${run[@]}" --set node.coast_ms=-1
check "a coasting time of 2^31 periods and more (--set node.coast_ms=3e9)" "node.coast_ms" "${run[@]}" \
    --set node.coast_ms=3e9
check "a re-entry faster than half the control rate (--set controller.reentry_rad_s=600)" "controller.reentry_rad_s" \
    "${run[@]}" --set controller.reentry_rad_s=600
check "--candump without --codec" "--candump" "${run[@]}" --candump
check "the first-order hold over the codec (--codec --set trigger.hold=first)" "trigger.hold" \
    "${run[@]}" --profile flyable --codec --set trigger.hold=first
check "the predicted hold with a travel beyond ACT_CRV's field (--codec)" "limits.travel_rad" \
    "${run[@]}" --profile flyable --codec --set trigger.hold=predicted --set limits.travel_rad=0.7
check "a predicted hold's span of 0 s (--set trigger.hold_span_s=0)" "trigger.hold_span_s" \
    "${run[@]}" --profile flyable --set trigger.hold=predicted --set trigger.hold_span_s=0
check "svfc with the predicted hold over 63 periods (--set trigger.hold_span_s=0.1)" "trigger.hold_span_s" \
    "$svfc" --mode realtime --set allocation.mode=constrained --set trigger.space=effect --set trigger.hold=predicted \
    --set limits.travel_rad=0.4 --set trigger.hold_span_s=0.1
check "node.actuator_fault_ms=50 with the exact allocation" "node.actuator_fault_ms" \
    "${run[@]}" --set node.actuator_fault_ms=50
check "a negative node.actuator_fault_ms" "node.actuator_fault_ms" "${run[@]}" \
    --profile flyable --set node.actuator_fault_ms=-1
check "node.actuator_fault_rad=0" "node.actuator_fault_rad" "${run[@]}" \
    --profile flyable --set node.actuator_fault_rad=0

hil=("$svsim" hil --out-dir out --duration 0.01 --quiet)
check "a negative seed (--fault-seed -1)" "--fault-seed" "${hil[@]}" --fault-seed -1
check "a bit rate of 1e-300 bit/s (--bitrate)" "--bitrate" "${hil[@]}" --bitrate 1e-300
check "a peer timeout of 100000 s (--peer-timeout)" "--peer-timeout" "${hil[@]}" --peer-timeout 100000
check "a grace time of 100 s (--grace)" "--grace" "${hil[@]}" --grace 100
check "a grace time beyond the peer timeout" "--grace" "${hil[@]}" --grace 20 --peer-timeout 10
check "--fault stuck:node=5 (there is no actuator 5)" "node" "${hil[@]}" --fault stuck:node=5,at=1
check "--fault stuck:pos=middle" "pos" "${hil[@]}" --fault stuck:node=1,pos=middle
check "--fault stuck:node=1.5" "node" "${hil[@]}" --fault stuck:node=1.5
check "--firmware names no file" "--firmware" "${hil[@]}" --firmware ./no-such-svfc
check "--firmware names a FIFO" "--firmware" "${hil[@]}" --firmware fifo
check "--firmware names a directory" "--firmware" "${hil[@]}" --firmware adir
check "--firmware-emulator names no program" "--firmware-emulator" "${hil[@]}" --firmware "$svfc" \
    --firmware-emulator "no-such-qemu -L /x"
check "--firmware-emulator without --firmware" "--firmware-emulator" "${hil[@]}" \
    --firmware-emulator "qemu-aarch64-static"
check "--firmware-emulator of blanks only" "--firmware-emulator" "${hil[@]}" --firmware "$svfc" \
    --firmware-emulator "  "
check "--target tablet" "--target" "${hil[@]}" --target tablet
check "--target m7 without --firmware" "--target m7" "${hil[@]}" --target m7 --scalar float
check "--target m7 with an image that is not there" "--firmware" "${hil[@]}" --target m7 --firmware nosuch.elf \
    --scalar float
check "--target m7 in double (the image computes in float)" "--scalar" "${hil[@]}" --target m7 --firmware afile
check "--target m7 in realtime" "--timing" "${hil[@]}" --target m7 --firmware afile --scalar float --timing realtime
check "--target m7 with the flyable profile (the image carries the default configuration)" "--target m7" \
    "${hil[@]}" --target m7 --firmware afile --scalar float --profile flyable
check "svsim hil with the first-order hold (--set trigger.hold=first)" "trigger.hold" "${hil[@]}" \
    --profile flyable --set trigger.hold=first
# The firmware's epoch file missing, or one svfc would refuse: svsim refuses it before starting svfc (not a dead
# peer later) and before it advances its own svsim.epoch.
keys="$work/keys"
head -c 16 /dev/urandom > bus.key.tmp && mkdir -m 700 "$keys" && mv bus.key.tmp "$keys/bus.key" && chmod 600 "$keys/bus.key"
printf 7 > "$keys/svsim.epoch" && chmod 600 "$keys/svsim.epoch"
check "svfc.epoch missing from --auth-epoch-dir" "svfc.epoch" "${hil[@]}" --auth-key "$keys/bus.key" \
    --auth-epoch-dir "$keys"
printf 'x' > "$keys/svfc.epoch" && chmod 600 "$keys/svfc.epoch"
check "svfc.epoch that holds no number" "svfc.epoch" "${hil[@]}" --auth-key "$keys/bus.key" --auth-epoch-dir "$keys"
if [[ $(cat "$keys/svsim.epoch") != 7 ]]; then
  echo "  FAIL: a refused svfc.epoch advanced svsim.epoch to $(cat "$keys/svsim.epoch")" >&2
  failed=$((failed + 1))
fi

sweep=("$svsim" sweep --duration 0.05 --quiet)
check "100000 worker threads (--jobs)" "--jobs" "${sweep[@]}" --jobs 100000 --out c.csv
check "a negative campaign seed (--seed -1)" "--seed" "${sweep[@]}" --seed -1 --out c.csv
check "the same key twice in --grid" "controller.chi2" "${sweep[@]}" --grid controller.chi2=100,200 \
  --grid controller.chi2=300 --out c.csv
check "a key and its element in one --grid" "controller.chi2" "${sweep[@]}" --grid controller.chi2=100,200 \
  --grid "controller.chi2[1]=300" --out c.csv
[[ ! -e c.csv ]] || { echo "  FAIL: a refused campaign wrote c.csv" >&2; failed=$((failed + 1)); }
"${sweep[@]}" --grid controller.chi2=100,200 --seed 1 --out done.csv --jobs 1 >/dev/null 2>&1 ||
  { echo "  FAIL: the reference campaign did not run" >&2; failed=$((failed + 1)); }
cp done.csv before.csv
check "--resume with another --seed" "--resume" "${sweep[@]}" --grid controller.chi2=100,200 --seed 2 --out done.csv \
  --resume --jobs 1
check "--resume with another --duration" "--resume" "$svsim" sweep --duration 0.06 --quiet \
  --grid controller.chi2=100,200 --seed 1 --out done.csv --resume --jobs 1
cmp -s before.csv done.csv || { echo "  FAIL: a refused --resume changed the campaign file" >&2; failed=$((failed + 1)); }

check "svfc: a control period of 1e10 s" "controller.dt_s" "$svfc" --mode realtime --set controller.dt_s=1e10
check "svfc: --report into a folder that does not exist" "--report" "$svfc" --mode realtime --report nodir/r.json
check "svfc: --config names a FIFO" "fifo" "$svfc" --mode realtime --config fifo
check "svfc: a negative step count (--steps -1)" "--steps" "$svfc" --mode realtime --steps -1
check "svfc: a hexadecimal number (--grace 0x1)" "--grace" "$svfc" --mode realtime --grace 0x1
check "svfc: a peer timeout of 100000 s" "--peer-timeout" "$svfc" --mode realtime --peer-timeout 100000
check "svfc: --can-rx-options sometimes" "--can-rx-options" "$svfc" --mode realtime --can-rx-options sometimes

echo "$n bad-input cases, $failed failures"
[[ $failed -eq 0 ]]
