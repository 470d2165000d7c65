#!/bin/sh
# The monitor's bar: 8 fake GigE cameras at 1024x768, 30 fps, a 60 s take by the daemon, the
# monitor headless at 2 cm beside it. Prints the take's sets, drops and the monitor's hull
# update rate (CaptureMonitor test at full size; docs/capture.md, "The monitor").
# MUGEN_MONITOR_BIN_DIR=OTHER_BUILD runs that build's programs instead (a baseline side by side).
# Usage: tools/monitor-bench.sh [BUILD_DIR] [RATE]
set -e
BUILD=${1:-build}
MUGEN_MONITOR_CAMERAS=${MUGEN_MONITOR_CAMERAS:-8} MUGEN_MONITOR_WIDTH=${MUGEN_MONITOR_WIDTH:-1024} \
MUGEN_MONITOR_HEIGHT=${MUGEN_MONITOR_HEIGHT:-768} MUGEN_MONITOR_SECONDS=${MUGEN_MONITOR_SECONDS:-60} \
MUGEN_MONITOR_VOXEL=${MUGEN_MONITOR_VOXEL:-0.02} MUGEN_MONITOR_PNG_EVERY=${MUGEN_MONITOR_PNG_EVERY:-30} MUGEN_MONITOR_RATE=${2:-15} \
  "$BUILD/tests/test_capture" --gtest_filter='CaptureMonitor.*'
