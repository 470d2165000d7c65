#!/usr/bin/env bash
# Runs every harness in BUILD_DIR for SECONDS each, FUZZ_JOBS at a time (default: the cores), on
# a scratch copy of its committed seed corpus (tests/fuzz/corpus/<name>/; what it finds stays in
# BUILD_DIR/corpus).
# Prints executions, coverage (edges) and features per harness; a crash, sanitizer report,
# timeout or out-of-memory fails the run and leaves the input in BUILD_DIR/artifacts/.
# Usage: tests/fuzz/run.sh BUILD_DIR SECONDS [HARNESS...]
set -uo pipefail
build=${1:?build dir}
seconds=${2:?seconds}
shift 2
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$build/artifacts" "$build/corpus" "$build/logs"
export ASAN_OPTIONS=${ASAN_OPTIONS:-allocator_may_return_null=1:detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
harnesses=("$@")
if [ ${#harnesses[@]} -eq 0 ]; then
  for f in "$here"/*_fuzz.cc; do harnesses+=("$(basename "$f" .cc)"); done
fi
# One harness: runs it and writes its table row to $build/logs/<name>.row (the row ends in "ok" or
# in "FAILED ...").
run_one() {
  local name=${1%_fuzz}
  local bin="$build/${name}_fuzz" scratch="$build/corpus/$name" log="$build/logs/$name.log"
  local seeds="$here/corpus/$name"
  mkdir -p "$scratch"
  [ -d "$seeds" ] || seeds=""
  nice -n 10 "$bin" -max_total_time="$seconds" -seed="${FUZZ_SEED:-0}" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
    -print_final_stats=1 -artifact_prefix="$build/artifacts/${name}-" "$scratch" $seeds >"$log" 2>&1
  local rc=$?
  local execs rate cov ft result=ok
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*')
  ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*')
  [ $rc -eq 0 ] || result="FAILED (rc $rc, see $log)"
  printf '%-26s %10s %8s %8s %8s %s\n' "$name" "${execs:-?}" "${rate:-?}" "${cov:-?}" "${ft:-?}" "$result" \
    >"$build/logs/$name.row"
}

# FUZZ_JOBS harnesses at a time (default: one per core).
jobs=${FUZZ_JOBS:-$(nproc)}
for h in "${harnesses[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n; done
  run_one "$h" &
done
wait
failed=0
failures=()
printf '%-26s %10s %8s %8s %8s %s\n' harness execs exec/s cov ft result
for h in "${harnesses[@]}"; do
  name=${h%_fuzz}
  row=$(cat "$build/logs/$name.row" 2>/dev/null || echo "$name (no result)   FAILED")
  echo "$row"
  case "$row" in
    *" ok") ;;
    *) failed=1; failures+=("$build/logs/$name.log") ;;
  esac
done
if [ $failed -ne 0 ]; then
  echo "fuzz: failures; the inputs are in $build/artifacts/"
  for f in "${failures[@]}"; do
    echo "== $f"
    grep -m1 -A12 'ERROR: \|terminate called' "$f"
  done
fi
exit $failed
