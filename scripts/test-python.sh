#!/usr/bin/env bash
# The Python tier: installs the package from this checkout with `pip install --no-build-isolation .`
# into a fresh virtual environment (--system-site-packages, Debian's numpy), reusing the compiled
# libraries of build/ (AZIMUTH_CMAKE_BUILD_DIR), and runs tests/python with pytest from outside the
# checkout, as a user would.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/scripts/lib/tier.sh"
"$root/scripts/setup.sh" python
build="${BUILD_DIR:-$root/build}"
venv="$build/python-venv"
rm -rf "$venv"
/usr/bin/python3 -m venv --system-site-packages "$venv"
start=$(date +%s)
(cd "$root" && AZIMUTH_CMAKE_BUILD_DIR="$build" "$venv/bin/python" -m pip install -q \
  --no-build-isolation --no-deps --no-index .)
[ -n "${AZIMUTH_TIER_SUMMARY:-}" ] || { mkdir -p "$build"; : >"$(tier_summary_file)"; }
junit="$build/junit-python.xml"
rc=0
(cd "$build" && AZIMUTH_CLI="$build/azimuth" AZIMUTH_SOURCE_DIR="$root" \
  "$venv/bin/python" -m pytest -q -rs --junitxml="$junit" "$root/tests/python") || rc=$?
secs=$(( $(date +%s) - start ))
counts=$(awk '/<testsuite /{ match($0,/tests="[0-9]*"/); t=substr($0,RSTART+7,RLENGTH-8);
  match($0,/failures="[0-9]*"/); f=substr($0,RSTART+10,RLENGTH-11); match($0,/errors="[0-9]*"/);
  e=substr($0,RSTART+8,RLENGTH-9); match($0,/skipped="[0-9]*"/); s=substr($0,RSTART+9,RLENGTH-10);
  printf "%d passed, %d failed, %d skipped", t-f-e-s, f+e, s; exit }' "$junit" 2>/dev/null || echo "no report")
echo "python: $counts in ${secs} s (install included)" | tee -a "$(tier_summary_file)"
exit $rc
