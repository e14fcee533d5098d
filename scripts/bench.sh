#!/usr/bin/env bash
# Reproduces the figures of docs/BENCHMARKS.md: the paper experiment (Table 1), the search
# modes, the scaling with the number of modules, and the micro-benchmarks (the service's load
# tests: scripts/loadbench.sh). Results go to build/bench/.
# Usage: scripts/bench.sh [--quick]   (--quick: one map and 1,000 targets per map)
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=${BUILD_DIR:-build/release}
OUT=build/bench
mkdir -p "$OUT"
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DDENSIK_BUILD_TESTS=OFF > /dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)" --target densik-sim densik-microbench \
  densik-wirebench densik-coldsolve

SIM="$BUILD_DIR/benchmarks/densik-sim"
MAPS=(tests/data/bench/map_100{0,1,2,3,4}.yaml)
LIMIT=()
if [ "${1:-}" = "--quick" ]; then MAPS=(tests/data/bench/map_1000.yaml); LIMIT=(--limit 1000); fi

echo "== Table 1: paper-17 on the shared benchmark"
"$SIM" --maps "${MAPS[@]}" --targets tests/data/bench/targets.csv "${LIMIT[@]}" \
  --variants NONE,A,AB,ABC --json "$OUT/table1.json" --svg "$OUT/fig6.svg"

echo "== Search modes beside the paper's variants (docs/BENCHMARKS.md section 5)"
"$SIM" --maps "${MAPS[@]}" --targets tests/data/bench/targets.csv "${LIMIT[@]}" \
  --variants ABC,BEAM16,BALANCED,DFS2048,EXACT,EXACT-SERIAL,EXACT-FREE --time-budget-ms 0 \
  --by-verdict --json "$OUT/search.json" --plot "$OUT/search_tradeoff.svg"
echo "== The same without a budget on random targets over five random circle fields"
"$SIM" --circles 5 --seed 3000 --random-targets 8400 "${LIMIT[@]}" \
  --variants BALANCED,DFS2048,EXACT,EXACT-SERIAL,EXACT-FREE --time-budget-ms 0 --by-verdict \
  --json "$OUT/search_random.json"

echo "== Scaling with the number of modules (map_1000)"
for p in 8 17 24 32; do
  "$SIM" --modules "$p" --maps tests/data/bench/map_1000.yaml \
    --targets tests/data/bench/targets.csv "${LIMIT[@]}" --json "$OUT/scaling_$p.json" |
    sed -n '1,6p'
done

echo "== Micro-benchmarks"
"$BUILD_DIR/benchmarks/densik-microbench" --benchmark_repetitions=5 \
  --benchmark_report_aggregates_only=true --benchmark_out="$OUT/microbench.json" \
  --benchmark_out_format=json

echo "== A Solve answer's encoding and decoding (densik-wirebench)"
"$BUILD_DIR/benchmarks/densik-wirebench" --benchmark_repetitions=5 \
  --benchmark_report_aggregates_only=true --benchmark_out="$OUT/wirebench.json" \
  --benchmark_out_format=json

echo "== Greedy ABC solves on cold caches (densik-coldsolve)"
COLD="$BUILD_DIR/benchmarks/densik-coldsolve"
"$COLD" --solves 2000
if command -v valgrind > /dev/null && [ "${1:-}" != "--quick" ]; then
  # Read misses of one cold solve: the difference of 1200 and 200 solves, over 1000.
  for n in 200 1200; do
    valgrind --tool=cachegrind --cache-sim=yes --D1=49152,12,64 --LL=2097152,16,64 \
      --I1=32768,8,64 --cachegrind-out-file=/dev/null "$COLD" --solves "$n" \
      > "$OUT/coldsolve-cachegrind-$n.txt" 2>&1
  done
  rd() { sed -n "s/.*$1 *misses: *[0-9,]* *( *\([0-9,]*\) rd.*/\1/p" "$2" | tr -d ,; }
  for level in D1 LLd; do
    a=$(rd "$level" "$OUT/coldsolve-cachegrind-200.txt")
    b=$(rd "$level" "$OUT/coldsolve-cachegrind-1200.txt")
    echo "$level read misses per cold solve: $(( (b - a) / 1000 ))"
  done
fi
