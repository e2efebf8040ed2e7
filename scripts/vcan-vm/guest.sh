#!/bin/sh
# SPDX-License-Identifier: BSD-3-Clause
# Runs inside the vcan VM, in a chroot of the host's root (the host's /bin/sh, dash): brings vcan0 up,
# runs the command file scripts/vcan-vm.sh wrote into the run's control directory (POSIX-quoted: the
# working directory, then the command and its arguments) and leaves its exit status in the file
# "status" there (the host reads it: qemu exits 0 after a guest panic too).
ctl=/run/vcan-vm
export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin HOME=/root TMPDIR=/tmp
. "$ctl/env"
# The CAN FD MTU (72, vcan's default; set so that --can-fd never depends on it): classic frames pass too.
if ! { ip link add dev vcan0 type vcan && ip link set vcan0 mtu 72 && ip link set up vcan0; }; then
  echo "vcan-vm guest: cannot create vcan0"
  echo 90 > "$ctl/status"
  exit 0
fi
/bin/sh "$ctl/command"
echo $? > "$ctl/status"
