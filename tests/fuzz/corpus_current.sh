#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The committed seed corpora and dictionaries (tests/fuzz/corpus, tests/fuzz/dict) are what svfc_fuzz_corpus
# writes (regression inputs, regress-*, are kept by hand and not compared).
# Usage: tests/fuzz/corpus_current.sh SVFC_FUZZ_CORPUS_BINARY
# To refresh them: SVFC_FUZZ_CORPUS_BINARY tests/fuzz (then commit).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$1" "$tmp"
if diff -r -q -x 'regress-*' "$tmp/corpus" "$here/corpus" && diff -r -q "$tmp/dict" "$here/dict"; then
  echo "fuzz corpus: the committed seeds and dictionaries are current"
else
  echo "fuzz corpus: the committed seeds differ from what svfc_fuzz_corpus writes; refresh them with" >&2
  echo "  $1 $here" >&2
  exit 1
fi
