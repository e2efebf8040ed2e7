#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# A campaign (svsim sweep) on a Slurm cluster: one job array, task K of N runs `svsim sweep --shard K/N` into
# its own shard file, the script waits for the array and merges the shards (svsim merge) into one CSV that is
# row for row the file a single machine would have written.
#
# Usage: scripts/slurm-sweep.sh [OPTIONS] -- SWEEP-ARGS...
#   --shards N          array tasks (shards), default 4
#   --partition P       sbatch --partition (default: the cluster's default partition)
#   --account A         sbatch --account
#   --time T            time limit of each task, sbatch --time format (MM, HH:MM:SS, D-HH), default 1:00:00
#   --cpus-per-task C   CPUs of each task, default 1 (also the task's svsim sweep --jobs)
#   --max-running M     at most M tasks at once (--array=1-N%M)
#   --job-name NAME     default svsim-sweep
#   --sbatch ARG        one more sbatch argument, e.g. --sbatch=--qos=long (repeatable)
#   --svsim PATH        the svsim binary as the compute nodes see it (a shared filesystem), default
#                       build/host-release/sim_host/svsim of this checkout
#   --out-dir DIR       shard files, task logs, the batch script and the merged CSV; must be visible to the
#                       compute nodes (a shared filesystem), default ./slurm-sweep
#   --merged FILE       the merged CSV, default DIR/campaign.csv
#   --poll S            seconds between squeue polls while waiting, default 10
#   --resume            submit only the shards not finished yet; each continues its shard file (svsim sweep
#                       --resume), e.g. after a task ran out of time or a node failed
#   --no-wait           submit and exit; run again with --merge-only (and the same --shards, --out-dir) later
#   --merge-only        submit nothing: check that every shard finished and merge
#   --no-check          skip the check of SWEEP-ARGS on this machine before submitting
# SWEEP-ARGS are svsim sweep's options (--scenario, --profile, --set, --grid, --mc, --dist, --seed, ...);
# the script sets --shard, --out and --jobs itself. Before submitting, the script runs svsim sweep once on
# this machine with --shard 1000000/1000000 (no run for a campaign under 10^6 runs) so that a bad sweep option
# is refused here and not in N tasks. Exit: 0 merged, 1 a task or the merge failed, 2 a bad option (named,
# before any file is written).
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
shards=4 partition="" account="" time_limit="1:00:00" cpus=1 max_running="" job_name="svsim-sweep"
svsim="$repo/build/host-release/sim_host/svsim" out_dir="slurm-sweep" merged="" poll=10
resume=0 wait=1 merge_only=0 check=1
extra_sbatch=()
sweep_args=()

usage() { sed -n '3,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
bad() {
  echo "slurm-sweep: $*" >&2
  exit 2
}
need_value() { [[ $# -ge 2 && -n $2 && $2 != --* ]] || bad "option $1 needs a value"; }
flag() { ((!had_value)) || bad "option $1 takes no value"; }
whole() { [[ $2 =~ ^[1-9][0-9]*$ ]] || bad "option $1: expected a whole number >= 1, got '$2'"; }

while (($#)); do
  opt=$1 val="" had_value=0
  if [[ $opt == --*=* ]]; then
    had_value=1
    val=${opt#*=}
    opt=${opt%%=*}
    set -- "$opt" "$val" "${@:2}"
  fi
  case $opt in
    --) shift; sweep_args=("$@"); break ;;
    -h | --help) flag "$1"; usage; exit 0 ;;
    --shards) need_value "$@"; whole "$1" "$2"; shards=$2; shift 2 ;;
    --partition) need_value "$@"; partition=$2; shift 2 ;;
    --account) need_value "$@"; account=$2; shift 2 ;;
    --time) need_value "$@"
      [[ $2 =~ ^([0-9]+-)?[0-9]+(:[0-9]+){0,2}$|^UNLIMITED$|^INFINITE$ ]] ||
        bad "option --time: expected MM, MM:SS, HH:MM:SS, D-HH[:MM[:SS]] or UNLIMITED, got '$2'"
      time_limit=$2; shift 2 ;;
    --cpus-per-task) need_value "$@"; whole "$1" "$2"; cpus=$2; shift 2 ;;
    --max-running) need_value "$@"; whole "$1" "$2"; max_running=$2; shift 2 ;;
    --job-name) need_value "$@"; job_name=$2; shift 2 ;;
    --sbatch) need_value "$@"; extra_sbatch+=("$2"); shift 2 ;;
    --svsim) need_value "$@"; svsim=$2; shift 2 ;;
    --out-dir) need_value "$@"; out_dir=$2; shift 2 ;;
    --merged) need_value "$@"; merged=$2; shift 2 ;;
    --poll) need_value "$@"; whole "$1" "$2"; poll=$2; shift 2 ;;
    --resume) flag "$1"; resume=1; shift ;;
    --no-wait) flag "$1"; wait=0; shift ;;
    --merge-only) flag "$1"; merge_only=1; shift ;;
    --no-check) flag "$1"; check=0; shift ;;
    *) bad "unknown option '$1' (svsim sweep's options go after --; --help lists these)" ;;
  esac
