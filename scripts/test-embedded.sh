#!/usr/bin/env bash
# The embedded tier: the core for a Cortex-M4F. Code size of the default filter's and the paper's
# q-KF's float update (budget checked), then both run under qemu (MPS2-AN386, semihosting) on a
# short recorded input, their output compared with the host float build, stack measured; the C
# API built by CMake for the Cortex-M4F and the firmware example (examples/firmware) run under
# qemu against the host's fuse; flash, RAM, stack and instructions per update of the C API
# beside x-io Fusion and VQF built alike (embedded/cost-cortex-m4f.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/scripts/lib/tier.sh"
"$root/scripts/setup.sh" embedded
[ -n "${AZIMUTH_TIER_SUMMARY:-}" ] || { mkdir -p "$root/build"; : >"$(tier_summary_file)"; }
# Two chains at once (the machine's two cores; each step is mostly one compiler or one qemu at a
# time): the size check then qemu, and the firmware example then the cost (which links the
# firmware example's installed C API). Each chain's output is printed when both have ended.
# The firmware example compares with the host's command line: build it when it is not there.
[ -x "$root/build/azimuth" ] || "$root/scripts/build.sh"
logs=$(mktemp -d)
trap 'rm -rf "$logs"' EXIT
(
  step_tier "embedded size" "$root/embedded/build-cortex-m4f.sh" "$root/build/cortex-m4f" &&
    step_tier "embedded qemu" "$root/embedded/run-cortex-m4f-qemu.sh" "$root/build/cortex-m4f-qemu"
) >"$logs/a" 2>&1 &
a=$!
(
  step_tier "embedded firmware example" "$root/embedded/run-firmware-example.sh" \
    "$root/build/firmware-example" &&
    step_tier "embedded cost" "$root/embedded/cost-cortex-m4f.sh" "$root/build/cortex-m4f-cost" \
      "$root/build/firmware-example/prefix"
) >"$logs/b" 2>&1 &
b=$!
status=0
wait $a || status=1
wait $b || status=1
cat "$logs/a" "$logs/b"
exit $status
