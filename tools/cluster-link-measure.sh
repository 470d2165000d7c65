#!/usr/bin/env bash
# The link figures in docs/cluster.md: on the clips of a `tools/cluster-measure.sh` run whose
# submit split the link (--link-split-pairs), back to back on the same machine and cluster:
#   local   `mugen-preprocess link` in one process (graph in OUT/slurm/graph-local, beside the
#           split's graph so that the clips' relative paths in graph.json are the same)
#   one     the same as one Slurm job (OUT/slurm/graph-one) (sbatch --wait, --cpus-per-task ONE_CPUS)
#   split   the link's stages again through `submit --resume --wait` (its parts removed first)
# and graph.json and every transition clip of the three compared.
# Needs a running Slurm cluster (SLURM_CONF set, or the system's) whose nodes see OUT.
#   tools/cluster-link-measure.sh [BUILD] [OUT] [ONE_CPUS]
set -euo pipefail
BUILD=${1:-build}
OUT=$(realpath "${2:-out/cluster-measure}")
ONE_CPUS=${3:-2}
PRE="$(realpath "$BUILD/preprocess/mugen-preprocess")"
RUN="$OUT/slurm"
[ -e "$RUN/link-parts" ] || { echo "$RUN: not a submit with a split link" >&2; exit 1; }
now() { date +%s.%N; }
clips=()
for c in "$RUN"/clips/*.clip; do clips+=("$c"); done
LM="$OUT/link-measure"
rm -rf "$LM" "$RUN/graph-local" "$RUN/graph-one"
mkdir -p "$LM"

t0=$(now)
"$PRE" link "${clips[@]}" --out "$RUN/graph-local" --report "$LM/local.json" > "$LM/local.log" 2>&1
t1=$(now)
sbatch --parsable --wait --job-name=mugen-link-one --cpus-per-task="$ONE_CPUS" --output="$LM/one.log" \
  --wrap "$(printf '%q ' "$PRE" link "${clips[@]}" --out "$RUN/graph-one" --report "$LM/one.json")" > /dev/null
t2=$(now)
rm -rf "$RUN/link-parts" "$RUN/graph" "$RUN"/reports/link*.json
"$PRE" submit --resume "$RUN" --wait --poll 0.5 --report "$LM/resume.json" > "$LM/resume.log" 2>&1
t3=$(now)

# Every file of the local graph folder (graph.json, tables, heatmaps, transition clips and
# strips) compared byte for byte.
same() {
  local a=$1 b=$2 n=0 differ=0
  while IFS= read -r f; do
    n=$((n + 1))
    cmp -s "$a/$f" "$b/$f" || { differ=$((differ + 1)); echo "  differs: $b/$f" >&2; }
  done < <(cd "$a" && find . -type f | sort)
  echo "$((n - differ)) of $n files identical"
}
echo "one job vs local: $(same "$RUN/graph-local" "$RUN/graph-one"); split vs local: $(same "$RUN/graph-local" "$RUN/graph")"
awk -v a="$t0" -v b="$t1" -v c="$t2" -v d="$t3" 'BEGIN {
  printf "link: local %.1f s, one Slurm job %.1f s, split through submit --resume %.1f s (%.2f x one job)\n",
         b - a, c - b, d - c, (d - c) / (c - b) }'
python3 - "$RUN" "$LM" <<'PY'
import json, os, sys
run, lm = sys.argv[1], sys.argv[2]
rep = os.path.join(run, "reports")
for kind in ("match", "plan", "build"):
    files = sorted(f for f in os.listdir(rep) if f.startswith("link-" + kind))
    secs = [json.load(open(os.path.join(rep, f)))["seconds"] for f in files]
    if secs:
        print(f"{kind}: {len(secs)} tasks, seconds each: " + ", ".join(f"{s:.1f}" for s in secs))
fin = json.load(open(os.path.join(rep, "link.json")))
print(f"finish: {fin['timings_s']['total']:.1f} s; transition clips {fin['transition_clips']['transition_clips']}, "
      f"building {fin['transition_clips']['seconds']:.1f} s summed over the build tasks")
loc = json.load(open(os.path.join(lm, "local.json")))
print(f"local: building {loc['transition_clips']['seconds']:.1f} s of {loc['timings_s']['total']:.1f} s")
PY
