#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Runs every test: installs what is missing, then for each preset its workflow preset (CMakePresets.json:
# configure, build with warnings as errors, test with the preset's label filter):
#   host-asan               unit and closed-loop tests under AddressSanitizer + UBSan (-O1 -g1, assertions on)
#   fuzz                    the libFuzzer targets (clang), each 5 s from its seed corpus
#   host-release            builds the benchmarks, svsim and svfc and runs every test but hil optimised (the
#                           allocation-counting suites among them); clang-tidy on firmware/, hal/ and
#                           common/ with its compile commands (scripts/clang-tidy.sh); with its svsim,
#                           tests/scripts/slurm_test.sh runs a campaign on a one-node Slurm cluster it
#                           starts (as root)
#   cortex-m7               bare-metal images (sizes printed, heap/exceptions rejected by the linker), the
#                           self-test under qemu-system-arm -M mps2-an500, instructions per control step
#   aarch64                 svfc, the HAL and the unit tests cross-built, run under qemu-aarch64-static
# then, over real SocketCAN in one VM (scripts/vcan-vm.sh, when this kernel has no CAN): host-release's test
# preset hil (the host-in-the-loop tests) and the cross-built firmware against svsim in lockstep: the aarch64
# svfc over vcan under qemu-aarch64-static (tests/scripts/aarch64_hil_test.sh: the same traffic and trace as the
# host's svfc) and the M7 image over Linux's slcan driver under qemu-system-arm (tests/scripts/m7_pil_test.sh:
# processor in the loop); the one test that needs 2 CPUs, svsim hil --spin, as preset hil-2cpu in a VM of two
# and last the test of scripts/vcan-vm.sh itself. Exits non-zero when anything fails.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh all
# Parallelism of the workflows' build and test steps (the presets leave it to these).
export CMAKE_BUILD_PARALLEL_LEVEL=${CMAKE_BUILD_PARALLEL_LEVEL:-$(nproc)}
export CTEST_PARALLEL_LEVEL=${CTEST_PARALLEL_LEVEL:-$(nproc)}
# host-debug (-O0) is a developer's preset, not run here: the same unit tests run under host-asan with the
# assertions on, in host-release and on aarch64.
echo "=== preset host-asan: configure, build, unit and closed-loop tests under ASan + UBSan"
cmake --workflow --preset host-asan
echo "=== preset fuzz: libFuzzer targets (clang-14, ASan + UBSan), 5 s each from the seed corpora"
cmake --workflow --preset fuzz
echo "=== preset host-release: build (benchmarks, svsim, svfc), every test but hil (hil below, over vcan)"
cmake --workflow --preset host-release
echo "=== clang-tidy on firmware/, hal/, common/ (zero findings)"
bash scripts/clang-tidy.sh build/host-release
echo "=== Slurm: one-node cluster (munged, slurmctld, slurmd), a campaign as a job array, merged = local run"
bash tests/scripts/slurm_test.sh build/host-release/sim_host/svsim
echo "=== preset cortex-m7: images, sizes, self-test and instruction count under qemu-system-arm"
cmake --workflow --preset cortex-m7
echo "=== preset aarch64: cross-built svfc, HAL and unit tests under qemu-aarch64-static"
cmake --workflow --preset aarch64
echo "=== over real CAN in one VM: the hil tests; the aarch64 svfc over vcan; the M7 image over slcan (lockstep)"
bash scripts/vcan-vm.sh -- sh -c 'ctest --preset hil && bash tests/scripts/aarch64_hil_test.sh "$1" "$2" &&
  bash tests/scripts/m7_pil_test.sh "$1" "$3"' sh build/host-release/sim_host/svsim build/aarch64/firmware/app/svfc \
  build/cortex-m7/firmware/board/mps2_an500/svfc_m7_pil.elf
# svsim hil --spin needs 2 CPUs: its test in a VM of two.
bash scripts/vcan-vm.sh --cpus 2 -- ctest --preset hil-2cpu
echo "=== scripts/vcan-vm.sh: arguments through the guest's shell, concurrent runs, cleanup on SIGTERM"
bash tests/scripts/vcan_vm_test.sh
echo "all test presets passed"
