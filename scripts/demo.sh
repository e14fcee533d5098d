#!/usr/bin/env bash
# The main job: builds densik and runs the paper's experiment (Table 1) with densik-sim on the
# benchmark shipped in tests/data/bench (five circle-field maps, 8,400 targets).
# Writes build/demo/table1.json and build/demo/fig6.svg.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh

BUILD_DIR=${BUILD_DIR:-build/release}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DDENSIK_BUILD_TESTS=OFF > /dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)" --target densik-sim

OUT=build/demo
mkdir -p "$OUT"
"$BUILD_DIR/benchmarks/densik-sim" \
  --maps tests/data/bench/map_100{0,1,2,3,4}.yaml \
  --targets tests/data/bench/targets.csv \
  --variants NONE,A,AB,ABC \
  --json "$OUT/table1.json" --svg "$OUT/fig6.svg"
echo
echo "demo: figures in $OUT/table1.json, configurations drawn in $OUT/fig6.svg"
