#!/usr/bin/env bash
# The sanitizer tier: the quick tier's tests and two BROAD recordings, built with AddressSanitizer
# (and LeakSanitizer) + UBSan into build-asan/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/scripts/lib/tier.sh"
"$root/scripts/setup.sh" quick
build="$root/build-asan"
echo "sanitizer tier: building with AddressSanitizer + UBSan into $build"
# -O1 -g1: the core's instantiation units compile in half the time and 1.3 GB instead of 2.1 GB
# at -O2 -g under ASan, and the sanitizers see the same code paths.
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAZIMUTH_SANITIZE=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DAZIMUTH_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" -j"$(nproc)" --target test_unit test_property test_scenario test_realdata
[ -n "${AZIMUTH_TIER_SUMMARY:-}" ] || : >"$(tier_summary_file)"
# Left out: the allocation tests (the sanitizers' own allocator) and the smoother's Monte-Carlo
# NEES test (30 s here; a statistic of the same code the other smoother tests run under the
# sanitizers, asserted in the full tier).
AZIMUTH_BROAD_TRIALS=2 ctest_tier sanitize "$build" -L 'unit|property|scenario|realdata' \
  -E '^(NoAlloc|OfflineSmoother\.CovarianceIsConsistent)'
