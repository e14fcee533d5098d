#!/usr/bin/env bash
# Installs what is missing, configures, builds (warnings are errors) and runs every test.
#   stage 1: the whole project, Release, every test (ctest)
#   stage 2: the core library's tests under AddressSanitizer + UndefinedBehaviorSanitizer
#   stage 3: the container check (docker/test.sh: podman build of docker/Dockerfile, run, load)
# Usage: scripts/test.sh   (BUILD_DIR=build/ci by default; SKIP_SANITIZERS=1 skips stage 2,
#        SKIP_CONTAINER=1 skips stage 3; stage 3 needs root or sudo and Debian's mirror)
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh

BUILD_DIR=${BUILD_DIR:-build/ci}
JOBS=${JOBS:-$(nproc)}
start=$(date +%s)

echo "== format: clang-format --dry-run over every tracked C++ source"
if command -v git > /dev/null && git rev-parse --is-inside-work-tree > /dev/null 2>&1; then
  git ls-files -z '*.cc' '*.h' | xargs -0 -r clang-format --dry-run --Werror
fi

echo "== stage 1: build and test (Release, -Werror)"
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DDENSIK_WERROR=ON
cmake --build "$BUILD_DIR" -j "$JOBS"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" --timeout 600

if [ "${SKIP_SANITIZERS:-0}" != "1" ]; then
  echo "== stage 2: core tests under ASan + UBSan"
  cmake -S . -B "$BUILD_DIR-asan" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDENSIK_WERROR=ON \
    -DDENSIK_SANITIZE=address,undefined -DDENSIK_BUILD_SERVER=OFF -DDENSIK_BUILD_BENCHMARKS=OFF
  cmake --build "$BUILD_DIR-asan" -j "$JOBS"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir "$BUILD_DIR-asan" --output-on-failure -j "$JOBS" --timeout 600
fi

if [ "${SKIP_CONTAINER:-0}" != "1" ]; then
  echo "== stage 3: container check (docker/test.sh)"
  BUILD_JOBS=$JOBS PRUNE=1 bash docker/test.sh
fi

echo "test.sh: finished in $(( $(date +%s) - start )) s"
