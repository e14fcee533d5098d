#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz, clang++ with ASan + UBSan) and runs each for a
# bounded time on its seed corpus, after replaying every seed and regression input.
# Usage: scripts/fuzz.sh [seconds-per-target]   (default 300)
#   FUZZ_BUILD_DIR   build folder (default build/fuzz)
#   FUZZ_TARGETS     targets to run (default: all six)
#   FUZZ_BUILD_TESTS ON to build the test suite in the same folder (scripts/test.sh does, to
#                    run the suite under the same ASan + UBSan build); default OFF
#   JOBS             build jobs (default nproc)
# Findings (crash-*, leak-*, timeout-*, oom-* files) go to <build>/fuzz-artifacts/<target>/,
# next to slow-unit-* files (inputs that took over 10 s of wall time: reported, not counted,
# as on a shared machine they measure the load; a real hang exceeds -timeout=30 and is a
# finding),
# logs to <build>/fuzz-logs/<target>.log, new corpus entries to <build>/fuzz-corpus/<target>/
# (the committed corpus under tests/fuzz/corpus is only read). Exits non-zero on any finding.
set -euo pipefail
cd "$(dirname "$0")/.."

SECONDS_PER_TARGET=${1:-300}
BUILD_DIR=${FUZZ_BUILD_DIR:-build/fuzz}
TARGETS=${FUZZ_TARGETS:-"solve solve_batch solve_path put_obstacle_map map_io density_cache manipulator_file"}
JOBS=${JOBS:-$(nproc)}
CXX_FOR_FUZZ=${FUZZ_CXX:-clang++}

if ! command -v "$CXX_FOR_FUZZ" > /dev/null; then
  echo "fuzz.sh: $CXX_FOR_FUZZ not found (Debian: apt-get install clang libclang-rt-14-dev)" >&2
  exit 2
fi

# Longest input per target: room for a grid of a few thousand cells or a small map file, small
# enough that an iteration stays in the microseconds to milliseconds.
max_len() {
  case "$1" in
    map_io) echo 32768 ;;
    density_cache) echo 8192 ;;
    *) echo 16384 ;;
  esac
}

start=$(date +%s)
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_CXX_COMPILER="$CXX_FOR_FUZZ" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDENSIK_WERROR=ON -DDENSIK_FUZZ=ON \
  -DDENSIK_BUILD_TESTS="${FUZZ_BUILD_TESTS:-OFF}" -DDENSIK_BUILD_BENCHMARKS=OFF > /dev/null
build_targets=()
for t in $TARGETS; do build_targets+=("fuzz_$t"); done
cmake --build "$BUILD_DIR" -j "$JOBS" --target "${build_targets[@]}"
echo "fuzz.sh: built ${#build_targets[@]} targets in $(( $(date +%s) - start )) s"

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
failed=0
summary=()
for t in $TARGETS; do
  bin="$BUILD_DIR/tests/fuzz/fuzz_$t"
  seeds="tests/fuzz/corpus/$t"
  regressions="tests/fuzz/regressions/$t"
  work="$BUILD_DIR/fuzz-corpus/$t"
  artifacts="$BUILD_DIR/fuzz-artifacts/$t"
  log="$BUILD_DIR/fuzz-logs/$t.log"
  mkdir -p "$work" "$artifacts" "$(dirname "$log")"
  len=$(max_len "$t")

  # Every seed and regression input once (-runs=0 runs the given corpus folders and stops).
  if ! timeout 600 "$bin" -runs=0 -max_len="$len" -artifact_prefix="$artifacts/" \
       "$seeds" "$regressions" > "$log.replay" 2>&1; then
    echo "fuzz.sh: $t: replay of the corpus and regressions FAILED (see $log.replay)" >&2
    tail -n 30 "$log.replay" >&2
    failed=1
    summary+=("$t: replay failed")
    continue
  fi

  # The fuzzing run; libFuzzer stops itself after max_total_time, timeout(1) is the backstop.
  t0=$(date +%s)
  rc=0
  timeout $(( SECONDS_PER_TARGET + 120 )) "$bin" -max_total_time="$SECONDS_PER_TARGET" \
    -max_len="$len" -timeout=30 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$artifacts/" "$work" "$seeds" "$regressions" > "$log" 2>&1 || rc=$?
  elapsed=$(( $(date +%s) - t0 ))
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  last=$(grep -E '^#[0-9]+' "$log" | tail -n 1 || true)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<< "$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<< "$last")
  corp=$(sed -n 's/.* corp: \([0-9]*\/[0-9a-zA-Z]*\).*/\1/p' <<< "$last")
  rate=$(( ${execs:-0} / (elapsed > 0 ? elapsed : 1) ))
  findings=$(find "$artifacts" -type f ! -name 'slow-unit-*' | wc -l)
  slow=$(find "$artifacts" -type f -name 'slow-unit-*' | wc -l)
  line="$t: ${elapsed} s, ${execs:-?} execs (${rate}/s), cov ${cov:-?}, ft ${ft:-?}, corpus ${corp:-?}, findings $findings, slow units $slow, exit $rc"
  echo "fuzz.sh: $line"
  summary+=("$line")
  if [ "$rc" != "0" ] || [ "$findings" != "0" ]; then
    failed=1
    echo "fuzz.sh: $t: FINDING; log tail ($log):" >&2
    grep -E 'ERROR|runtime error|invariant|SUMMARY|Test unit written' "$log" | head -n 20 >&2 || true
  fi
done

echo "fuzz.sh: summary (${SECONDS_PER_TARGET} s per target, $(( $(date +%s) - start )) s in all)"
printf '  %s\n' "${summary[@]}"
exit "$failed"
