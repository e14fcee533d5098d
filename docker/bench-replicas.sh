#!/usr/bin/env bash
# Throughput of Solve through one round_robin densik::Client (densik-loadtest) over 1, 2 and 3
# densik-server processes on 127.0.0.1, and, when the image exists, the container against the
# bare process. Prints one line per run; JSON per run in $OUT.
#
# Usage: docker/bench-replicas.sh BUILD_DIR   (e.g. build/replicas; needs densik-server and
#        densik-loadtest built there)  RUN_SECONDS=5 CONCURRENCY=8 IMAGE=localhost/densik:test
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:?usage: docker/bench-replicas.sh BUILD_DIR}
SECONDS_PER_RUN=${RUN_SECONDS:-5}
CONCURRENCY=${CONCURRENCY:-8}
IMAGE=${IMAGE:-localhost/densik:test}
OUT=${OUT:-$(mktemp -d /tmp/densik-bench-replicas.XXXXXX)}
CACHE=$OUT/cache
export CONTAINERS_CONF=${CONTAINERS_CONF:-$PWD/docker/containers.conf}
SERVER=$BUILD/server/densik-server
LOADTEST=$BUILD/client/densik-loadtest
CLI=$BUILD/client/densik-cli
# The obstacles of every call, by map_id, put on every replica first so that no measured call
# pays for an upload (densik-loadtest's calls would upload it on NOT_FOUND).
MAP=${MAP:-tests/data/bench/map_1000.yaml}

free_ports() {
  python3 -c 'import socket,sys
s=[socket.socket() for _ in range(int(sys.argv[1]))]
[x.bind(("127.0.0.1",0)) for x in s]; print(" ".join(str(x.getsockname()[1]) for x in s))' "$1"
}
wait_serving() {  # bounded: 20 s
  for _ in $(seq 1 400); do "$CLI" --server "$1" --timeout 1 health > /dev/null 2>&1 && return 0; sleep 0.05; done
  echo "not SERVING: $1" >&2; return 1
}
load() {  # label target
  "$LOADTEST" --server "$2" --method solve --concurrency "$CONCURRENCY" --duration "$SECONDS_PER_RUN" \
    --time-limit $((SECONDS_PER_RUN + 30)) --max-requests 5000000 --warmup 2000 --map "$MAP" \
    --compare-ping --quiet --json "$OUT/$1.json" > "$OUT/$1.txt" 2>&1
  python3 - "$OUT/$1.json" "$1" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); p = r.get("ping", {})
l = r["latency_us"]; pl = p.get("latency_us", {})
print(f"{sys.argv[2]:>10}: solve {r['rps']:8.0f}/s  p50 {l['p50']:6.0f} us  p99 {l['p99']:6.0f} us"
      f"  errors {r['errors']}   ping {p.get('rps', 0):8.0f}/s  p50 {pl.get('p50', 0):6.0f} us")
PY
}

pids=()
stop_all() { for p in "${pids[@]}"; do kill -TERM "$p" 2> /dev/null || true; done; wait 2> /dev/null || true; pids=(); }
trap 'stop_all; podman rm -f -t 5 densik-bench-$$ > /dev/null 2>&1 || true' EXIT

mkdir -p "$CACHE"
read -r -a ports <<< "$(free_ports 6)"
# The first fills the density cache, the others load it.
for i in 0 1 2; do
  "$SERVER" --listen "127.0.0.1:${ports[$i]}" --metrics "127.0.0.1:${ports[$((i + 3))]}" \
    --cache-dir "$CACHE" --threads 1 --log-level warn > "$OUT/server-$i.log" 2>&1 &
  pids+=($!)
  wait_serving "127.0.0.1:${ports[$i]}"
  "$CLI" --server "127.0.0.1:${ports[$i]}" put-map "$MAP" > /dev/null
done
echo "$(nproc) cores, $CONCURRENCY calls in flight, ${SECONDS_PER_RUN} s per run, map $MAP, ABC"
load 1-replica "127.0.0.1:${ports[0]}"
load 2-replicas "ipv4:127.0.0.1:${ports[0]},127.0.0.1:${ports[1]}"
load 3-replicas "ipv4:127.0.0.1:${ports[0]},127.0.0.1:${ports[1]},127.0.0.1:${ports[2]}"
stop_all

if podman image exists "$IMAGE" 2> /dev/null; then
  # The same server in the container: published port (netns + port forwarding) and host network.
  read -r -a ports <<< "$(free_ports 2)"
  "$SERVER" --listen "127.0.0.1:${ports[0]}" --metrics "" --cache-dir "$CACHE" --threads 2 \
    --log-level warn > "$OUT/bare.log" 2>&1 &
  pids+=($!)
  wait_serving "127.0.0.1:${ports[0]}"
  load bare "127.0.0.1:${ports[0]}"
  stop_all
  podman run -d --name "densik-bench-$$" -p "127.0.0.1:${ports[1]}:50051" "$IMAGE" \
    --threads 2 --log-level warn > /dev/null 2>&1
  wait_serving "127.0.0.1:${ports[1]}"
  load container "127.0.0.1:${ports[1]}"
  podman rm -f -t 15 "densik-bench-$$" > /dev/null 2>&1
  # The ENTRYPOINT's --listen cannot be given twice (CLI11 refuses): replace the entrypoint.
  podman run -d --name "densik-bench-$$" --network host --entrypoint densik-server "$IMAGE" \
    --listen "127.0.0.1:${ports[1]}" --metrics "" --cache-dir /var/cache/densik --threads 2 \
    --log-level warn > /dev/null 2>&1
  wait_serving "127.0.0.1:${ports[1]}"
  load host-net "127.0.0.1:${ports[1]}"
  podman rm -f -t 15 "densik-bench-$$" > /dev/null 2>&1
fi
echo "JSON and logs: $OUT"
