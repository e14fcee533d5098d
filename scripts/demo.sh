#!/usr/bin/env bash
# The main job: builds densik and runs the paper's experiment (Table 1) on the benchmark shipped
# in tests/data/bench (five circle-field maps, 8,400 targets), first in-process with densik-sim,
# then through densik-server over gRPC: the server starts on a free local port, the script waits
# for health SERVING, densik-bench-client sends every (map, target) pair through Solve by map_id
# (checking every answer against the core solver in-process), and the server is stopped by its
# PID with SIGTERM and must exit 0.
# Then a short load test (densik-loadtest, Solve against Ping in the same run), and a run in
# metres: the paper's arm at 10 cm per module (examples/manipulators/paper-17-decimetre.yaml)
# on a base in the free space of a 6 m x 4 m room (a PNG map made by scripts/make_room_map.py),
# several targets solved through the server with densik-cli and drawn to SVG.
# Writes build/demo/table1.json, build/demo/fig6.svg, build/demo/server.json,
# build/demo/loadtest.json, build/demo/loadtest.svg, build/demo/room/*.svg and
# build/demo/server.log.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh

BUILD_DIR=${BUILD_DIR:-build/release}
JOBS=${JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DDENSIK_BUILD_TESTS=OFF > /dev/null
cmake --build "$BUILD_DIR" -j "$JOBS" \
  --target densik-sim densik-server densik-health-probe densik-bench-client densik-loadtest \
  densik-cli

OUT=build/demo
mkdir -p "$OUT"
MAPS=(tests/data/bench/map_100{0,1,2,3,4}.yaml)
TARGETS=tests/data/bench/targets.csv

echo "== in-process: densik-sim"
"$BUILD_DIR/benchmarks/densik-sim" \
  --maps "${MAPS[@]}" --targets "$TARGETS" --variants NONE,A,AB,ABC \
  --json "$OUT/table1.json" --svg "$OUT/fig6.svg"

echo
echo "== in-process: the search modes beyond the paper (balanced, the service's default; exact)"
"$BUILD_DIR/benchmarks/densik-sim" \
  --maps "${MAPS[@]}" --targets "$TARGETS" --variants ABC,BALANCED,EXACT --time-budget-ms 20 \
  --json "$OUT/search.json" --plot "$OUT/search_tradeoff.svg" | sed -n '1,7p'

echo
echo "== over gRPC: densik-server + densik-bench-client"
# A free port on the loopback interface (the kernel picks it; released just before use).
PORT=$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
ADDR=127.0.0.1:$PORT
"$BUILD_DIR/server/densik-server" --listen "$ADDR" --metrics "" --cache-dir "$OUT/cache" \
  --manipulators paper-17 --manipulator-file examples/manipulators/paper-17-decimetre.yaml \
  > "$OUT/server.log" 2>&1 &
SERVER_PID=$!
# Never leave the server behind: on any exit, stop it by its PID if it still runs.
trap 'kill -TERM "$SERVER_PID" 2>/dev/null || true' EXIT

"$BUILD_DIR/client/tools/densik-health-probe" --server "$ADDR" --timeout 30
grep -m1 'SERVING on port' "$OUT/server.log" | sed 's/^.*\] //' || true  # the log line may trail health by a moment
"$BUILD_DIR/client/tools/densik-bench-client" --server "$ADDR" \
  --maps "${MAPS[@]}" --targets "$TARGETS" --variants NONE,A,AB,ABC \
  --verify --json "$OUT/server.json"

echo
echo "== load test: densik-loadtest (Solve ABC by map_id against Ping, 3 s each, 4 in flight)"
"$BUILD_DIR/client/densik-loadtest" --server "$ADDR" --method solve --concurrency 4 \
  --duration 3 --map tests/data/bench/map_1000.yaml --compare-ping \
  --json "$OUT/loadtest.json" --svg "$OUT/loadtest.svg"

echo
echo "== in metres: paper-17-decimetre (1.7 m reach) on a base at (3.0, 1.9) in a room map (PNG)"
/usr/bin/python3 scripts/make_room_map.py "$OUT/room"
"$BUILD_DIR/client/densik-cli" --server "$ADDR" info --manipulator paper-17-decimetre | sed -n '1,6p'
# x y theta: above the table, by the pillar, the north-east, behind the base, south of the table.
for target in "4.2 2.0 0.0" "2.0 3.0 1.6" "3.8 3.2 0.8" "1.8 1.2 -2.5" "3.3 0.5 -1.2"; do
  read -r x y theta <<< "$target"
  "$BUILD_DIR/client/densik-cli" --server "$ADDR" solve --manipulator paper-17-decimetre \
    --map "$OUT/room/room.yaml" --base 3.0,1.9,0.0 --x "$x" --y "$y" --theta "$theta" \
    --svg "$OUT/room/target_${x}_${y}.svg" | sed -n '1,2p'
done

kill -TERM "$SERVER_PID"
status=0
wait "$SERVER_PID" || status=$?
trap - EXIT
tail -n 2 "$OUT/server.log" | sed 's/^.*\] //'
if [ "$status" -ne 0 ]; then
  echo "demo: densik-server exited with status $status" >&2
  exit 1
fi
echo
echo "demo: figures in $OUT/table1.json (in-process) and $OUT/server.json (over gRPC),"
echo "      load test in $OUT/loadtest.json, latency by percentile in $OUT/loadtest.svg,"
echo "      configurations drawn in $OUT/fig6.svg, search modes in $OUT/search_tradeoff.svg,"
echo "      the arm in metres in the room in $OUT/room/target_*.svg,"
echo "      server log in $OUT/server.log"
