#!/bin/busybox sh
# SPDX-License-Identifier: BSD-3-Clause
# The vcan VM's /init (busybox sh, in the initramfs scripts/vcan-vm.sh builds): loads the modules listed
# in /modules/order, mounts the host's root read-only, the run's control directory (9p tag ctl) at
# /run/vcan-vm and the project tree (9p tag work) at the path named in the control directory's file
# "work", then runs the control directory's guest.sh in a chroot of the host root and powers off.
bb=/bin/busybox
fail() {
  echo "vcan-vm guest: $*"
  $bb sync
  $bb poweroff -f
}
$bb mount -t proc proc /proc
$bb mount -t sysfs sys /sys
$bb mount -t devtmpfs dev /dev
while read -r m; do
  $bb insmod "/modules/$m.ko" || echo "vcan-vm guest: insmod $m failed"
done < /modules/order
opts=trans=virtio,version=9p2000.L,msize=262144
r=/mnt/root
$bb mount -t 9p -o "$opts,ro" hostroot $r || fail "cannot mount the host root"
$bb mount -t proc proc $r/proc
$bb mount -t sysfs sys $r/sys
$bb mount -t devtmpfs dev $r/dev
# Pseudo-terminals (qemu's -chardev pty: the M7 board's UART for Linux's slcan driver).
$bb mkdir -p $r/dev/pts
$bb mount -t devpts devpts $r/dev/pts
$bb mount -t tmpfs tmp $r/tmp
$bb mount -t tmpfs run $r/run
$bb mount -t tmpfs vartmp $r/var/tmp 2>/dev/null
$bb mount -t tmpfs roothome $r/root 2>/dev/null
$bb mkdir -p $r/run/vcan-vm
$bb mount -t 9p -o "$opts,cache=none" ctl $r/run/vcan-vm || fail "cannot mount the control directory"
work=$($bb cat $r/run/vcan-vm/work) || fail "no project path in the control directory"
# The project tree last: it may live under one of the tmpfs mounts above (a clone in /tmp, say).
$bb mkdir -p "$r$work" 2>/dev/null
$bb mount -t 9p -o "$opts,cache=none" work "$r$work" || fail "cannot mount $work"
$bb chroot $r /bin/sh /run/vcan-vm/guest.sh
$bb sync
$bb poweroff -f
