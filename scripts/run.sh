#!/usr/bin/env bash
# The main job on built-in defaults: sets up, builds, and reproduces the paper's experiments on
# the simulator (azimuth paper): tables on standard output, plots and index.html in paper-output/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
"$root/build/azimuth" paper "$@"
