#!/usr/bin/env bash
# The fuzz tier: builds the project with clang, AddressSanitizer and UBSan (tests included), runs
# the quick tests of that build (the project builds and passes with clang as well as GCC), then
# runs each libFuzzer target (fuzz/: the CSV reader, the calibration parser, every filter, the
# stream line path, the live page's request path) for FUZZ_SECONDS (default 60) from the committed seed corpus.
# Findings (crash-*, leak-*, timeout-*) are left in build-fuzz/findings/ and fail the tier.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${FUZZ_SECONDS:-60}
"$root/scripts/setup.sh" fuzz
build="$root/build-fuzz"
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DAZIMUTH_FUZZ=ON -DAZIMUTH_SANITIZE=ON -DAZIMUTH_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" -j"$(nproc)"
echo "fuzz tier: quick tests of the clang build"
status=0
if ! (cd "$build" && ctest -j"$(nproc)" -L 'unit|property|scenario' --output-on-failure >"$build/ctest.log" 2>&1); then
  status=1
  echo "fuzz tier: quick tests of the clang build FAILED:"
fi
grep -E "tests passed|tests failed|\(Failed\)" "$build/ctest.log" || true
# Findings of an earlier run are moved aside: this run's directory holds this run's findings only.
if [ -d "$build/findings" ] && [ -n "$(ls -A "$build/findings")" ]; then
  mv "$build/findings" "$build/findings.$(date +%Y%m%d-%H%M%S)"
fi
mkdir -p "$build/findings"
for t in csv calibration filters stream http; do
  corpus="$build/corpus/$t"
  mkdir -p "$corpus"
  echo "fuzz tier: fuzz_$t for ${seconds} s"
  if ! (cd "$build/findings" && "$build/fuzz/fuzz_$t" -max_total_time="$seconds" -rss_limit_mb=2048 \
        -max_len=65536 -print_final_stats=1 "$corpus" "$root/fuzz/corpus/$t" 2>"$build/fuzz_$t.log"); then
    status=1
    echo "fuzz_$t: FINDING (see $build/fuzz_$t.log and $build/findings)"
  fi
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$build/fuzz_$t.log" | grep -o '[0-9]*$' || echo "?")
  echo "fuzz_$t: $execs executions in ${seconds} s"
done
exit $status
