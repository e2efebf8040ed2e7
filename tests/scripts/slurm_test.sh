#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# scripts/slurm-sweep.sh on a real one-node Slurm cluster: this test starts munged, slurmctld and slurmd
# (Debian's munge, slurmctld, slurmd; as root) with its own munge key and a slurm.conf it writes (this
# machine's short hostname and CPU count, free ports, every state, spool, pid and log file in a temporary
# directory), submits a 12-run campaign as a 4-task job array through scripts/slurm-sweep.sh, which waits
# and merges, and compares the merged file byte for byte with the same campaign run here without shards;
# then a shard lost halfway is finished with --resume (only that task resubmitted) to the same file.
# It also checks that a bad option of the script exits 2 naming it before anything is created. The daemons
# it started are stopped by their PIDs on exit, and the temporary directory removed.
# Not root, or Slurm/munge missing (scripts/setup.sh slurm installs them): the test FAILS, it does not skip.
# Usage: slurm_test.sh SVSIM
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
svsim=$(realpath "${1:?usage: slurm_test.sh SVSIM}")
fail() {
  echo "slurm_test: FAIL: $*" >&2
  exit 1
}
[[ $(id -u) -eq 0 ]] || fail "needs root, to start munged, slurmctld and slurmd (run it as root, as CI does)"
for c in munged slurmctld slurmd sbatch squeue sinfo; do
  command -v "$c" >/dev/null || fail "'$c' not found (bash scripts/setup.sh slurm)"
done
[[ -x $svsim ]] || fail "'$svsim' is not an executable"
start=$(date +%s)

