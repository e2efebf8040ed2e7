#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Runs one libFuzzer target for a bounded time from its seed corpus and reports executions and findings.
# Usage: tests/fuzz/run_target.sh FUZZ_BINARY SECONDS WORK_DIR
#   FUZZ_BINARY  .../fuzz_NAME (the fuzz preset); its seeds are tests/fuzz/corpus/NAME, its dictionary
#                tests/fuzz/dict/NAME.dict when there is one
#   WORK_DIR     WORK_DIR/NAME/ holds the corpus the runs grow (kept from run to run), the artifacts of this
#                run (the input of a finding: crash-*, leak-*, timeout-*, oom-*) and its log
# Prints "fuzz NAME: N executions in S s (E exec/s), corpus C inputs, F findings"; exits 1 on a finding: a
# sanitizer report (ASan, UBSan; no recovery), a broken invariant (the harness aborts), a timeout (30 s for
# one input), running out of memory (2 GB) or a leak. libFuzzer stops at its first finding.
# scripts/fuzz.sh and the fuzz preset's ctest tests call it; the libFuzzer options are set here only.
set -uo pipefail
if [ $# -ne 3 ]; then echo "usage: $0 FUZZ_BINARY SECONDS WORK_DIR" >&2; exit 2; fi
bin=$1 seconds=$2 work=$3
here=$(cd "$(dirname "$0")" && pwd)
name=$(basename "$bin")
name=${name#fuzz_}
seeds=$here/corpus/$name
dir=$work/$name
[ -x "$bin" ] || { echo "fuzz $name: no binary $bin (build the fuzz preset)" >&2; exit 2; }
[ -d "$seeds" ] || { echo "fuzz $name: no seed corpus $seeds" >&2; exit 2; }
mkdir -p "$dir/corpus"
rm -rf "$dir/artifacts"
mkdir -p "$dir/artifacts"
case $name in
  codec | nodes) max_len=1024 ;;
  *) max_len=4096 ;;
esac
opts=(-max_total_time="$seconds" -timeout=30 -rss_limit_mb=2048 -max_len="$max_len" -print_final_stats=1
  -artifact_prefix="$dir/artifacts/")
if [ -f "$here/dict/$name.dict" ]; then opts+=(-dict="$here/dict/$name.dict"); fi
sym=$(command -v llvm-symbolizer-14 || command -v llvm-symbolizer || true)
if [ -n "$sym" ]; then export ASAN_SYMBOLIZER_PATH=$sym; fi
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
start=$(date +%s.%N)
"$bin" "${opts[@]}" "$dir/corpus" "$seeds" >"$dir/log" 2>&1
rc=$?
end=$(date +%s.%N)
execs=$(grep -a '^stat::number_of_executed_units:' "$dir/log" | tail -1 | awk '{print $2}')
if [ -z "$execs" ]; then
  execs=$(grep -aoE '^#[0-9]+' "$dir/log" | tail -1 | tr -d '#')
fi
execs=${execs:-0}
elapsed=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.0f", b - a }')
rate=$(awk -v n="$execs" -v t="$elapsed" 'BEGIN { printf("%.0f", (t > 0 ? n / t : 0)) }')
corpus=$(find "$dir/corpus" -type f | wc -l)
findings=$(find "$dir/artifacts" -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) | wc -l)
if [ "$rc" -ne 0 ] && [ "$findings" -eq 0 ]; then findings=1; fi
echo "fuzz $name: $execs executions in $elapsed s ($rate exec/s), corpus $corpus inputs, $findings findings"
if [ "$findings" -ne 0 ]; then
  echo "fuzz $name: FINDING (libFuzzer exit $rc); log $dir/log, input(s):" >&2
  find "$dir/artifacts" -type f >&2
  echo "--- last lines of the log:" >&2
  tail -n 80 "$dir/log" >&2
  exit 1
fi
exit 0
