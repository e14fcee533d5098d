# shellcheck shell=bash
# Sourced by the scripts that measure a densik-server they start on 127.0.0.1 (loadbench.sh,
# served-cachesim.sh). Needs SCRIPT (the caller's name, for messages), BUILD_DIR, SERVER and
# LOADTEST. Checks that both tools are built, makes WORK (and OUT_DIR: WORK unless set), and
# at exit stops the server in server_pid and removes the density cache in WORK/cache.
for tool in "$SERVER" "$LOADTEST"; do
  [ -x "$tool" ] || { echo "$SCRIPT: $tool not built (BUILD_DIR=$BUILD_DIR)" >&2; exit 2; }
done
WORK=$(mktemp -d)
OUT_DIR=${OUT_DIR:-$WORK}
mkdir -p "$OUT_DIR"
server_pid=""
cleanup() {
  if [ -n "$server_pid" ]; then kill "$server_pid" 2>/dev/null || true; wait "$server_pid" || true; fi
  rm -rf "$WORK/cache"
}
trap cleanup EXIT

# wait_for_server LOG PATTERN SECONDS: waits until the server in server_pid has logged PATTERN
# (exits when it has died or after SECONDS), then sets port to the port it serves on.
wait_for_server() {
  local log=$1 pattern=$2 seconds=$3
  for _ in $(seq 1 $(( seconds * 5 ))); do
    grep -q "$pattern" "$log" && break
    kill -0 "$server_pid" 2>/dev/null || { cat "$log" >&2; exit 1; }
    sleep 0.2
  done
  grep -q "$pattern" "$log" || { echo "$SCRIPT: no '$pattern' after $seconds s" >&2; exit 1; }
  # shellcheck disable=SC2034  # read by the sourcing script
  port=$(sed -n 's/.*SERVING on port \([0-9]*\).*/\1/p' "$log" | head -1)
}
