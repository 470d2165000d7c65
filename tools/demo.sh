#!/usr/bin/env bash
# `make demo`: the whole pipeline on the built-in virtual studio. Records the built-in actor's
# five motions through the 8-camera studio rig, reconstructs each take into a clip (mesh,
# colours, skeleton per frame), links the clips into a motion graph with transition clips, and
# plays 30 s of it headless in random mode with scripted switches. Everything lands in OUT:
#   takes/<motion>/        the recorded takes (with ground truth)
#   clips/<motion>.clip    reconstructed clips
#   graph/                 graph.json, transition clips, the transitionable-frames table, heatmaps
#   playback/              performance.mp4 (when ffmpeg is installed), frames/, events.jsonl
#   reports/               every stage's --report
set -euo pipefail
BUILD=${1:-build}
OUT=${2:-out/demo}
FRAMES=${MUGEN_DEMO_FRAMES:-50}
RIG=${MUGEN_DEMO_RIG:-config/rig-studio8.json}
IMAGE_SCALE=${MUGEN_DEMO_IMAGE_SCALE:-1}
RECORD_ARGS=${MUGEN_DEMO_RECORD_ARGS:-}  # extra options for `mugen-capture record`, word-split
LINK_ARGS=${MUGEN_DEMO_LINK_ARGS:-}  # extra options for `mugen-preprocess link`, word-split
VOXEL=${MUGEN_DEMO_VOXEL:-0.01}
PLAY_FRAMES=${MUGEN_DEMO_PLAY_FRAMES:-900}
EYE_CONFIG=${MUGEN_DEMO_RUNTIME_CONFIG:-config/runtime-demo.json}
MOTIONS=(idle walk wave jump crouch)

CAP="$BUILD/capture/mugen-capture"
PRE="$BUILD/preprocess/mugen-preprocess"
RT="$BUILD/runtime/mugen-runtime"

rm -rf "$OUT"
mkdir -p "$OUT/takes" "$OUT/clips" "$OUT/reports"
start=$(date +%s)
stage() { echo; echo "demo [$(( $(date +%s) - start )) s]: $*"; }

for m in "${MOTIONS[@]}"; do
  stage "recording '$m' ($FRAMES frames through $RIG)"
  # shellcheck disable=SC2086
  "$CAP" record --backend sim --actor builtin --motion "$m" --frames "$FRAMES" --rig "$RIG" \
    --image-scale "$IMAGE_SCALE" $RECORD_ARGS --out "$OUT/takes/$m" --report "$OUT/reports/record-$m.json"
done

for m in "${MOTIONS[@]}"; do
  stage "reconstructing '$m' at $VOXEL m voxels"
  "$PRE" reconstruct "$OUT/takes/$m" --out "$OUT/clips/$m.clip" --voxel-size "$VOXEL" \
    --report "$OUT/reports/reconstruct-$m.json"
done

stage "linking the clips into a motion graph"
clips=()
for m in "${MOTIONS[@]}"; do clips+=("$OUT/clips/$m.clip"); done
# shellcheck disable=SC2086
"$PRE" link "${clips[@]}" $LINK_ARGS --out "$OUT/graph" --report "$OUT/reports/link.json"

stage "playing 30 s headless (random mode, scripted switches)"
"$RT" "$OUT/graph" --display headless --stereo side-by-side --config "$EYE_CONFIG" \
  --frames "$PLAY_FRAMES" --png-every 30 --out "$OUT/playback" --report "$OUT/reports/runtime.json"

stage "done: $OUT"
ls "$OUT/graph" "$OUT/playback" | sed 's/^/  /'
