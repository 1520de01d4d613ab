#!/usr/bin/env bash
# The tier-1 tests on a busy machine: `cargo test --workspace` RUNS times in a row (default
# 10) beside BUSY busy loops (default 3: on a 2-core machine that is a load of 5 or more,
# a laptop running a browser and an IDE). Every run must be green; the script prints one
# line per run and ends with `N passed, N failed` and exit status 1 if any run failed. The
# output of each failed run is kept in target/test-under-load/run-K.log.
#
#   scripts/test-under-load.sh            # 10 runs, 3 busy loops
#   scripts/test-under-load.sh 3 4        # 3 runs, 4 busy loops
#
# The tests are compiled first, before the load starts, so each run is the tests alone.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-10}
busy=${2:-3}
[[ $runs =~ ^[1-9][0-9]*$ && $busy =~ ^[0-9]+$ ]] ||
  { echo "usage: $0 [RUNS ≥ 1] [BUSY LOOPS ≥ 0]" >&2; exit 2; }
logs=target/test-under-load
mkdir -p "$logs"

echo "building the tests (no load yet)"
cargo test --workspace --locked --no-run >"$logs/build.log" 2>&1 ||
  { tail -30 "$logs/build.log"; echo "exit status 1: the tests did not build" >&2; exit 1; }

pids=()
stop_load() { [[ ${#pids[@]} -eq 0 ]] || kill "${pids[@]}" 2>/dev/null || true; }
trap stop_load EXIT
for _ in $(seq 1 "$busy"); do
  # A shell spinning on nothing: one core's worth of CPU-bound work, as a compiler is.
  bash -c 'while :; do :; done' &
  pids+=($!)
done
echo "$busy busy loops started (pids ${pids[*]:-none})"

passed=0 failed=0
for k in $(seq 1 "$runs"); do
  start=$SECONDS
  if cargo test --workspace --locked --no-fail-fast >"$logs/run-$k.log" 2>&1; then
    passed=$((passed + 1))
    echo "run $k: green in $((SECONDS - start)) s (load $(cut -d' ' -f1 /proc/loadavg))"
    rm -f "$logs/run-$k.log"
  else
    failed=$((failed + 1))
    echo "run $k: RED in $((SECONDS - start)) s (load $(cut -d' ' -f1 /proc/loadavg)); failing tests:"
    grep -E '^    [a-z_:]+$|^test .* FAILED$|panicked at' "$logs/run-$k.log" | head -20 | sed 's/^/  /'
    echo "  (whole output: $logs/run-$k.log)"
  fi
done
echo "$passed passed, $failed failed"
[[ $failed -eq 0 ]]
