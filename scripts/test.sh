#!/usr/bin/env bash
# The whole test suite: set up, build, run every test.
#   bash scripts/test.sh              Release build in build/
#   bash scripts/test.sh --sanitize   AddressSanitizer + UndefinedBehaviorSanitizer build in build-asan/
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--sanitize" ]; then
  export GRIDWALK_BUILD_DIR=build-asan GRIDWALK_BUILD_TYPE=RelWithDebInfo
  export GRIDWALK_CMAKE_ARGS="-DGRIDWALK_SANITIZE=ON -DGRIDWALK_BUILD_BENCHMARKS=OFF ${GRIDWALK_CMAKE_ARGS:-}"
  export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1" UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
fi
bash scripts/build.sh
ctest --test-dir "${GRIDWALK_BUILD_DIR:-build}" --output-on-failure -j2
