#!/usr/bin/env bash
# `make demo`: the whole pipeline on the built-in virtual studio. Records each of the built-in
# actor's five motions whole (its full duration; two cycles of walk) through the 8-camera studio
# rig, reconstructs each take into a clip (mesh, colours, skeleton per frame), links the clips
# into a motion graph with transition clips, plays 30 s of it headless in random mode with
# scripted switches, then plays it as a visitor would: a scripted Hydra stylus stream touches
# the performer's right arm, then its head, and each touch switches the motion. Everything
# lands in OUT:
#   takes/<motion>/        the recorded takes (with ground truth)
#   clips/<motion>.clip    reconstructed clips
#   graph/                 graph.json, transition clips, the transitionable-frames table, heatmaps
#   playback/              performance.mp4 (when ffmpeg is installed), frames/, events.jsonl
#   touch/                 stylus.jsonl (the replayed Hydra reports), performance.mp4, frames/,
#                          events.jsonl (touch, request and transition events)
#   reports/               every stage's --report
set -euo pipefail
BUILD=${1:-build}
OUT=${2:-out/demo}
FRAMES=${MUGEN_DEMO_FRAMES:-}  # frames per take; empty: each motion's whole duration
RIG=${MUGEN_DEMO_RIG:-config/rig-studio8.json}
IMAGE_SCALE=${MUGEN_DEMO_IMAGE_SCALE:-1}
RECORD_ARGS=${MUGEN_DEMO_RECORD_ARGS:-}  # extra options for `mugen-capture record`, word-split
LINK_ARGS=${MUGEN_DEMO_LINK_ARGS:-}  # extra options for `mugen-preprocess link`, word-split
VOXEL=${MUGEN_DEMO_VOXEL:-0.01}
PLAY_FRAMES=${MUGEN_DEMO_PLAY_FRAMES:-900}
EYE_CONFIG=${MUGEN_DEMO_RUNTIME_CONFIG:-config/runtime-demo.json}
TOUCH_CONFIG=${MUGEN_DEMO_TOUCH_CONFIG:-config/runtime-demo-touch.json}
TOUCH_FRAMES=${MUGEN_DEMO_TOUCH_FRAMES:-360}  # display frames of stylus-driven playback (0: none)
TOUCHES=${MUGEN_DEMO_TOUCHES:-right_arm@2 head@7}  # PART@SECONDS, in order
FPS=30
WALK_CYCLES=2
MOTIONS=(idle walk wave jump crouch)

CAP="$BUILD/capture/mugen-capture"
PRE="$BUILD/preprocess/mugen-preprocess"
RT="$BUILD/runtime/mugen-runtime"

rm -rf "$OUT"
mkdir -p "$OUT/takes" "$OUT/clips" "$OUT/reports"
start=$(date +%s)
stage() { echo; echo "demo [$(( $(date +%s) - start )) s]: $*"; }

# Frames per motion: its whole duration as `mugen-capture motions` lists it (walk: two cycles).
declare -A TAKE_FRAMES
while read -r name seconds _; do
  cycles=1
  [ "$name" = walk ] && cycles=$WALK_CYCLES
  TAKE_FRAMES[$name]=$(awk -v s="$seconds" -v c="$cycles" -v f="$FPS" 'BEGIN { n = s * c * f; r = int(n + 0.5); print (n - r < 1e-6 && r - n < 1e-6) ? r : int(n) + 1 }')
done < <("$CAP" motions --actor builtin)

for m in "${MOTIONS[@]}"; do
  n=${FRAMES:-${TAKE_FRAMES[$m]}}
  stage "recording '$m' ($n frames at $FPS fps through $RIG)"
  # shellcheck disable=SC2086
  "$CAP" record --backend sim --actor builtin --motion "$m" --fps "$FPS" --frames "$n" --rig "$RIG" \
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

if [ "$TOUCH_FRAMES" -gt 0 ]; then
  stage "scripting a stylus that touches: $TOUCHES"
  mkdir -p "$OUT/touch"
  touch_args=()
  for t in $TOUCHES; do touch_args+=(--touch "$t"); done
  # A graph whose skeletons never show a part asked for cannot be touched there: say so and go
  # on (the rest of the demo stands).
  if "$RT" touch-script "$OUT/graph" --config "$TOUCH_CONFIG" "${touch_args[@]}" \
      --out "$OUT/touch/stylus.jsonl" --report "$OUT/reports/touch-script.json"; then
    stage "playing with the stylus ($TOUCH_FRAMES frames, interactive mode)"
    "$RT" "$OUT/graph" --display headless --stereo side-by-side --config "$TOUCH_CONFIG" \
      --input "replay:$OUT/touch/stylus.jsonl" --frames "$TOUCH_FRAMES" --png-every 30 \
      --out "$OUT/touch" --report "$OUT/reports/runtime-touch.json"
  else
    echo "demo: no stylus path could touch $TOUCHES on this graph; the visitor's stretch is left out"
  fi
  [ -f "$OUT/touch/events.jsonl" ] && grep -E '"event":"(touch|request_served)"' "$OUT/touch/events.jsonl" | sed 's/^/  /'
  true
fi

stage "done: $OUT"
ls "$OUT/graph" "$OUT/playback" | sed 's/^/  /'
