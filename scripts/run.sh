#!/usr/bin/env bash
# The main job on built-in defaults: sets up, builds, and fuses the bundled synthetic recording
# with the paper's q-KF, writing fused.csv in the current directory.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
"$root/build/azimuth" fuse "$root/examples/synthetic_rotation.csv.gz" -o fused.csv "$@"
echo "wrote fused.csv (t_s, qw, qx, qy, qz, yaw/pitch/roll/heading in deg, status); first rows:"
head -n 4 fused.csv
