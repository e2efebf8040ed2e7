#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The main job: the paper's scenarios with the firmware (svfc) and the simulator (svsim) as two processes
# over SocketCAN vcan0 (lockstep), each with and without the event trigger, printing the bus traffic and
# the accuracy summary. When this kernel has no CAN, scripts/vcan-vm.sh runs it inside Debian's kernel
# under qemu. Outputs: out/hil-<scenario>[-no-trigger]/ (trace.csv, summary.json, candump.log). Last, one
# processor-in-the-loop row: the Cortex-M7 image flies paper-4.1 under qemu-system-arm over Linux's slcan
# driver (out/hil-m7-paper-4.1, docs/pil.md).
# Extra arguments go to every svsim hil call (e.g. --dt 0.0005, --trigger norm). With --spin (both processes
# poll the lockstep channel instead of sleeping: docs/performance.md) the VM gets 2 vCPUs, one per process.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh host
bash scripts/setup.sh cross
cmake --preset host-release >/dev/null
cmake --build --preset host-release -j "$(nproc)" --target svsim svfc
cmake --preset cortex-m7 >/dev/null
cmake --build --preset cortex-m7 -j "$(nproc)" --target svfc_m7_pil >/dev/null
vm=()
for a in "$@"; do [ "$a" = --spin ] && vm=(--cpus 2); done
exec bash scripts/vcan-vm.sh "${vm[@]}" -- bash scripts/hil-paper.sh "$@"
