#!/usr/bin/env bash
# Installs the packages, configures and builds gridwalk (Release) in build/.
# GRIDWALK_BUILD_DIR and GRIDWALK_CMAKE_ARGS override the folder and add CMake options.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
BUILD_DIR="${GRIDWALK_BUILD_DIR:-build}"
# shellcheck disable=SC2086
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE="${GRIDWALK_BUILD_TYPE:-Release}" ${GRIDWALK_CMAKE_ARGS:-} >&2
cmake --build "$BUILD_DIR" -j2 >&2