tmp=$(mktemp -d /tmp/svsim-slurm-test.XXXXXX)
chmod 755 "$tmp"
pids=()
# Processes working in the temporary directory (a job's slurmstepd and its svsim run with --chdir there).
in_tmp() {
  local d c
  for d in /proc/[0-9]*; do
    c=$(readlink "$d/cwd" 2>/dev/null) || continue
    [[ $c == "$tmp" || $c == "$tmp"/* ]] && echo "${d#/proc/}"
  done
  return 0
}
cleanup() {
  local rc=$? p left
  for _ in $(seq 1 50); do left=$(in_tmp); [[ -z $left ]] && break; sleep 0.1; done
  for p in $left; do kill -TERM "$p" 2>/dev/null || true; done
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    p=${pids[i]}
    kill -TERM "$p" 2>/dev/null || continue
    for _ in $(seq 1 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$p" 2>/dev/null || true
    wait "$p" 2>/dev/null || true
  done
  if ((rc != 0)); then
    for f in "$tmp"/log/*.log "$tmp"/campaign/logs/*.log; do
      [[ -f $f ]] && { echo "--- $f (last lines)"; tail -n 15 "$f"; }
    done
  fi
  rm -rf "$tmp"
  exit "$rc"
}
trap cleanup EXIT
mkdir -p "$tmp"/{munge,state,spool,run,log,campaign}
chmod 755 "$tmp/munge"

# munge: a key of our own, its socket in the temporary directory.
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
socket="$tmp/munge/munge.socket"
munged --foreground --force --key-file="$tmp/munge/munge.key" --socket="$socket" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/log/munged.log" --seed-file="$tmp/munge/munged.seed" >"$tmp/log/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 1 50); do [[ -S $socket ]] && break; sleep 0.1; done
[[ -S $socket ]] || fail "munged did not create its socket"

# Two free TCP ports for slurmctld and slurmd.
read -r ctld_port slurmd_port < <(/usr/bin/python3 - <<'PY'
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*(s.getsockname()[1] for s in socks))
PY
)
host=$(hostname -s)
cpus=$(nproc)
conf="$tmp/slurm.conf"
cat >"$conf" <<EOF
# Written by tests/scripts/slurm_test.sh: a one-node cluster, everything under $tmp.
ClusterName=svsimtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/run/slurmctld.pid
SlurmdPidFile=$tmp/run/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
ReturnToService=2
EnforcePartLimits=ALL
MaxJobCount=1000
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=svsimtest Nodes=$host Default=YES MaxTime=30 State=UP
EOF
export SLURM_CONF=$conf
slurmctld -D -i -f "$conf" >"$tmp/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$conf" -N "$host" >"$tmp/log/slurmd.out" 2>&1 &
pids+=($!)
state=""
for _ in $(seq 1 300); do
  state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
  [[ $state == idle ]] && break
  sleep 0.1
done
[[ $state == idle ]] || fail "the node did not come up idle (sinfo: '$state')"
echo "slurm_test: one-node cluster up on $host ($cpus CPUs, ports $ctld_port/$slurmd_port) in $(($(date +%s) - start)) s"

campaign=(--scenario pitch-sine --profile flyable --actuator servo --duration 1 --mc 12 --seed 11
          --dist 'plant.scale.mass_kg=uniform(0.8,1.2)' --dist 'plant.scale.cavitation_number=uniform(0.8,1.2)'
          --dist 'init.dtheta_rad=uniform(-0.3,0.3)')

# A bad option: exit 2, named, nothing created.
set +e
bash "$repo/scripts/slurm-sweep.sh" --shards 4 --no-such-option --out-dir "$tmp/refused" -- "${campaign[@]}" \
  >/dev/null 2>"$tmp/err"
rc=$?
set -e
[[ $rc -eq 2 ]] || fail "a bad option exited $rc, want 2"
grep -q -- "--no-such-option" "$tmp/err" || fail "the refusal does not name the option: $(cat "$tmp/err")"
[[ ! -e $tmp/refused ]] || fail "a refused call created its output directory"
set +e
bash "$repo/scripts/slurm-sweep.sh" --svsim "$svsim" --out-dir "$tmp/refused" -- "${campaign[@]}" \
  --dist 'no.such.key=uniform(0,1)' >/dev/null 2>"$tmp/err"
rc=$?
set -e
[[ $rc -eq 2 ]] || fail "a bad sweep option exited $rc, want 2"
grep -q "no.such.key" "$tmp/err" || fail "the refusal does not name the key: $(cat "$tmp/err")"
[[ ! -e $tmp/refused ]] || fail "a refused sweep created its output directory"

# The campaign as a 4-task job array, waited for and merged by the script.
bash "$repo/scripts/slurm-sweep.sh" --shards 4 --partition svsimtest --time 5 --cpus-per-task 1 --poll 1 \
  --svsim "$svsim" --out-dir "$tmp/campaign" -- "${campaign[@]}"
for k in 1 2 3 4; do
  rows=$(($(wc -l <"$tmp/campaign/shard-$k-of-4.csv") - 1))
  [[ $rows -eq 3 ]] || fail "shard $k holds $rows rows, want 3"
  grep -q "^shard $k/4 on $host" "$tmp/campaign/logs/shard-$k.log" || fail "shard $k did not run as array task $k"
done
"$svsim" sweep "${campaign[@]}" --jobs 2 --quiet --out "$tmp/local.csv" >/dev/null
cmp "$tmp/campaign/campaign.csv" "$tmp/local.csv" || fail "the merged Slurm campaign differs from the local run"

# A task lost halfway (its done marker gone, its shard cut to one row): --resume submits only that shard,
# which continues its file, and the merge is again the local run.
rm "$tmp/campaign/shard-3-of-4.done" "$tmp/campaign/campaign.csv"
head -n 2 "$tmp/campaign/shard-3-of-4.csv" >"$tmp/cut.csv"
mv "$tmp/cut.csv" "$tmp/campaign/shard-3-of-4.csv"
bash "$repo/scripts/slurm-sweep.sh" --shards 4 --partition svsimtest --time 5 --poll 1 --resume \
  --svsim "$svsim" --out-dir "$tmp/campaign" -- "${campaign[@]}" | tee "$tmp/resume.out"
grep -q "submitted job array .* (1 of 4 shards" "$tmp/resume.out" || fail "--resume did not submit just the lost shard"
cmp "$tmp/campaign/campaign.csv" "$tmp/local.csv" || fail "the resumed Slurm campaign differs from the local run"
echo "slurm_test: 12 runs as a 4-task job array, merged, equal row for row to the local run; a lost shard" \
  "resumed alone to the same file ($(($(date +%s) - start)) s)"
