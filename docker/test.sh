#!/usr/bin/env bash
# The container check: builds docker/Dockerfile with podman, runs the image on a local port,
# waits for health SERVING, loads it with densik-loadtest for a few seconds, requires zero
# errors, removes the container. Then rolling restarts (issue 24): three replicas, each with a
# volume on its --cache-dir, behind one round_robin densik-loadtest; each replaced in turn
# (podman stop: SIGTERM, drain; then podman kill: SIGKILL) by a container on the same port and
# volume, until healthy; the load must report zero errors.
#
# This machine has no Docker engine; podman needs three adjustments (docker/README.md): a
# base image made locally with debootstrap and tagged docker.io/library/debian:bookworm (built
# here when missing, --pull=never), runc as the runtime, and lowered default ulimits, both in
# docker/containers.conf through CONTAINERS_CONF. The Dockerfile stays a plain one.
#
# Usage: docker/test.sh                 (as root; installs podman & co. when missing)
#   IMAGE=localhost/densik:test  PORT=<free>  LOAD_SECONDS=5  BUILD_JOBS=<cores>
#   LOADTEST=<a host densik-loadtest> (default: the image's own, in a host-network container)
#   BASE_ONLY=1: only make sure the base image exists.  SKIP_BUILD=1: use $IMAGE as it is.
#   ROLL_SECONDS=40: the rolling load's bound (the replacements must end within it).
#   REQUIRE_NO_REUPLOAD=1: the rolling load must upload no map (replicas that keep their maps).
#   PRUNE=1: afterwards, remove the dangling images of earlier builds (each build leaves its
#   ~820 MB builder stage behind as the next build's cache; pruning costs the next build its
#   apt layers, about a minute).
set -euo pipefail
cd "$(dirname "$0")/.."

IMAGE=${IMAGE:-localhost/densik:test}
BASE_IMAGE=docker.io/library/debian:bookworm
LOAD_SECONDS=${LOAD_SECONDS:-5}
NAME=densik-test-$$
export CONTAINERS_CONF=${CONTAINERS_CONF:-$PWD/docker/containers.conf}

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
t0=$(date +%s.%N)
elapsed() { printf '%.1f' "$(echo "$(date +%s.%N) - $t0" | bc)"; }
log() { echo "docker/test.sh [$(elapsed) s] $*"; }

# ---- tools -----------------------------------------------------------------------------------
PACKAGES=(podman buildah debootstrap runc fuse-overlayfs uidmap slirp4netns
          containernetworking-plugins bc)
missing=()
for pkg in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" ||
    missing+=("$pkg")
done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "docker/test.sh: installing ${missing[*]}"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
PODMAN="$SUDO podman"

# ---- base image ------------------------------------------------------------------------------
if ! $PODMAN image exists "$BASE_IMAGE"; then
  log "no $BASE_IMAGE: debootstrapping one (minbase bookworm)"
  rootfs=$(mktemp -d /var/tmp/densik-bookworm.XXXXXX)
  trap '$SUDO rm -rf "$rootfs"' EXIT
  mirror=$(sed -n 's/^URIs: *\(http[^ ]*debian\)$/\1/p' /etc/apt/sources.list.d/debian.sources \
             2>/dev/null | head -1)
  $SUDO debootstrap --variant=minbase bookworm "$rootfs" "${mirror:-http://deb.debian.org/debian}" \
    > /tmp/densik-debootstrap.log 2>&1 || { tail -20 /tmp/densik-debootstrap.log; exit 1; }
  # Like the official image: apt keeps no package caches (its docker-clean setting).
  printf '%s\n' \
    'DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/*.bin || true"; };' \
    'APT::Update::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/*.bin || true"; };' \
    'Dir::Cache::pkgcache ""; Dir::Cache::srcpkgcache "";' |
    $SUDO tee "$rootfs/etc/apt/apt.conf.d/docker-clean" > /dev/null
  $SUDO rm -rf "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/cache/apt/*.bin \
    "$rootfs"/var/lib/apt/lists/*
  $SUDO tar -C "$rootfs" -c . | $PODMAN import - localhost/bookworm-minbase:local
  $PODMAN tag localhost/bookworm-minbase:local "$BASE_IMAGE"
  $SUDO rm -rf "$rootfs"
  trap - EXIT
  log "base image $BASE_IMAGE ready"
fi
if [ "${BASE_ONLY:-0}" = "1" ]; then exit 0; fi

# ---- image -----------------------------------------------------------------------------------
if [ "${SKIP_BUILD:-0}" != "1" ]; then
log "building $IMAGE from docker/Dockerfile"
build_start=$(date +%s.%N)
$PODMAN build --pull=never --format docker --build-arg BUILD_JOBS="${BUILD_JOBS:-}" -f docker/Dockerfile -t "$IMAGE" . > /tmp/densik-image-build.log 2>&1 ||
  { tail -40 /tmp/densik-image-build.log; exit 1; }
