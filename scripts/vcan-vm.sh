#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Runs a command where real SocketCAN vcan exists: directly when the host kernel has vcan (creating vcan0
# when root and it is missing), otherwise inside Debian's own kernel booted under qemu-system-x86_64 with
# software emulation (no KVM needed).
#
# Usage: scripts/vcan-vm.sh [OPTIONS] -- COMMAND [ARGS...]
#   --force-vm        use the VM even when the host kernel has vcan
#   --cpus N          the VM's vCPU count (default 1: the fastest for the lockstep pair, docs/performance.md)
#   --pin CPULIST     run COMMAND under `taskset -c CPULIST` inside the VM (all its processes share those
#                     vCPUs; VM only); --no-pin (the default) leaves the scheduler free
#   --timeout S       give up after S seconds (default 1500); --mem MB the VM's memory (default 1024)
#   --check           only check that commands can run (host vcan, or the VM's packages and the kernel's
#                     modules), print how, exit 0 if so
# COMMAND and its arguments reach the guest's shell exactly as given (POSIX single quotes); it runs from
# the current directory, which must be inside the project tree (the VM sees only that and the host root).
#
# The VM: the uncompressed vmlinux (extracted once from /boot/vmlinuz-*, booted through PVH with qemu's
# qboot firmware, the fastest path here), a minimal initramfs built once per kernel and init script from
# busybox-static, scripts/vcan-vm/init.sh and the kernel's own modules (virtio, 9p, can, can-raw, can-dev,
# vcan, slcan for the board's serial-line CAN; checked before boot), the host's root file system shared read-only over 9p, the project tree
# shared read-write at the same path, and a per-run control directory (mktemp, removed on exit, failure
# or interrupt; two runs from one tree never share one) holding the command, the environment and the exit
# status. Inside, scripts/vcan-vm/guest.sh brings vcan0 up and runs the command in a chroot of the host
# root. qemu exits 0 after a poweroff and after a guest panic alike, so the command's exit status comes
# back through the control directory; a missing status is a failure. Known traps this avoids: the
# microvm machine type hangs calibrating the TSC; busybox's ash runs its own applets ahead of PATH (the
# chroot uses the host's /bin/sh, dash).
set -euo pipefail

usage="usage: $0 [--force-vm] [--cpus N] [--pin CPULIST|--no-pin] [--timeout S] [--mem MB] [--check] -- COMMAND..."
force_vm=0; check=0; timeout_s=1500; mem_mb=1024; cpus=1; pin=
while [ $# -gt 0 ]; do
  case "$1" in
    --force-vm) force_vm=1; shift ;;
    --check) check=1; shift ;;
    --timeout) timeout_s="$2"; shift 2 ;;
    --mem) mem_mb="$2"; shift 2 ;;
    --cpus) cpus="$2"; shift 2 ;;
    --pin) pin="$2"; shift 2 ;;
    --no-pin) pin=; shift ;;
    --) shift; break ;;
    *) echo "vcan-vm: unknown option $1 ($usage)" >&2; exit 2 ;;
  esac
done
[ $# -gt 0 ] || [ "$check" -eq 1 ] || { echo "vcan-vm: no command given ($usage)" >&2; exit 2; }
case "$cpus" in ''|*[!0-9]*|0) echo "vcan-vm: --cpus wants a positive integer, not '$cpus'" >&2; exit 2 ;; esac
case "$pin" in *[!0-9,-]*) echo "vcan-vm: --pin wants a CPU list such as 0 or 0-1, not '$pin'" >&2; exit 2 ;; esac

have_host_vcan() {
  [ -d /sys/class/net/vcan0 ] && return 0
  if [ "$(id -u)" -eq 0 ] && { modprobe vcan 2>/dev/null || true; ip link add dev vcan0 type vcan 2>/dev/null; }; then
    ip link set vcan0 mtu 72 2>/dev/null || true
    ip link set up vcan0 && return 0
  fi
  return 1
}

