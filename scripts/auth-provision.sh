#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Provision authenticated frames (hal/can/secured.hpp) for svsim/svfc on this host: DIR/bus.key (a fresh
# random 128-bit key, mode 0600) and the two boot-epoch files DIR/svsim.epoch and DIR/svfc.epoch (counter 0,
# mode 0600), in DIR (mode 0700). An existing key is never overwritten (a new key would orphan the epochs'
# guarantee only if reused; refuse instead). Use:
#   bash scripts/auth-provision.sh ~/.config/svfc-auth
#   svsim hil --auth-key ~/.config/svfc-auth/bus.key --auth-epoch-dir ~/.config/svfc-auth ...
set -euo pipefail
if [ $# -ne 1 ]; then
  echo "usage: $0 DIR" >&2
  exit 2
fi
dir=$1
umask 077
mkdir -p "$dir"
chmod 700 "$dir"
if [ -e "$dir/bus.key" ]; then
  echo "$0: $dir/bus.key exists; refusing to overwrite a key (remove it first to re-key)" >&2
  exit 2
fi
head -c 16 /dev/urandom > "$dir/bus.key"
for e in svsim svfc; do
  [ -e "$dir/$e.epoch" ] || printf 0 > "$dir/$e.epoch"
done
chmod 600 "$dir/bus.key" "$dir/svsim.epoch" "$dir/svfc.epoch"
echo "provisioned $dir: bus.key, svsim.epoch, svfc.epoch (mode 0600)"
