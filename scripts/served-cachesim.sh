#!/usr/bin/env bash
# What one served call costs in instructions and cache misses, Solve (ABC, by map_id) against
# Ping: densik-server runs under callgrind's cache simulation (valgrind serializes its threads
# onto one simulated core: a 32 KiB L1i and L1d and, as the last level, a 512 KiB L2 unless
# LL is set), densik-loadtest sends N calls of each method at concurrency 1 from outside the
# simulation, and the counters are zeroed before and dumped after each method's calls. The
# report gives the figures per call by the code they were counted in: densik's own, gRPC's
# (with Abseil, libc and the kernel interface), protobuf's, malloc's.
# Counts are repeatable for the same binaries, whatever else the machine is doing; they model
# no TLB, no L3 and no prefetcher, and the client's share of the caches is not in them
# (docs/BENCHMARKS.md section 4, "2026-12-16").
# Usage: scripts/served-cachesim.sh [CALLS]   (CALLS = 2000 by default; BUILD_DIR=build/release
#        by default; LL=524288,8,64 by default; OUT_DIR for the callgrind dumps, a temporary
#        directory by default). Needs valgrind (callgrind_control) and a Release build with
#        densik-server and densik-loadtest. About 3 minutes.
set -euo pipefail
cd "$(dirname "$0")/.."

CALLS=${1:-2000}
BUILD_DIR=${BUILD_DIR:-build/release}
LL=${LL:-524288,8,64}
SERVER=$BUILD_DIR/server/densik-server
LOADTEST=$BUILD_DIR/client/densik-loadtest
MAP=tests/data/bench/map_1000.yaml
command -v callgrind_control > /dev/null ||
  { echo "served-cachesim: needs valgrind (apt-get install valgrind)" >&2; exit 2; }
SCRIPT=served-cachesim
# shellcheck source=scripts/local-server.sh
source scripts/local-server.sh

# The density cache is written by a native start first: built under valgrind it would take
# minutes. The reachability table is built at every start (about 40 s under valgrind).
"$SERVER" --listen 127.0.0.1:0 --metrics "" --cache-dir "$WORK/cache" > "$WORK/native.log" 2>&1 &
server_pid=$!
wait_for_server "$WORK/native.log" "SERVING on port" 60
kill "$server_pid"
wait "$server_pid" || true

log=$WORK/server.log
valgrind --tool=callgrind --cache-sim=yes --I1=32768,8,64 --D1=32768,8,64 --LL="$LL" \
  --callgrind-out-file="$OUT_DIR/callgrind.out" \
  "$SERVER" --listen 127.0.0.1:0 --metrics "" --cache-dir "$WORK/cache" > "$log" 2>&1 &
server_pid=$!
wait_for_server "$log" "search tables ready" 180  # the reachability table: ~40 s here
run() {  # METHOD CALLS
  timeout 900 "$LOADTEST" --server "127.0.0.1:$port" --method "$1" --concurrency 1 \
    --requests "$2" --warmup 10 --map "$MAP" > "$WORK/$1.txt" 2>&1 ||
    { cat "$WORK/$1.txt" >&2; exit 1; }
}
# Warm-up: the map's upload and preparation, first-call paths.
run solve 300
run ping 300
for method in solve ping; do
  callgrind_control -z "$server_pid" > /dev/null 2>&1
  run "$method" "$CALLS"
  callgrind_control -d "$method" "$server_pid" > /dev/null 2>&1
done
kill "$server_pid"
wait "$server_pid" || true
server_pid=""

# Each dump names the method it was taken after ("Trigger: dump solve"). Each method's run
# also counts its own setup (one PutObstacleMap, a few Solves, the warm-up of 10): under 3%.
/usr/bin/python3 - "$OUT_DIR/callgrind.out" "$CALLS" "$LL" <<'PY'
import glob, re, subprocess, sys

base, calls, ll = sys.argv[1], int(sys.argv[2]) + 10, sys.argv[3]

def dump_of(method):
    # The trigger is a header line; the header ends at "events:", before the costs.
    for path in glob.glob(base + ".*"):
        with open(path) as f:
            for line in f:
                if line.startswith("events:"):
                    break
                if line.strip() == f"desc: Trigger: dump {method}":
                    return path
    sys.exit(f"served-cachesim: no callgrind dump for {method}")

EVENTS = ["Ir", "I1mr", "ILmr", "D1mr", "DLmr"]

def load(path):
    out = subprocess.run(["callgrind_annotate", "--inclusive=no", "--threshold=100",
                          "--show=" + ",".join(EVENTS), path],
                         capture_output=True, text=True, check=True).stdout
    rows = {}
    for line in out.splitlines():
        m = re.match(r"^\s*((?:[\d,]+|\.)(?:\s*\([^)]*\))?(?:\s+(?:[\d,]+|\.)(?:\s*\([^)]*\))?)*)"
                     r"\s+(\S.*)$", line)
        if not m:
            continue
        values = [0 if v == "." else int(v.replace(",", ""))
                  for v in re.findall(r"([\d,]+|\.)(?:\s*\([^)]*\))?", m.group(1))]
        if len(values) != len(EVENTS):
            continue
        rows[m.group(2)] = values
    return rows

def category(name):
    if "PROGRAM TOTALS" in name:
        return "total"
    if "clone.S:clone" in name or "pthread_create.c:start_thread" in name or \
            re.search(r"\?\?\?:0x[0-9a-f]+ \[.*libgpr", name):
        return None  # thread entry points: inclusive of everything below them
    if "densik::v1::" in name or "google::protobuf" in name or "libprotobuf" in name:
        return "protobuf"
    if "malloc" in name or "operator new" in name or "free" in name or "operator delete" in name:
        return "malloc"
    if "densik::" in name and "grpc" not in name:
        return "densik"
    return "gRPC and the rest"

per_method = {}
for method in ("Solve", "Ping"):
    sums = {}
    for name, values in load(dump_of(method.lower())).items():
        c = category(name)
        if c:
            sums[c] = [a + b / calls for a, b in zip(sums.get(c, [0.0] * 5), values)]
    per_method[method] = sums

print(f"Per call, {calls} calls of each method at concurrency 1 (L1i = L1d = 32 KiB, LL = {ll}):")
print(f"{'':10}{'code':20}" + "".join(f"{e:>9}" for e in EVENTS))
for method in ("Solve", "Ping"):
    for c in ("densik", "gRPC and the rest", "protobuf", "malloc", "total"):
        v = per_method[method].get(c, [0.0] * 5)
        print(f"{method:10}{c:20}" + "".join(f"{x:9.0f}" for x in v))
s, p = per_method["Solve"], per_method["Ping"]
grpc = "gRPC and the rest"
print(f"Solve minus Ping: {s['total'][0] - p['total'][0]:.0f} instructions and "
      f"{s['total'][2] + s['total'][4] - p['total'][2] - p['total'][4]:.0f} last-level misses "
      f"per call, of which gRPC's own code and data "
      f"{s[grpc][2] + s[grpc][4] - p[grpc][2] - p[grpc][4]:.0f}")
PY
echo "callgrind dumps in $OUT_DIR"
