#!/usr/bin/env bash
# Installs what is missing, configures, builds (warnings are errors) and runs every test.
#   stage 1: the whole project, Release, every test (ctest)
#   stage 2: the whole test suite (core, server, client, fuzz replays) under AddressSanitizer +
#            UndefinedBehaviorSanitizer: clang++ with DENSIK_FUZZ=ON, so that the same build
#            also holds the libFuzzer targets of stage 4; benchmarks off
#   stage 3: ThreadSanitizer (g++, tests/tsan.supp): first the canary (tests/tsan: a race in a
#            gRPC handler must be reported, its locked twin must not), then the core tests
#            (threaded density build, concurrent solves) and the server and client suites
#            (integration, client, replicas, reliability, security) with
#            tests/tsan/grpc_annotations.cc, which shows TSan the synchronization inside
#            Debian's uninstrumented gRPC and Abseil; not the soak or Kill9Test (too slow
#            under TSan; see below)
#   stage 4: a short fuzz run of every target (scripts/fuzz.sh, FUZZ_SECONDS per target, 20 s)
#            in the stage 2 build
#   stage 5: the container check (docker/test.sh: podman build of docker/Dockerfile, run, load)
# Usage: scripts/test.sh   (BUILD_DIR=build/ci by default; SKIP_SANITIZERS=1 skips stage 2,
#        SKIP_TSAN=1 stage 3, SKIP_FUZZ=1 stage 4, SKIP_CONTAINER=1 stage 5; stage 4 needs
#        stage 2's build and is skipped with it; stage 5 needs root or sudo and Debian's mirror)
# Prints each stage's time and a summary at the end.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh

BUILD_DIR=${BUILD_DIR:-build/ci}
JOBS=${JOBS:-$(nproc)}
start=$(date +%s)
times=()
stage_start=$start
# Records the time of the stage that just ended.
stage_done() {
  local now
  now=$(date +%s)
  times+=("$1: $(( now - stage_start )) s")
  echo "== $1 took $(( now - stage_start )) s"
  stage_start=$now
}

echo "== format: clang-format --dry-run over every tracked C++ source"
if command -v git > /dev/null && git rev-parse --is-inside-work-tree > /dev/null 2>&1; then
  git ls-files -z '*.cc' '*.h' | xargs -0 -r clang-format --dry-run --Werror
fi
stage_done "format"

echo "== stage 1: build and test (Release, -Werror)"
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DDENSIK_WERROR=ON
cmake --build "$BUILD_DIR" -j "$JOBS"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" --timeout 600
stage_done "stage 1 (Release)"

# Shared by the sanitizer stages. The install test (tests/client/install_consumer.cmake)
# builds a plain consumer against the installed, sanitized libraries, which cannot link
# without the sanitizer runtime: it checks packaging, which stage 1 covers, so it is left out.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:symbolize=1
export LSAN_OPTIONS="suppressions=$PWD/tests/lsan.supp"
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1

if [ "${SKIP_SANITIZERS:-0}" != "1" ]; then
  echo "== stage 2: every test under ASan + UBSan (clang++, benchmarks off)"
  cmake -S . -B "$BUILD_DIR-asan" -G Ninja -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDENSIK_WERROR=ON -DDENSIK_FUZZ=ON \
    -DDENSIK_BUILD_BENCHMARKS=OFF -DDENSIK_BUILD_TESTS=ON
  cmake --build "$BUILD_DIR-asan" -j "$JOBS"
  # The soak's RSS bar measures the allocator, which ASan replaces (its quarantine holds freed
  # memory on purpose): the soak runs in stage 1 only.
  ctest --test-dir "$BUILD_DIR-asan" --output-on-failure -j "$JOBS" --timeout 900 -LE 'install|soak'
  stage_done "stage 2 (ASan + UBSan)"
fi

if [ "${SKIP_TSAN:-0}" != "1" ]; then
  echo "== stage 3: ThreadSanitizer (g++): core, server and client tests, after the canary"
  cmake -S . -B "$BUILD_DIR-tsan" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDENSIK_WERROR=ON \
    -DDENSIK_SANITIZE=thread -DDENSIK_BUILD_BENCHMARKS=OFF
  export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$PWD/tests/tsan.supp"
  # Every test executable but the fuzz replays (stage 2 runs those); the server and client ones
  # link tests/tsan/grpc_annotations.cc, which makes gRPC's own synchronization visible.
  cmake --build "$BUILD_DIR-tsan" -j "$JOBS" --target densik_tsan_canary densik_core_tests \
    densik_integration_tests densik_client_unit_tests densik_client_tests densik_replica_tests \
    densik_reliability_tests densik_security_tests densik_server_unit_tests densik_wire_tests densik_io_tests
  # First the canary: TSan must still report a race in handler code that gRPC does not order,
  # and nothing in the same program with the race fixed; else nothing below would mean much.
  ctest --test-dir "$BUILD_DIR-tsan" --output-on-failure --timeout 300 -L tsan-canary
  # Left out: the soak (its RSS bar measures the allocator, which TSan replaces, and its load
  # would run for minutes) and Kill9Test (it starts densik-server about a dozen times, each a
  # density build several times slower under TSan: past its 180 s timeout; its subject is
  # process death and the cache's atomic writes, and the server code it runs is the one the
  # other suites run).
  ctest --test-dir "$BUILD_DIR-tsan" --output-on-failure -j "$JOBS" --timeout 900 \
    -LE 'fuzz|install|soak|tsan-canary' -E 'Kill9Test|_NOT_BUILT$'
  stage_done "stage 3 (TSan)"
fi

if [ "${SKIP_FUZZ:-0}" != "1" ] && [ "${SKIP_SANITIZERS:-0}" != "1" ]; then
  echo "== stage 4: short fuzz run (${FUZZ_SECONDS:-20} s per target)"
  FUZZ_BUILD_DIR="$BUILD_DIR-asan" FUZZ_BUILD_TESTS=ON JOBS=$JOBS \
    bash scripts/fuzz.sh "${FUZZ_SECONDS:-20}"
  stage_done "stage 4 (fuzz)"
fi

if [ "${SKIP_CONTAINER:-0}" != "1" ]; then
  echo "== stage 5: container check (docker/test.sh)"
  BUILD_JOBS=$JOBS PRUNE=1 bash docker/test.sh
  stage_done "stage 5 (container)"
fi

echo "test.sh: stage times:"
printf '  %s\n' "${times[@]}"
echo "test.sh: finished in $(( $(date +%s) - start )) s"
