#!/usr/bin/env bash
# The main job: the paper's scenarios (Sec. 4.1 and 4.2), with and without the event trigger, printing the
# traffic and accuracy summary. Outputs go to out/<scenario>[-no-trigger]/ (trace.csv, summary.json).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh host
cmake --preset host-release >/dev/null
cmake --build --preset host-release -j "$(nproc)" --target svsim
svsim=build/host-release/sim_host/svsim
for scenario in paper-4.1 paper-4.2-case1 paper-4.2-case2; do
  for mode in trigger no-trigger; do
    dir=out/$scenario; flags=()
    if [ "$mode" = no-trigger ]; then dir=$dir-no-trigger; flags=(--no-trigger); fi
    echo "=== $scenario ($mode)"
    "$svsim" run --scenario "$scenario" "${flags[@]}" --out-dir "$dir" "$@"
  done
done
