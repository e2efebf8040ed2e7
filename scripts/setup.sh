#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Installs the Debian 12 packages the project needs, only those missing (idempotent).
# Usage: scripts/setup.sh [host|vm|cross|slurm|all]   (default: host)
set -euo pipefail
what="${1:-host}"
host_pkgs=(build-essential cmake ninja-build pkg-config libeigen3-dev libgtest-dev libgmock-dev libmbedtls-dev
           libbenchmark-dev libcli11-dev libtomlplusplus-dev nlohmann-json3-dev python3-matplotlib valgrind gcovr
           clang-14 libclang-rt-14-dev clang-tidy-14 python3-canmatrix)
vm_pkgs=(qemu-system-x86 qemu-utils linux-image-amd64 busybox-static can-utils iproute2 cpio xz-utils kmod)
cross_pkgs=(gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm
            g++-aarch64-linux-gnu qemu-user-static)
# A one-node Slurm cluster for tests/scripts/slurm_test.sh (controller, node daemon, client commands, munge).
slurm_pkgs=(slurmctld slurmd slurm-client munge)
case "$what" in
  host) pkgs=("${host_pkgs[@]}") ;;
  vm) pkgs=("${vm_pkgs[@]}") ;;
  cross) pkgs=("${cross_pkgs[@]}") ;;
  slurm) pkgs=("${slurm_pkgs[@]}") ;;
  all) pkgs=("${host_pkgs[@]}" "${vm_pkgs[@]}" "${cross_pkgs[@]}" "${slurm_pkgs[@]}") ;;
  *) echo "setup: unknown set '$what' (host|vm|cross|slurm|all)" >&2; exit 2 ;;
esac
missing=()
for p in "${pkgs[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all ${#pkgs[@]} packages present ($what)"
fi
