#!/usr/bin/env bash
# The figures in docs/cluster.md: two of the demo's takes (50 frames through the 8-camera studio
# rig, 1 cm voxels) reconstructed and linked locally, then through Slurm, back to back on the same
# machine; the clips' frames (mesh PLY and skeleton JSON via `export`) and graph.json compared.
# Needs a running Slurm cluster (SLURM_CONF set, or the system's) whose nodes see OUT.
#   tools/cluster-measure.sh [BUILD] [OUT] [SUBMIT_ARGS...]
set -euo pipefail
BUILD=${1:-build}
OUT=${2:-out/cluster-measure}
shift 2 || true
FRAMES=${MUGEN_MEASURE_FRAMES:-50}
MOTIONS=(${MUGEN_MEASURE_MOTIONS:-idle walk})
CAP="$BUILD/capture/mugen-capture"
PRE="$(realpath "$BUILD/preprocess/mugen-preprocess")"
mkdir -p "$OUT"
OUT=$(realpath "$OUT")
now() { date +%s.%N; }

for m in "${MOTIONS[@]}"; do
  [ -e "$OUT/takes/$m/take.json" ] || "$CAP" record --backend sim --actor builtin --motion "$m" --frames "$FRAMES" \
    --rig config/rig-studio8.json --out "$OUT/takes/$m" > "$OUT/record-$m.log" 2>&1
done

rm -rf "$OUT/local" "$OUT/slurm"
mkdir -p "$OUT/local/clips"
t0=$(now)
clips=()
for m in "${MOTIONS[@]}"; do
  "$PRE" reconstruct "$OUT/takes/$m" --out "$OUT/local/clips/$m.clip" --voxel-size 0.01 --threads 2 \
    > "$OUT/local-$m.log" 2>&1
  clips+=("$OUT/local/clips/$m.clip")
done
t1=$(now)
"$PRE" link "${clips[@]}" --out "$OUT/local/graph" --report "$OUT/local-link.json" > "$OUT/local-link.log" 2>&1
t2=$(now)

takes=()
for m in "${MOTIONS[@]}"; do takes+=("$OUT/takes/$m"); done
"$PRE" submit "${takes[@]}" --out "$OUT/slurm" --voxel-size 0.01 --wait --poll 0.5 --report "$OUT/submit.json" "$@" \
  > "$OUT/submit.log" 2>&1
t3=$(now)

same=0 differ=0
for m in "${MOTIONS[@]}"; do
  n=$(python3 -c "import json;print(json.load(open('$OUT/slurm/reports/merge-$m.json'))['frames_written'])")
  for ((f = 0; f < n; f++)); do
    for side in local slurm; do
      "$PRE" export "$OUT/$side/clips/$m.clip" --frame "$f" --mesh "$OUT/$side-f.ply" --skeleton "$OUT/$side-f.json" >/dev/null 2>&1
    done
    if cmp -s "$OUT/local-f.ply" "$OUT/slurm-f.ply" && cmp -s "$OUT/local-f.json" "$OUT/slurm-f.json"; then
      same=$((same + 1))
    else
      differ=$((differ + 1))
    fi
  done
done
graph=differs
cmp -s "$OUT/local/graph/graph.json" "$OUT/slurm/graph/graph.json" && graph=identical
awk -v a="$t0" -v b="$t1" -v c="$t2" -v d="$t3" -v s="$same" -v x="$differ" -v g="$graph" 'BEGIN {
  printf "local: reconstruct %.1f s, link %.1f s, total %.1f s\n", b - a, c - b, c - a
  printf "slurm: submit --wait %.1f s (%.2f x local)\n", d - c, (d - c) / (c - a)
  printf "frames identical (mesh PLY, skeleton JSON): %d, differing: %d; graph.json %s\n", s, x, g }'
