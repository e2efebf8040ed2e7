#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# svfc_frame_campaign against rates derived by hand (docs/reliability.md, "Foreign frames"):
#  - random frames (any ID, DLC 0-8): a frame must hit one of 13 IDs (of 2048), its exact DLC (1 of 9), the
#    CRC-8 (1 of 256) and the counter (1 of 16): about 1e-8 per frame, so none of 200 000 gets in;
#  - CRC-valid forgeries on the firmware's IDs: counter 1/16 x reserved flag bits zero 1/8 x the value checks
#    (angles within pi: 0.36 attitude, 1 rates, 0.60 psi) on the 3 sensor IDs, counter 1/16 x flags 1/4 x
#    within 1.1 x travel (5.7e-3) on the 5 report IDs: (3 x 5.1e-3 + 5 x 8.9e-5) / 8 = 1.97e-3 per frame;
#    with about 123 000 such frames (8 of 13 IDs) that is 242 +- 16: the test wants 1.4e-3 .. 2.6e-3.
# With --auth (hal/can/secured.hpp) no foreign frame of any class is accepted: a 24-bit MAC lets one in
# 2^24 through at most (about 0.012 expected in the 200 000 x 4 frames here), a replay never (freshness);
# and the genuine exchange is untouched: 200 000 frames at 10 per step are 20 000 steps, each with its
# sample taken, and no genuine frame is rejected afterwards.
# Usage: frame_campaign_test.sh SVFC_FRAME_CAMPAIGN
set -euo pipefail
out=$("$1" --frames 200000 --seed 7)
echo "$out"
row() { echo "$out" | grep "^| $1:"; }
field() { echo "$1" | awk -F'|' -v n="$2" '{gsub(/^ +| +$/, "", $n); print $n}'; }
r=$(row random); c=$(row crc-valid)
[ "$(field "$r" 5 | cut -d' ' -f1)" = 0 ] || { echo "FAIL: a random frame was accepted by the firmware"; exit 1; }
[ "$(field "$r" 7 | cut -d' ' -f1)" = 0 ] || { echo "FAIL: a random frame was accepted by an actuator node"; exit 1; }
n=$(field "$c" 4); a=$(field "$c" 5 | cut -d' ' -f1)
awk -v a="$a" -v n="$n" 'BEGIN { r = a / n; printf "crc-valid rate at the firmware %.3g (hand: 1.97e-3)\n", r;
  exit !(r >= 1.4e-3 && r <= 2.6e-3) }' || { echo "FAIL: CRC-valid acceptance rate off the hand estimate"; exit 1; }
out=$("$1" --frames 200000 --seed 7 --auth)
echo "$out"
for k in random on-id crc-valid replay; do
  r=$(row $k)
  [ "$(field "$r" 5 | cut -d' ' -f1)" = 0 ] || { echo "FAIL: auth on, a $k frame was accepted by the firmware"; exit 1; }
  [ "$(field "$r" 7 | cut -d' ' -f1)" = 0 ] || { echo "FAIL: auth on, a $k frame was accepted by a node"; exit 1; }
  [ "$(field "$r" 8)" = "0 / 0" ] || { echo "FAIL: auth on, $k frames disturbed the genuine exchange"; exit 1; }
  [ "$(field "$r" 9 | cut -d' ' -f1)" = 20000 ] || { echo "FAIL: auth on, not every genuine sample was taken ($k)"; exit 1; }
done
echo "frame campaign: rates as derived; with authentication none accepted"
