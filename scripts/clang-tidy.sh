#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# clang-tidy (.clang-tidy: bug-prone patterns, performance, modern C++; every finding an error) over the
# translation units of firmware/, hal/ and common/ with the host-release compile commands, and the headers
# they include from those folders. The board sources (bare-metal, cross-compiled) are not in that database.
# Usage: scripts/clang-tidy.sh [BUILD_DIR]   (default build/host-release; configure it first)
# Exits non-zero on any finding; about 2 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/host-release}
[ -f "$build/compile_commands.json" ] || { echo "clang-tidy.sh: no $build/compile_commands.json (configure first)" >&2; exit 2; }
mapfile -t files < <(find firmware hal common -name '*.cpp' -not -path '*/board/*' | sort)
echo "clang-tidy: ${#files[@]} translation units of firmware/, hal/, common/"
printf '%s\n' "${files[@]}" | xargs -P "$(nproc)" -n 2 clang-tidy-14 -p "$build" --quiet
echo "clang-tidy: no findings"
