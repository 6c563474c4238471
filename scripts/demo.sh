#!/usr/bin/env bash
# The main job on the built-in default: set up, build, then run the gate simulation on the paper's
# scene (rendered stereo -> grid map -> movable space -> steps -> pattern -> Simbody walk, in a
# closed loop), writing summary.json, the map (.bt, .pcd, .gwm), trace.csv and the Fig. 13 CSVs
# under out/sim/. About a minute or two on two cores.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
./build/tools/gridwalk simulate --out out/sim "$@"
