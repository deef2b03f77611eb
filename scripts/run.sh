#!/usr/bin/env bash
# The main job on built-in defaults: sets up (only what the command line needs), builds the
# azimuth command, and reproduces the paper's experiments on the simulator (azimuth paper):
# tables on standard output, plots and index.html in paper-output/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh" main
BUILD_DIR="${BUILD_DIR:-$root/build-main}" "$root/scripts/build.sh" \
  -DAZIMUTH_BUILD_TESTS=OFF -DAZIMUTH_BUILD_BENCHMARKS=OFF
"${BUILD_DIR:-$root/build-main}/azimuth" paper "$@"
