#!/usr/bin/env bash
# The offline smoother beside VQF's (peer-bench's vqf-offline) in one run, on one BROAD trial:
#   bench/offline_bench.sh [BUILD_DIR] [TRIAL.csv.gz]
# Prints azimuth_bench's BM_SmoothBroad (ns per row: readings added, passes, rows made) and
# UpdateBroad<Qkf<double>> (the online filter), then peer-bench's vqf and vqf-offline on the same
# trial (thread CPU ns per update, and their errors).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
trial=${2:-$here/../shared/data/broad/02_undisturbed_slow_rotation_B.csv.gz}
peer=$here/../shared/tools/peer-bench/run.sh
[ -x "$build/bench/azimuth_bench" ] || { echo "offline_bench: build $build first" >&2; exit 2; }
[ -f "$trial" ] || { echo "offline_bench: no trial $trial" >&2; exit 2; }
AZIMUTH_BROAD_DIR=$(dirname "$trial") "$build/bench/azimuth_bench" \
  --benchmark_filter='SmoothBroad|UpdateBroad<azimuth::Qkf<double>>' --benchmark_repetitions=3 \
  --benchmark_report_aggregates_only=true
if [ -x "$peer" ]; then
  "$peer" "$trial" --only vqf_offline --rounds 5
else
  echo "offline_bench: $peer not found: VQF not run" >&2
fi
