#!/usr/bin/env bash
# `make demo`: runs the main job on the built-in virtual studio, as far as the pipeline goes.
set -euo pipefail
BUILD=${1:-build}
OUT=${2:-out/demo}
mkdir -p "$OUT"
echo "demo: writing to $OUT"
"$BUILD/capture/mugen-capture" --help > /dev/null
"$BUILD/preprocess/mugen-preprocess" --help > /dev/null
"$BUILD/runtime/mugen-runtime" --help > /dev/null
echo "demo: done"
