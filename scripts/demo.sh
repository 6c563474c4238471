#!/usr/bin/env bash
# The main job on the built-in default: set up, build, then run the stereo pipeline on the stereo
# pair the project renders itself, writing a disparity PNG, a PFM and a PCD under out/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
./build/tools/gridwalk demo --out out/demo "$@"
