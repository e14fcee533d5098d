#!/usr/bin/env bash
# Soak: densik-server under a mixed closed-loop load, its resident memory sampled every second.
#
#   scripts/soak.sh [SECONDS]     (default 300)
#
# Starts densik-server on a free local port (127.0.0.1, port 0: the kernel picks it), then runs
# three densik-loadtest processes at once for SECONDS: Solve by map_id (ABC, 4 in flight),
# SolveBatch by map_id (200 targets, 1 in flight) and SolveStream (2 sessions), all against
# the first shared benchmark map. VmRSS of the server (/proc/PID/status) is sampled every
# second. The first WARMUP seconds (default: a fifth of the run, at least 5 s) are warm-up; the
# run passes when the RSS at the end (mean of the last W samples, W = 5% of the run and at
# least 3) is less than 1% above the RSS after warm-up (mean of the W samples from WARMUP on),
# no call failed, and the server exits 0 on SIGTERM. Exits non-zero otherwise.
#
# Binaries: DENSIK_SERVER, DENSIK_LOADTEST and DENSIK_HEALTH_PROBE, else BUILD_DIR (default
# build/dev)/server/..., .../client/densik-loadtest and .../client/tools/densik-health-probe. Output in SOAK_DIR (default BUILD_DIR/soak): server.log, rss.csv
# (second,kB), loadtest-*.json, soak.json. Every run is bounded: each load test by --duration
# and --time-limit, the script by SECONDS + 60 s.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
DURATION=${1:-300}
BUILD_DIR=${BUILD_DIR:-$ROOT/build/dev}
SERVER=${DENSIK_SERVER:-$BUILD_DIR/server/densik-server}
LOADTEST=${DENSIK_LOADTEST:-$BUILD_DIR/client/densik-loadtest}
HEALTH_PROBE=${DENSIK_HEALTH_PROBE:-$BUILD_DIR/client/tools/densik-health-probe}
SOAK_DIR=${SOAK_DIR:-$BUILD_DIR/soak}
WARMUP=${WARMUP:-$(( DURATION / 5 > 5 ? DURATION / 5 : 5 ))}
MAP=$ROOT/tests/data/bench/map_1000.yaml
for bin in "$SERVER" "$LOADTEST" "$HEALTH_PROBE"; do
  [ -x "$bin" ] || { echo "soak.sh: $bin not found (build first, or set DENSIK_SERVER/DENSIK_LOADTEST/DENSIK_HEALTH_PROBE)" >&2; exit 2; }
done
if [ "$DURATION" -lt $(( WARMUP + 6 )) ]; then
  echo "soak.sh: $DURATION s is too short for a warm-up of $WARMUP s" >&2
  exit 2
fi
mkdir -p "$SOAK_DIR"
rm -f "$SOAK_DIR"/loadtest-*.json "$SOAK_DIR/rss.csv" "$SOAK_DIR/soak.json"

PIDS=()
cleanup() {
  for pid in "${PIDS[@]}"; do kill -TERM "$pid" 2> /dev/null || true; done
}
trap cleanup EXIT

"$SERVER" --listen 127.0.0.1:0 --metrics "" --threads 2 --cache-dir "$SOAK_DIR/cache" \
  --log-level info > "$SOAK_DIR/server.log" 2>&1 &
SERVER_PID=$!
PIDS+=("$SERVER_PID")
# The first log line names the port the kernel picked: "listening on 127.0.0.1:0 (port N)" (or
# "(port N, plaintext)").
PORT=""
for _ in $(seq 1 600); do
  PORT=$(sed -n 's/.*listening on .* (port \([0-9]*\)[,)].*/\1/p' "$SOAK_DIR/server.log" | head -n 1)
  [ -n "$PORT" ] && break
  kill -0 "$SERVER_PID" 2> /dev/null || { echo "soak.sh: densik-server exited" >&2; cat "$SOAK_DIR/server.log" >&2; exit 1; }
  sleep 0.1
done
[ -n "$PORT" ] || { echo "soak.sh: densik-server is not listening" >&2; exit 1; }
ADDR=127.0.0.1:$PORT
"$HEALTH_PROBE" --server "$ADDR" --timeout 60 > /dev/null

common=(--server "$ADDR" --duration "$DURATION" --time-limit "$(( DURATION + 30 ))" --timeout 30
        --quiet --map "$MAP")
"$LOADTEST" "${common[@]}" --method solve --avoidance ABC --concurrency 4 \
  --json "$SOAK_DIR/loadtest-solve.json" > "$SOAK_DIR/loadtest-solve.txt" 2>&1 &
PIDS+=("$!"); LOAD_PIDS=("$!")
"$LOADTEST" "${common[@]}" --method batch --batch-size 200 --concurrency 1 \
  --json "$SOAK_DIR/loadtest-batch.json" > "$SOAK_DIR/loadtest-batch.txt" 2>&1 &
