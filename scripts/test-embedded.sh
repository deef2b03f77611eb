#!/usr/bin/env bash
# The embedded tier: the core for a Cortex-M4F. Code size of the default filter's and the paper's
# q-KF's float update (budget checked), then both run under qemu (MPS2-AN386, semihosting) on a
# short recorded input, their output compared with the host float build, stack measured.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/scripts/lib/tier.sh"
"$root/scripts/setup.sh" embedded
[ -n "${AZIMUTH_TIER_SUMMARY:-}" ] || { mkdir -p "$root/build"; : >"$(tier_summary_file)"; }
step_tier "embedded size" "$root/embedded/build-cortex-m4f.sh" "$root/build/cortex-m4f"
step_tier "embedded qemu" "$root/embedded/run-cortex-m4f-qemu.sh" "$root/build/cortex-m4f-qemu"
