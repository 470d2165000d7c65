#!/usr/bin/env bash
# Runs every harness in BUILD_DIR for SECONDS each, one at a time, on a scratch copy of its
# committed seed corpus (tests/fuzz/corpus/<name>/; what it finds stays in BUILD_DIR/corpus).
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
failed=0
failures=()
printf '%-26s %10s %8s %8s %8s %s\n' harness execs exec/s cov ft result
for h in "${harnesses[@]}"; do
  name=${h%_fuzz}
  bin="$build/${name}_fuzz"
  scratch="$build/corpus/$name"
  mkdir -p "$scratch"
  log="$build/logs/$name.log"
  seeds="$here/corpus/$name"
  [ -d "$seeds" ] || seeds=""
  nice -n 10 "$bin" -max_total_time="$seconds" -seed="${FUZZ_SEED:-0}" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
    -print_final_stats=1 -artifact_prefix="$build/artifacts/${name}-" "$scratch" $seeds >"$log" 2>&1
  rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*')
  ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*')
  result=ok
  if [ $rc -ne 0 ]; then
    result="FAILED (rc $rc, see $log)"
    failed=1
    failures+=("$log")
  fi
  printf '%-26s %10s %8s %8s %8s %s\n' "$name" "${execs:-?}" "${rate:-?}" "${cov:-?}" "${ft:-?}" "$result"
done
if [ $failed -ne 0 ]; then
  echo "fuzz: failures; the inputs are in $build/artifacts/"
  for f in "${failures[@]}"; do
    echo "== $f"
    grep -m1 -A12 'ERROR: \|terminate called' "$f"
  done
fi
exit $failed
