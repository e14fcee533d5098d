#!/usr/bin/env bash
# Installs what is missing, configures, builds (warnings are errors) and runs every test.
# Usage: scripts/test.sh            (build dir: build/ci, override with BUILD_DIR=...)
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh

BUILD_DIR=${BUILD_DIR:-build/ci}
JOBS=${JOBS:-$(nproc)}
start=$(date +%s)

cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DDENSIK_WERROR=ON
cmake --build "$BUILD_DIR" -j "$JOBS"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" --timeout 600

echo "test.sh: finished in $(( $(date +%s) - start )) s"