done
((shards <= 1000000)) || bad "option --shards: at most 1000000"
if ((!merge_only)); then
  ((${#sweep_args[@]})) || bad "no svsim sweep arguments: give them after --"
  for a in "${sweep_args[@]}"; do
    case $a in
      --out | --out=* | --shard | --shard=* | --jobs | --jobs=* | -j | -j* | --resume)
        bad "sweep argument '$a': the script sets --out, --shard, --jobs and --resume itself" ;;
    esac
  done
fi
((!merge_only)) || [[ -d $out_dir ]] || bad "option --out-dir: '$out_dir' is not a directory"
[[ -x $svsim ]] || bad "option --svsim: '$svsim' is not an executable (build it, or give its path on the shared filesystem)"
if ((!merge_only)); then
  for c in sbatch squeue; do
    command -v "$c" >/dev/null || { echo "slurm-sweep: '$c' not found: not a Slurm submit host" >&2; exit 1; }
  done
fi

shard_file() { echo "$out_dir/shard-$1-of-$shards.csv"; }
done_file() { echo "$out_dir/shard-$1-of-$shards.done"; }

# Shards to submit: all of them, or with --resume the ones without their done marker.
todo=()
if ((!merge_only)); then
  for ((k = 1; k <= shards; k++)); do
    if ((resume)); then
      [[ -e $(done_file "$k") ]] || todo+=("$k")
    else
      [[ ! -e $(shard_file "$k") && ! -e $(done_file "$k") ]] ||
        bad "'$(shard_file "$k")' exists: give --resume to continue that campaign, or another --out-dir"
      todo+=("$k")
    fi
  done
fi

# Sweep arguments checked on this machine (a parse error is svsim's exit 2, naming the option).
if ((!merge_only && check && ${#todo[@]})); then
  probe_dir=$(mktemp -d)
  set +e
  "$svsim" sweep "${sweep_args[@]}" --shard 1000000/1000000 --jobs 1 --quiet --out "$probe_dir/probe.csv" \
    >"$probe_dir/out" 2>"$probe_dir/err"
  rc=$?
  set -e
  if ((rc != 0)); then
    sed 's/^/slurm-sweep: /' "$probe_dir/err" >&2
    rm -rf "$probe_dir"
    ((rc == 2)) && bad "svsim sweep refused its arguments (above)"
    echo "slurm-sweep: the check run of svsim sweep failed (exit $rc); --no-check skips it" >&2
    exit 1
  fi
  rm -rf "$probe_dir"
fi

mkdir -p "$out_dir/logs"
out_dir=$(cd "$out_dir" && pwd)
[[ -n $merged ]] || merged="$out_dir/campaign.csv"

if ((!merge_only && ${#todo[@]})); then
  batch="$out_dir/slurm-sweep.sbatch"
  # shellcheck disable=SC2016  # the batch script's own variables, expanded when the task runs
  {
    echo '#!/bin/bash'
    echo '# Written by scripts/slurm-sweep.sh: task K of the array runs shard K.'
    echo 'set -euo pipefail'
    echo 'k=$SLURM_ARRAY_TASK_ID'
    printf 'shards=%q svsim=%q dir=%q resume=%q\n' "$shards" "$svsim" "$out_dir" "$resume"
    printf 'args=('
    printf ' %q' "${sweep_args[@]}"
    printf ' )\n'
    echo 'extra=()'
    echo '[[ $resume == 1 && -e $dir/shard-$k-of-$shards.csv ]] && extra+=(--resume)'
    echo 'echo "shard $k/$shards on $(hostname -s), ${SLURM_CPUS_PER_TASK:-1} CPUs"'
    echo 'out="$dir/shard-$k-of-$shards.csv"'
    echo '"$svsim" sweep "${args[@]}" --shard "$k/$shards" --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "$out" "${extra[@]}"'
    echo 'touch "$dir/shard-$k-of-$shards.done"'
  } >"$batch"
  array=$(IFS=,; echo "${todo[*]}")
  ((${#todo[@]} == shards)) && array="1-$shards"
  [[ -z $max_running ]] || array+="%$max_running"
  sb=(sbatch --parsable --array="$array" --job-name="$job_name" --time="$time_limit" --cpus-per-task="$cpus"
      --ntasks=1 --chdir="$out_dir" --output="$out_dir/logs/shard-%a.log" --open-mode=append)
  [[ -z $partition ]] || sb+=(--partition="$partition")
  [[ -z $account ]] || sb+=(--account="$account")
  sb+=("${extra_sbatch[@]}" "$batch")
  job=$("${sb[@]}")
  job=${job%%;*}  # --parsable prints ID or ID;CLUSTER
  echo "slurm-sweep: submitted job array $job (${#todo[@]} of $shards shards; logs in $out_dir/logs)"
  if ((!wait)); then
    echo "slurm-sweep: merge when it is done: $0 --merge-only --shards $shards --svsim $svsim --out-dir $out_dir"
    exit 0
  fi
  trap 'echo "slurm-sweep: stopped waiting; job $job goes on (scancel $job to stop it)" >&2; exit 130' INT TERM
  # Wait until no task of the array is pending or running any more (squeue lists finished tasks in their
  # final state until the controller purges them; then the job id is unknown to it).
  while :; do
    if states=$(squeue -h -r -j "$job" -o '%T %r' 2>&1); then
      [[ -n $states ]] || break
      active=$(grep -vE '^(COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|PREEMPTED|OUT_OF_MEMORY|BOOT_FAIL|DEADLINE) ' \
        <<<"$states" || true)
      [[ -n $active ]] || break
      summary=$(sed 's/ None$//; s/ \(.*\)/ (\1)/' <<<"$active" | sort | uniq -c | awk '{$1=$1; print}' | paste -sd, -)
    elif [[ $states == *"Invalid job id"* ]]; then
      break
    else
      summary="squeue: $states"  # the controller busy, say: ask again
    fi
    n_done=$(find "$out_dir" -maxdepth 1 -name "shard-*-of-$shards.done" | wc -l)
    echo "slurm-sweep: $n_done/$shards shards done; tasks: $summary"
    sleep "$poll"
  done
  trap - INT TERM
fi

missing=()
for ((k = 1; k <= shards; k++)); do [[ -e $(done_file "$k") ]] || missing+=("$k"); done
if ((${#missing[@]})); then
  echo "slurm-sweep: shards not finished: ${missing[*]} (their logs: $out_dir/logs/shard-K.log);" \
    "run again with --resume to finish them" >&2
  exit 1
fi
files=()
for ((k = 1; k <= shards; k++)); do files+=("$(shard_file "$k")"); done
"$svsim" merge "${files[@]}" --out "$merged" >/dev/null
echo "slurm-sweep: merged $shards shards, $(($(wc -l <"$merged") - 1)) runs: $merged"
