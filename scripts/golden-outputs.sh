#!/usr/bin/env bash
# Writes what the program outputs on the data a refactoring must not change, and a SHA-256 list of
# it: every filter's `fuse` output on every BROAD recording (../shared/data/broad, or
# $AZIMUTH_BROAD_DIR) and on every zoo member, the zoo itself, the simulator's scenarios, the
# paper's report data and `azimuth eval`'s results. Two builds are byte for byte the same on these
# when their lists are equal:
#
#   scripts/golden-outputs.sh build/azimuth /tmp/before
#   ... change, rebuild ...
#   scripts/golden-outputs.sh build/azimuth /tmp/after
#   diff /tmp/before/SHA256SUMS /tmp/after/SHA256SUMS && echo identical
#
# FILTERS (default: every filter `azimuth filters` lists) picks the filters.
set -euo pipefail
bin=$(realpath "$1")
out=$2
root=$(cd "$(dirname "$0")/.." && pwd)
broad=${AZIMUTH_BROAD_DIR:-$root/../shared/data/broad}
rm -rf "$out"
mkdir -p "$out/broad" "$out/zoo-fused" "$out/sim"
filters=${FILTERS:-$("$bin" filters | sed -n 's/^  \([a-z0-9-]*\): .*/\1/p' | tr '\n' ' ')}
echo "filters: $filters"

"$bin" simulate zoo -o "$out/zoo" >/dev/null
for s in mag-turntable mag-free-rotation accel-six-position gyro-rates mode1-static mode2a-roll \
  mode2b-pitch random-motion magnet; do
  "$bin" simulate "$s" -o "$out/sim/$s.csv" --truth "$out/sim/$s.truth.csv" >/dev/null
done

fuse_all() {  # fuse_all DIR OUTDIR [fuse options]
  local dir=$1 dst=$2
  shift 2
  local f name jobs=0
  for f in "$dir"/*.csv "$dir"/*.csv.gz; do
    [ -e "$f" ] || continue
    name=$(basename "$f"); name=${name%.gz}; name=${name%.csv}
    case $name in zoo | baselines | splits) continue ;; esac
    for filter in $filters; do
      { "$bin" fuse "$f" -o "$dst/$name.$filter.csv" --filter "$filter" --no-unit-check "$@" \
          >/dev/null 2>"$dst/$name.$filter.log" || echo "exit $?" >>"$dst/$name.$filter.log"; } &
      jobs=$((jobs + 1))
      if [ $jobs -ge "$(nproc)" ]; then wait -n || true; jobs=$((jobs - 1)); fi
    done
  done
  wait
}
if [ -d "$broad" ]; then
  fuse_all "$broad" "$out/broad" --frame enu
else
  echo "no BROAD recordings at $broad: skipped"
fi
fuse_all "$out/zoo" "$out/zoo-fused" --frame enu

"$bin" paper -o "$out/paper" >/dev/null
"$bin" eval --data "$out/zoo" -o "$out/eval-zoo" --jobs "$(nproc)" >/dev/null 2>&1
# Pages and images carry no figure that the CSV and JSON files do not; they are left out of the
# list so that a change of layout alone shows as what it is.
(cd "$out" && find . -type f \( -name '*.csv' -o -name '*.json' -o -name '*.log' -o -name '*.md' \) \
  | LC_ALL=C sort | xargs sha256sum >SHA256SUMS)
echo "$(wc -l <"$out/SHA256SUMS") files listed in $out/SHA256SUMS"
