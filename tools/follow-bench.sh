#!/bin/sh
# The --follow bar: 8 fake GigE cameras at 1024x768, 30 fps, a 60 s take by the daemon while
# `mugen-preprocess reconstruct --follow` reconstructs it (1 cm voxels by default); prints how far
# behind the follower was at the take's end and when the clip was complete. The monitor runs
# beside it at 2 updates a second. Needs mugen-preprocess built. MUGEN_MONITOR_FOLLOW_WAIT (900 s):
# how long after the take's end the follower may take before it is stopped (it then reports how
# far it got); MUGEN_MONITOR_BIN_DIR runs another build's programs (a baseline).
# Usage: tools/follow-bench.sh [BUILD_DIR] [VOXEL_M]
set -e
BUILD=${1:-build}
MUGEN_MONITOR_CAMERAS=${MUGEN_MONITOR_CAMERAS:-8} MUGEN_MONITOR_WIDTH=${MUGEN_MONITOR_WIDTH:-1024} \
MUGEN_MONITOR_HEIGHT=${MUGEN_MONITOR_HEIGHT:-768} MUGEN_MONITOR_SECONDS=${MUGEN_MONITOR_SECONDS:-60} \
MUGEN_MONITOR_RATE=2 MUGEN_MONITOR_PNG_EVERY=30 MUGEN_MONITOR_FOLLOW=${2:-0.01} \
  "$BUILD/tests/test_capture" --gtest_filter='CaptureMonitor.*'
