#!/usr/bin/env bash
# Sets up, builds and runs every test; then rebuilds with AddressSanitizer + UBSan and runs the
# unit, property, scenario, CLI and real-data tests again.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh" all
"$root/scripts/build.sh"
(cd "$root/build" && ctest --output-on-failure -j"$(nproc)")
if [ "${AZIMUTH_SKIP_SANITIZERS:-0}" != 1 ]; then
  BUILD_DIR="$root/build-asan" BUILD_TYPE=RelWithDebInfo "$root/scripts/build.sh" \
    -DAZIMUTH_SANITIZE=ON -DAZIMUTH_BUILD_BENCHMARKS=OFF
  (cd "$root/build-asan" && ctest --output-on-failure -j"$(nproc)" -LE 'install|embedded|zoo')
fi
