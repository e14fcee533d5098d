#!/usr/bin/env bash
# The load tests of docs/BENCHMARKS.md section 4 against a local densik-server: Solve (ABC, by
# map_id) against Ping at concurrency 1 and with 32 in flight (--compare-ping: both methods in
# the same run, alternating), then SolveBatch. Each run starts a fresh server on 127.0.0.1 and
# waits for its search tables: their build (about 1 s of CPU right after SERVING) would
# otherwise compete with the first second of load on a two-core machine and the figures would
# not be the steady state's.
# Usage: scripts/loadbench.sh [RUNS]   (ends with each bar against the median over the runs;
#        RUNS = 1 by default; BUILD_DIR=build/release by default,
#        OUT_DIR for the JSON reports, a temporary directory by default)
# Needs a Release build with the server and client: cmake -B build/release -G Ninja
# -DCMAKE_BUILD_TYPE=Release && ninja -C build/release densik-server densik-loadtest
set -euo pipefail
cd "$(dirname "$0")/.."

RUNS=${1:-1}
BUILD_DIR=${BUILD_DIR:-build/release}
SERVER=$BUILD_DIR/server/densik-server
LOADTEST=$BUILD_DIR/client/densik-loadtest
MAP=tests/data/bench/map_1000.yaml
SCRIPT=loadbench
# shellcheck source=scripts/local-server.sh
source scripts/local-server.sh

for run in $(seq 1 "$RUNS"); do
  log=$WORK/server-$run.log
  "$SERVER" --listen 127.0.0.1:0 --metrics "" --cache-dir "$WORK/cache" >"$log" 2>&1 &
  server_pid=$!
  wait_for_server "$log" "search tables ready" 60  # their build competes with the load
  target=127.0.0.1:$port
  echo "== run $run of $RUNS (server pid $server_pid, port $port, load $(cut -d' ' -f1 /proc/loadavg))"
  timeout 300 "$LOADTEST" --server "$target" --method solve --concurrency 1 --requests 10000 \
    --warmup 500 --map "$MAP" --compare-ping --json "$OUT_DIR/c1-$run.json" 2>>"$OUT_DIR/progress.log" |
    grep -E "Ping's throughput" | sed 's/^/concurrency 1:  /'
  timeout 120 "$LOADTEST" --server "$target" --method solve --concurrency 32 --duration 6 \
    --warmup 1000 --map "$MAP" --compare-ping --json "$OUT_DIR/c32-$run.json" 2>>"$OUT_DIR/progress.log" |
    grep -E "Ping's throughput" | sed 's/^/32 in flight:   /'
  timeout 300 "$LOADTEST" --server "$target" --method batch --concurrency 2 --batch-size 1000 \
    --requests 60 --warmup 4 --map "$MAP" --json "$OUT_DIR/batch-$run.json" 2>>"$OUT_DIR/progress.log" |
    grep -E "Targets/sec" | sed 's/^ */SolveBatch:     /'
  kill "$server_pid"
  wait "$server_pid" || true
  server_pid=""
done
# The issue's bars against the median over the runs (one run's ratio moves by more from one
# window to the next on a shared two-core host than most changes do).
/usr/bin/python3 - "$OUT_DIR" "$RUNS" <<'PY'
import json, statistics, sys
out, runs = sys.argv[1], int(sys.argv[2])
def load(kind):
    return [json.load(open(f"{out}/{kind}-{r}.json")) for r in range(1, runs + 1)]
c1, c32, batch = load("c1"), load("c32"), load("batch")
def values_of(reports, *keys):
    """One figure of every run's report, found by its path of keys."""
    def get(d):
        for key in keys:
            d = d[key]
        return d
    return [get(d) for d in reports]
rows = [
    ("c1 Solve/Ping p50", values_of(c1, "ratio", "p50"), "<=", 1.15),
    ("c1 Solve/Ping p99", values_of(c1, "ratio", "p99"), "<=", 1.3),
    ("32 in flight, Solve/Ping calls/s", values_of(c32, "ratio", "rps"), ">=", 0.85),
    ("SolveBatch targets/s", values_of(batch, "targets_per_s"), ">=", 150000),
]
print(f"== median of {runs} run(s) against the bars (docs/BENCHMARKS.md section 4)")
for name, values, op, bar in rows:
    show = (lambda v: f"{v:,.0f}") if bar > 100 else (lambda v: f"{v:.3f}")
    median = statistics.median(values)
    met = median <= bar if op == "<=" else median >= bar
    spread = f" (runs {show(min(values))} to {show(max(values))})" if runs > 1 else ""
    print(f"{name:33s} {show(median):>8s}  bar {op} {show(bar)}: {'met' if met else 'NOT met'}{spread}")
# The absolute figures behind the ratios: a ratio moves with Ping's own latency (the host's
# noise), and comparing two windows needs both.
def median_of(reports, *keys):
    return statistics.median(values_of(reports, *keys))
print("medians of the same runs: c1 p50 Solve {:.1f} / Ping {:.1f} us (server-side solve "
      "{:.1f} us on average); 32 in flight Solve {:,.0f} / Ping {:,.0f} calls/s".format(
          median_of(c1, "latency_us", "p50"), median_of(c1, "ping", "latency_us", "p50"),
          median_of(c1, "server_mean_us"), median_of(c32, "rps"), median_of(c32, "ping", "rps")))
PY
echo "JSON reports in $OUT_DIR"
