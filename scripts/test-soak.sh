#!/usr/bin/env bash
# The soak tier: `azimuth stream` fed hours' worth of 100 Hz rows at full speed from a
# pseudo-terminal, with NUL bytes, garbage, corrupt stamps and unpluggings, while 100 readers
# follow the live page (10 slow) and /state is asked every 50 ms (tests/soak/test_soak.cpp).
# The full tier runs it at 4 hours' worth (about 8 s); this script runs it at any size:
#   scripts/test-soak.sh [--hours H]     (default 168: a week's worth, about 5 min here)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/scripts/lib/tier.sh"
hours=168
while [ $# -gt 0 ]; do
  case "$1" in
    --hours) hours=${2:?--hours needs a number}; shift 2 ;;
    -h|--help) sed -n '2,6p' "$0"; exit 0 ;;
    *) echo "test-soak.sh: unknown option '$1' (--hours H)" >&2; exit 2 ;;
  esac
done
"$root/scripts/setup.sh" test
build="${BUILD_DIR:-$root/build}"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=${BUILD_TYPE:-Release} >/dev/null
cmake --build "$build" -j"$(nproc)" --target azimuth test_soak
: >"$(tier_summary_file)"
AZIMUTH_SOAK_HOURS=$hours ctest_tier "soak ($hours h)" "$build" -L soak -V
