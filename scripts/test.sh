#!/usr/bin/env bash
# The full tier (the README's test command and CI): sets up, builds (Release) and runs every ctest
# test (unit, property, scenario, zoo, real data, command line, install), the Python tier
# (scripts/test-python.sh), then the sanitizer tier
# (scripts/test-sanitize.sh) and the embedded tier (scripts/test-embedded.sh), and ends with a
# summary of every tier: counts, skip reasons and times.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/scripts/lib/tier.sh"
start=$(date +%s)
"$root/scripts/setup.sh" all
mkdir -p "$root/build"
export AZIMUTH_TIER_SUMMARY="$root/build/tier-summary.txt"
: >"$AZIMUTH_TIER_SUMMARY"
echo "== full tier: Release build into build/"
t0=$(date +%s)
"$root/scripts/build.sh" -DAZIMUTH_PYTHON=ON -DPython_EXECUTABLE=/usr/bin/python3
echo "build: $(( $(date +%s) - t0 )) s" >>"$AZIMUTH_TIER_SUMMARY"
status=0
ctest_tier full "$root/build" || status=1
echo "== python tier (pip install --no-build-isolation . into a fresh venv, then pytest)"
"$root/scripts/test-python.sh" || status=1
if [ "${AZIMUTH_SKIP_SANITIZERS:-0}" != 1 ]; then
  echo "== sanitizer tier (a second build, with AddressSanitizer + UBSan, into build-asan/)"
  "$root/scripts/test-sanitize.sh" || status=1
fi
echo "== embedded tier"
"$root/scripts/test-embedded.sh" || status=1
echo
echo "==================== summary ===================="
cat "$AZIMUTH_TIER_SUMMARY"
echo "total: $(( $(date +%s) - start )) s; $([ $status = 0 ] && echo "all tiers passed" || echo "FAILURES above")"
exit $status
