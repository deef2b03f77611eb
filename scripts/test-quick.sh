#!/usr/bin/env bash
# The quick tier, the inner loop: builds (incrementally) the unit, property and scenario tests and
# runs them; under a minute once built. Uses build/ like the full tier.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/scripts/lib/tier.sh"
"$root/scripts/setup.sh" quick
build="${BUILD_DIR:-$root/build}"
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=${BUILD_TYPE:-Release} >/dev/null
cmake --build "$build" -j"$(nproc)" --target test_unit test_property test_scenario test_no_alloc
mkdir -p "$build"
: >"$(tier_summary_file)"
ctest_tier quick "$build" -L 'unit|property|scenario'