PIDS+=("$!"); LOAD_PIDS+=("$!")
"$LOADTEST" "${common[@]}" --method stream --concurrency 2 \
  --json "$SOAK_DIR/loadtest-stream.json" > "$SOAK_DIR/loadtest-stream.txt" 2>&1 &
PIDS+=("$!"); LOAD_PIDS+=("$!")

echo "soak.sh: densik-server (pid $SERVER_PID) on $ADDR, mixed load for $DURATION s" \
     "(warm-up $WARMUP s), RSS every second into $SOAK_DIR/rss.csv"
echo "second,rss_kb" > "$SOAK_DIR/rss.csv"
start=$(date +%s)
second=0
while :; do
  alive=0
  for pid in "${LOAD_PIDS[@]}"; do kill -0 "$pid" 2> /dev/null && alive=1; done
  [ "$alive" = 1 ] || break
  [ $(( $(date +%s) - start )) -le $(( DURATION + 60 )) ] || { echo "soak.sh: load did not end" >&2; exit 1; }
  rss=$(awk '/^VmRSS:/ { print $2 }' "/proc/$SERVER_PID/status" 2> /dev/null || true)
  [ -n "$rss" ] || { echo "soak.sh: densik-server died" >&2; cat "$SOAK_DIR/server.log" >&2; exit 1; }
  echo "$second,$rss" >> "$SOAK_DIR/rss.csv"
  if [ $(( second % 30 )) = 0 ]; then echo "  ${second} s: RSS $rss kB"; fi
  second=$(( second + 1 ))
  sleep $(( start + second - $(date +%s) > 0 ? start + second - $(date +%s) : 0 ))
done
load_status=0
for pid in "${LOAD_PIDS[@]}"; do wait "$pid" || load_status=1; done
kill -TERM "$SERVER_PID"
server_status=0
wait "$SERVER_PID" || server_status=$?

python3 - "$SOAK_DIR" "$WARMUP" "$DURATION" "$load_status" "$server_status" << 'PY'
import json, sys, pathlib
out, warmup, duration, load_status, server_status = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
out = pathlib.Path(out)
rows = [line.split(",") for line in (out / "rss.csv").read_text().split()[1:]]
samples = [(int(s), int(kb)) for s, kb in rows]
# RSS oscillates by ~1% as the allocator trims and regrows: compare window means (5% of the
# run, at least 3 samples) right after the warm-up and at the end.
window = max(3, duration // 20)
after = [kb for s, kb in samples if warmup <= s < warmup + window]
end = [kb for s, kb in samples[-window:]]
base, last = sum(after) / len(after), sum(end) / len(end)
growth = (last - base) / base * 100
steady = [kb for s, kb in samples if s >= warmup]
errors, calls, phases = 0, 0, {}
for method in ("solve", "batch", "stream"):
    r = json.loads((out / f"loadtest-{method}.json").read_text())
    errors += r["errors"]; calls += r["count"]
    phases[method] = {"count": r["count"], "errors": r["errors"], "rps": round(r["rps"], 1),
                      "p50_us": round(r["latency_us"]["p50"], 1), "p99_us": round(r["latency_us"]["p99"], 1),
                      "codes": r["codes"]}
ok = growth < 1.0 and errors == 0 and load_status == 0 and server_status == 0
report = {"seconds": duration, "warmup_s": warmup, "window_s": window, "samples": len(samples),
          "rss_kb": {"start": samples[0][1], "after_warmup": round(base), "end": round(last),
                     "min_after_warmup": min(steady), "max_after_warmup": max(steady),
                     "peak": max(kb for _, kb in samples)},
          "growth_pct": round(growth, 3), "calls": calls, "errors": errors,
          "server_exit": server_status, "load": phases, "pass": ok}
(out / "soak.json").write_text(json.dumps(report, indent=2) + "\n")
for method, p in phases.items():
    print(f"  {method:6s}: {p['count']} calls, {p['errors']} errors, {p['rps']} calls/s, "
          f"p50 {p['p50_us']} us, p99 {p['p99_us']} us")
r = report["rss_kb"]
print(f"soak.sh: {len(samples)} RSS samples; start {r['start']} kB, after warm-up ({warmup} s, "
      f"mean of {window}) "
      f"{r['after_warmup']} kB, end {r['end']} kB: growth {growth:+.3f}% (bar < 1%); "
      f"range after warm-up {r['min_after_warmup']}-{r['max_after_warmup']} kB; "
      f"{calls} calls, {errors} errors; server exit {server_status}: {'PASS' if ok else 'FAIL'}")
sys.exit(0 if ok else 1)
PY