if [ "$force_vm" -eq 0 ] && have_host_vcan; then
  ip link set up vcan0 2>/dev/null || true
  if [ "$check" -eq 1 ]; then echo "vcan-vm: the host kernel has vcan0: commands run directly"; exit 0; fi
  echo "vcan-vm: the host kernel has vcan0; running directly" >&2
  exec "$@"
fi

root=$(cd "$(dirname "$0")/.." && pwd)
here=$root/scripts/vcan-vm
# COMMAND runs from the current directory: the VM sees the project tree and the read-only host root only.
case "$PWD/" in
  "$root"/*) ;;
  *) echo "vcan-vm: the current directory $PWD is outside the project tree $root, which is all the VM shares read-write" >&2; exit 2 ;;
esac
bash "$root/scripts/setup.sh" vm >&2

# POSIX single-quoting for the guest's shell: 'it'\''s' is "it's" in dash and ash alike (bash's printf %q
# may produce $'...', which dash does not know).
sh_quote() { local s=${1//\'/\'\\\'\'}; printf "'%s'" "$s"; }
sh_quote_all() { local a sep=; for a in "$@"; do printf '%s' "$sep"; sh_quote "$a"; sep=' '; done; }

kimage=$(ls -1 /boot/vmlinuz-* 2>/dev/null | sort -V | tail -n 1)
[ -n "$kimage" ] || { echo "vcan-vm: no /boot/vmlinuz-*: install a kernel (apt-get install linux-image-amd64)" >&2; exit 1; }
kver=${kimage#/boot/vmlinuz-}
moddir=/lib/modules/$kver
wanted=(virtio virtio_ring virtio_pci 9pnet 9pnet_virtio 9p can can-raw can-dev vcan slcan)
if ! order=$(/usr/bin/python3 "$here/modules.py" "$moddir" "${wanted[@]}"); then
  echo "vcan-vm: the VM boots $kimage and needs these modules of kernel $kver (or built-ins): ${wanted[*]}." >&2
  echo "vcan-vm: Debian ships them with the kernel, in /lib/modules/$kver: reinstall it with" >&2
  echo "vcan-vm:   apt-get install --reinstall linux-image-$kver   (or apt-get install linux-image-amd64 for the current one)" >&2
  exit 1
fi
for tool in qemu-system-x86_64 cpio gzip; do
  command -v "$tool" >/dev/null || { echo "vcan-vm: $tool missing (bash scripts/setup.sh vm)" >&2; exit 1; }
done
[ -r /usr/share/qemu/qboot.rom ] || { echo "vcan-vm: /usr/share/qemu/qboot.rom missing (package qemu-system-x86)" >&2; exit 1; }
[ -x /bin/busybox ] || { echo "vcan-vm: /bin/busybox missing (package busybox-static)" >&2; exit 1; }
if [ "$check" -eq 1 ]; then
  echo "vcan-vm: no vcan on this kernel: commands run in the VM ($kver under qemu-system-x86_64, TCG)"
  exit 0
fi

# The per-run control directory, and everything else this run creates, removed however it ends.
run=$(mktemp -d "${TMPDIR:-/tmp}/vcan-vm.XXXXXX")
partial=
qpid=
cleanup() {
  if [ -n "$qpid" ] && kill -0 "$qpid" 2>/dev/null; then kill -TERM "$qpid" 2>/dev/null; wait "$qpid" 2>/dev/null; fi
  rm -rf "$run"
  if [ -n "$partial" ]; then rm -f "$partial"; fi
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
trap 'exit 129' HUP

cache=${SVFC_VM_CACHE:-$root/build/vcan-vm}/$kver
mkdir -p "$cache"

# 1. vmlinux from the bzImage (xz payload), once; written aside and renamed, so a concurrent run never
# boots half a file.
if [ ! -s "$cache/vmlinux" ]; then
  partial=$(mktemp "$cache/vmlinux.XXXXXX")
  /usr/bin/python3 "$here/extract-vmlinux.py" "$kimage" "$partial"
  mv -f "$partial" "$cache/vmlinux"; partial=
fi

# 2. The initramfs, once per kernel, init script and busybox (the name carries their hash).
key=$({ cat "$here/init.sh"; echo "$order"; stat -c '%s %Y' /bin/busybox; } | sha256sum | cut -c1-16)
initrd=$cache/initrd-$key.gz
if [ ! -s "$initrd" ]; then
  stage=$run/initramfs
  mkdir -p "$stage"/{bin,dev,proc,sys,mnt/root,modules}
  cp /bin/busybox "$stage/bin/busybox"
  cp "$here/init.sh" "$stage/init"
  chmod +x "$stage/init"
  : > "$stage/modules/order"
  for rel in $order; do
    m=$(basename "$rel"); m=${m%%.ko*}
    case "$rel" in
      *.ko) cp "$moddir/$rel" "$stage/modules/$m.ko" ;;
      *.xz) xz -dc "$moddir/$rel" > "$stage/modules/$m.ko" ;;
      *.zst) zstd -dcq "$moddir/$rel" > "$stage/modules/$m.ko" ;;
      *) echo "vcan-vm: unknown module compression: $rel" >&2; exit 1 ;;
    esac
    echo "$m" >> "$stage/modules/order"
  done
  partial=$(mktemp "$cache/initrd.XXXXXX")
  (cd "$stage" && find . | cpio -o -H newc --quiet | gzip -1) > "$partial"
  mv -f "$partial" "$initrd"; partial=
  rm -rf "$stage"
  find "$cache" -maxdepth 1 -name 'initrd*.gz' ! -name "initrd-$key.gz" -delete
fi

# 3. The run's control directory: the project path, the environment, the command (POSIX-quoted: from
# the current directory, optionally under taskset), guest.sh; the guest writes "status" here.
printf '%s\n' "$root" > "$run/work"
{ if [ -n "${CI:-}" ]; then printf 'export CI=%s\n' "$(sh_quote "$CI")"; fi; } > "$run/env"
cmd=("$@")
if [ -n "$pin" ]; then cmd=(taskset -c "$pin" "$@"); fi
{
  printf 'cd %s || exit 97\n' "$(sh_quote "$PWD")"
  printf 'exec %s\n' "$(sh_quote_all "${cmd[@]}")"
} > "$run/command"
cp "$here/guest.sh" "$run/guest.sh"

echo "vcan-vm: booting $kver under qemu (TCG, $cpus vCPU(s)${pin:+, command pinned to vCPU $pin}, ${mem_mb} MiB) for: $*" >&2
set +e
timeout -k 10 "$timeout_s" qemu-system-x86_64 \
  -M pc -accel tcg -cpu max -smp "$cpus" -m "$mem_mb" -bios /usr/share/qemu/qboot.rom \
  -kernel "$cache/vmlinux" -initrd "$initrd" \
  -append "console=ttyS0 quiet loglevel=3 panic=-1 tsc=reliable" \
  -nographic -no-reboot -nodefaults -serial stdio \
  -fsdev local,id=hostroot,path=/,security_model=none,readonly=on,multidevs=remap \
  -device virtio-9p-pci,fsdev=hostroot,mount_tag=hostroot \
  -fsdev local,id=work,path="${root//,/,,}",security_model=none \
  -device virtio-9p-pci,fsdev=work,mount_tag=work \
  -fsdev local,id=ctl,path="${run//,/,,}",security_model=none \
  -device virtio-9p-pci,fsdev=ctl,mount_tag=ctl </dev/null &
qpid=$!
wait "$qpid"
qrc=$?
qpid=
set -e
if [ "$qrc" -eq 124 ]; then echo "vcan-vm: the VM did not finish within $timeout_s s" >&2; exit 124; fi
if [ ! -s "$run/status" ]; then
  echo "vcan-vm: the guest left no exit status (qemu exit $qrc): it crashed or panicked; see the console above" >&2
  exit 1
fi
rc=$(cat "$run/status")
echo "vcan-vm: guest command exited $rc" >&2
exit "$rc"
