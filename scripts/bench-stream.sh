#!/usr/bin/env bash
# Benchmark of the live path: sustained lines per second through `azimuth stream` from a
# pseudo-terminal (socat), fed by `azimuth replay --speed 0` (no waiting) with a BROAD recording,
# and the distribution of the latency from a line's arrival to its fused row (stream's summary).
# Then 20 s of it at real-time speed (286 Hz), where the latency is what a user sees.
#   scripts/bench-stream.sh [BUILD_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
cli="$build/azimuth"
broad=${AZIMUTH_BROAD_DIR:-$root/../shared/data/broad}
rec="$broad/02_undisturbed_slow_rotation_B.csv.gz"
command -v socat >/dev/null || { echo "bench-stream: socat not found (apt-get install socat)"; exit 1; }
[ -f "$rec" ] || { echo "bench-stream: $rec not found: skipped"; exit 0; }
dir=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$dir"' EXIT
run() {  # $1 = replay speed, $2 = seconds of the recording (0: all)
  socat pty,raw,echo=0,link="$dir/ttyA" pty,raw,echo=0,link="$dir/ttyB" & local sp=$!
  for _ in $(seq 50); do [ -e "$dir/ttyA" ] && [ -e "$dir/ttyB" ] && break; sleep 0.05; done
  "$cli" stream "$dir/ttyA" --reconnect-timeout 1 -o /dev/null 2>"$dir/stream.err" & local st=$!
  sleep 0.3
  local t0 t1
  t0=$(date +%s.%N)
  "$cli" replay "$rec" --to "$dir/ttyB" --speed "$1" --seconds "$2" 2>"$dir/replay.err"
  t1=$(date +%s.%N)  # the pty holds a few kB: replay ends when stream has read nearly all
  sleep 0.2
  kill $sp; wait $sp 2>/dev/null || true
  wait $st || true
  local rows
  rows=$(grep -o '[0-9]* rows fused' "$dir/stream.err" | grep -o '^[0-9]*')
  echo "replay --speed $1: $rows rows through stream in $(echo "$t1 - $t0" | bc -l | xargs printf '%.2f') s:" \
       "$(echo "$rows / ($t1 - $t0)" | bc -l | xargs printf '%.0f') lines/s"
  grep "latency" "$dir/stream.err"
}
run 0 0
run 1 20