log "image built in $(printf '%.1f' "$(echo "$(date +%s.%N) - $build_start" | bc)") s," \
    "$($PODMAN image inspect "$IMAGE" --format '{{.Size}}' | awk '{printf "%.1f MB", $1/1e6}')"

# The runtime stage must hold no compiler and no -dev package.
found=$($PODMAN run --rm --no-healthcheck --entrypoint /bin/sh "$IMAGE" -c \
  'for t in cc c++ gcc g++ clang cmake ninja make protoc ld; do command -v "$t"; done;
   dpkg-query -W -f="\${Package}\n" | grep -E -- "-dev(:|$)"; true')
if [ -n "$found" ]; then
  echo "$found" >&2
  echo "docker/test.sh: FAIL: the runtime image holds build tools or -dev packages" >&2
  exit 1
fi
fi

# ---- run, health, load -----------------------------------------------------------------------
if [ -z "${PORT:-}" ]; then
  PORT=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
fi
OUT=$(mktemp -d /tmp/densik-container-test.XXXXXX)
chmod 0777 "$OUT"  # the load test's container runs as the image's non-root user
cleanup() { $PODMAN rm -f -t 5 "$NAME" > /dev/null 2>&1 || true; rm -rf "$OUT"; }
trap cleanup EXIT
# podman runs HEALTHCHECKs from systemd timers, which this machine lacks (it says so on
# stderr); `podman healthcheck run` runs the image's HEALTHCHECK (densik-cli health) on demand.
quiet_systemd() { grep -v "systemd connection" >&2 || true; }
run_start=$(date +%s.%N)
$PODMAN run -d --name "$NAME" -p "127.0.0.1:$PORT:50051" "$IMAGE" > /dev/null 2> >(quiet_systemd)
serving=""
give_up=$(( $(date +%s) + 20 ))
while [ "$(date +%s)" -lt "$give_up" ]; do
  if $PODMAN healthcheck run "$NAME" > /dev/null 2>&1; then
    serving=$(printf '%.2f' "$(echo "$(date +%s.%N) - $run_start" | bc)")
    break
  fi
  sleep 0.05
done
if [ -z "$serving" ]; then
  echo "docker/test.sh: FAIL: the container's HEALTHCHECK did not pass within 20 s" >&2
  $PODMAN logs "$NAME" | tail -20
  exit 1
fi
log "container healthy (SERVING) $serving s after podman run started (podman's own start-up included)"
$PODMAN logs "$NAME" 2>&1 | grep -m1 "SERVING on port" || true

# The load through the published port: a host densik-loadtest when given, else the image's own
# in a second container on the host's network.
log "densik-loadtest solve, ${LOAD_SECONDS} s, 4 in flight, with Ping"
if [ -n "${LOADTEST:-}" ]; then
  "$LOADTEST" --server "127.0.0.1:$PORT" --method solve --concurrency 4 \
    --duration "$LOAD_SECONDS" --time-limit $((LOAD_SECONDS + 20)) --max-requests 2000000 \
    --circles 12 --compare-ping --quiet --json "$OUT/load.json"
else
  $PODMAN run --rm --no-healthcheck --network host -v "$OUT:/out" --entrypoint densik-loadtest "$IMAGE" \
    --server "127.0.0.1:$PORT" --method solve --concurrency 4 \
    --duration "$LOAD_SECONDS" --time-limit $((LOAD_SECONDS + 20)) --max-requests 2000000 \
    --circles 12 --compare-ping --quiet --json /out/load.json
fi
# densik-loadtest exits non-zero on any failed call; check the JSON as well.
python3 - "$OUT/load.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
bad = r["errors"] + r.get("ping", {}).get("errors", 0)
print(f"solve: {r['count']} calls, {r['rps']:.0f}/s, p50 {r['latency_us']['p50']:.0f} us, "
      f"p99 {r['latency_us']['p99']:.0f} us, errors {r['errors']}; codes {r['codes']}")
sys.exit(1 if bad or r["count"] == 0 else 0)
PY

log "stopping the container (SIGTERM, drain)"
$PODMAN stop -t 15 "$NAME" > /dev/null 2> >(quiet_systemd)
$PODMAN logs "$NAME" 2>&1 | grep -E "draining|stopped after" || true
cleanup

# ---- rolling restarts: three replicas, each replaced in turn under load -----------------------
read -r -a RPORTS <<< "$(python3 -c 'import socket
s=[socket.socket() for _ in range(3)]; [x.bind(("127.0.0.1",0)) for x in s]
print(" ".join(str(x.getsockname()[1]) for x in s))')"
OUT=$(mktemp -d /tmp/densik-container-test.XXXXXX)
chmod 0777 "$OUT"
LOAD_PID=""
cleanup() {
  [ -n "$LOAD_PID" ] && kill "$LOAD_PID" 2> /dev/null || true
  for i in 0 1 2; do
    $PODMAN rm -f -t 5 "$NAME-r$i" > /dev/null 2>&1 || true
    $PODMAN volume rm -f "$NAME-cache-$i" > /dev/null 2>&1 || true
  done
  rm -rf "$OUT"
}
# Replica i on its port, its named volume on the cache folder (filled from the image's density
# cache at first use, kept across replacements); waits for health (bounded: 20 s).
start_replica() {
  $PODMAN run -d --name "$NAME-r$1" -p "127.0.0.1:${RPORTS[$1]}:50051" \
    -v "$NAME-cache-$1:/var/cache/densik" "$IMAGE" > /dev/null 2> >(quiet_systemd)
  for _ in $(seq 1 400); do
    $PODMAN healthcheck run "$NAME-r$1" > /dev/null 2>&1 && return 0
    sleep 0.05
  done
  echo "docker/test.sh: FAIL: replica $1 not healthy within 20 s" >&2
  $PODMAN logs "$NAME-r$1" 2>&1 | tail -20
  return 1
}
for i in 0 1 2; do start_replica "$i"; done
ROLL_TARGET="ipv4:127.0.0.1:${RPORTS[0]},127.0.0.1:${RPORTS[1]},127.0.0.1:${RPORTS[2]}"
ROLL_SECONDS=${ROLL_SECONDS:-40}
log "rolling restarts under densik-loadtest solve (8 in flight over $ROLL_TARGET)"
ROLL_ARGS=(--server "$ROLL_TARGET" --method solve --concurrency 8 --duration "$ROLL_SECONDS"
           --time-limit $((ROLL_SECONDS + 20)) --max-requests 50000000 --timeout 10
           --circles 12 --quiet)
# The load tester on the host (LOADTEST=path) or from the image; args, then the JSON's name.
run_load() {
  local json=$1
  shift
  if [ -n "${LOADTEST:-}" ]; then
    "$LOADTEST" "$@" --json "$OUT/$json" > "$OUT/${json%.json}.txt" 2>&1
  else
    $PODMAN run --rm --no-healthcheck --network host -v "$OUT:/out" --entrypoint densik-loadtest \
      "$IMAGE" "$@" --json "/out/$json" > "$OUT/${json%.json}.txt" 2>&1
  fi
}
# A short load first gives every replica every map, as in steady state: the replacements' own
# recoveries then show whether they read the maps back from their volumes.
WARM_ARGS=("${ROLL_ARGS[@]}")
WARM_ARGS[7]=3  # --duration
run_load warm.json "${WARM_ARGS[@]}" || true
run_load roll.json "${ROLL_ARGS[@]}" &
LOAD_PID=$!
sleep 3
for how in stop kill; do
  for i in 0 1 2; do
    if [ "$how" = stop ]; then
      $PODMAN stop -t 15 "$NAME-r$i" > /dev/null 2> >(quiet_systemd)  # SIGTERM: drain
    else
      $PODMAN kill -s KILL "$NAME-r$i" > /dev/null 2> >(quiet_systemd)
    fi
    $PODMAN rm -f "$NAME-r$i" > /dev/null 2>&1
    start_replica "$i"
    log "replica $i replaced ($how) on port ${RPORTS[$i]}"
    sleep 0.5
  done
done
if ! kill -0 "$LOAD_PID" 2> /dev/null; then
  echo "docker/test.sh: FAIL: the load ended before the replacements did (raise ROLL_SECONDS)" >&2
  exit 1
fi
wait "$LOAD_PID" || true  # its fixed duration, bounded by --time-limit
LOAD_PID=""
python3 - "$OUT/roll.json" "${REQUIRE_NO_REUPLOAD:-0}" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); rec = r["recoveries"]
print(f"rolling: {r['count']} calls, errors {r['errors']}, codes {r['codes']}; recovered "
      f"{rec['calls']} calls: {rec['map_uploads']} map uploads, {rec['map_inline']} inline, "
      f"{rec['retries']} retries")
bad = r["errors"] or r["count"] == 0 or (sys.argv[2] == "1" and rec["map_uploads"] > 0)
sys.exit(1 if bad else 0)
PY
cleanup
trap - EXIT
if [ "${PRUNE:-0}" = "1" ]; then $PODMAN image prune -f > /dev/null; fi
log "PASS"
