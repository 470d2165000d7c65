#!/usr/bin/env bash
# `make cast-survey`: the seeded built-in cast through the studio as `make demo` records and
# reconstructs it (config/rig-studio8.json, full resolution, 1 cm voxels, default config), a few
# frames per motion, then scored against the studio's ground truth by
# tests/bench/cast_survey_bench (docs/skeletons.md, "The cast"). Per performer, in OUT/seed_N/:
#   style.json               what the seed drew (`mugen-capture cast --report`)
#   takes/<motion>/          the recorded takes, with ground truth
#   clips/<motion>.clip      reconstructed clips
#   masks/<motion>/          the silhouettes the reconstruction cut (reconstruct --masks)
#   graph/, reports/         the linked clips (when MUGEN_CAST_LINK=1) and every stage's --report
# Frames of a motion are spread evenly over its loop, the first a quarter step in.
set -euo pipefail
BUILD=${1:-build}
OUT=${2:-out/cast}
SEEDS=${MUGEN_CAST_SEEDS:-$(seq -s ' ' 1 20)}
FRAMES=${MUGEN_CAST_FRAMES:-2}  # frames per motion
RIG=${MUGEN_CAST_RIG:-config/rig-studio8.json}
VOXEL=${MUGEN_CAST_VOXEL:-0.01}
LINK=${MUGEN_CAST_LINK:-0}      # 1: also link each performer's clips (needs enough frames)
MOTIONS=(idle walk wave jump crouch)

CAP="$BUILD/capture/mugen-capture"
PRE="$BUILD/preprocess/mugen-preprocess"
BENCH="$BUILD/tests/bench/cast_survey_bench"

declare -A DURATION
while read -r name seconds _; do DURATION[$name]=$seconds; done < <("$CAP" motions --actor builtin)

mkdir -p "$OUT"
start=$(date +%s)
for seed in $SEEDS; do
  dir="$OUT/seed_$seed"
  rm -rf "$dir"
  mkdir -p "$dir/takes" "$dir/clips" "$dir/masks" "$dir/reports"
  "$CAP" cast --first "$seed" --count 1 --report "$dir/style.json" | sed 's/^/cast: /'
  for m in "${MOTIONS[@]}"; do
    fps=$(awk -v n="$FRAMES" -v d="${DURATION[$m]}" 'BEGIN { printf "%.6f", n / d }')
    first=$(awk -v f="$fps" 'BEGIN { printf "%.4f", 0.25 / f }')
    "$CAP" record --backend sim --actor "builtin:seed=$seed" --motion "$m" --fps "$fps" \
      --start "$first" --frames "$FRAMES" --rig "$RIG" --out "$dir/takes/$m" \
      --report "$dir/reports/record-$m.json" >/dev/null
    "$PRE" reconstruct "$dir/takes/$m" --out "$dir/clips/$m.clip" --voxel-size "$VOXEL" \
      --masks "$dir/masks/$m" --report "$dir/reports/reconstruct-$m.json" >/dev/null
  done
  if [ "$LINK" = 1 ]; then
    clips=()
    for m in "${MOTIONS[@]}"; do clips+=("$dir/clips/$m.clip"); done
    "$PRE" link "${clips[@]}" --out "$dir/graph" --report "$dir/reports/link.json" >/dev/null ||
      echo "cast: seed $seed: linking failed (see above)"
  fi
  echo "cast: seed $seed done ($FRAMES frames x ${#MOTIONS[@]} motions) after $(( $(date +%s) - start )) s"
done
MUGEN_CAST_DIR="$OUT" "$BENCH"
