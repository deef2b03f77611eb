#!/usr/bin/env bash
# Numbers firmware authors ask for, on the Cortex-M4F: for Azimuth's C API (the default filter
# and the paper's q-KF) and, beside them, x-io Fusion and VQF (float) compiled with the same flags
# and the same harness (embedded/cost.cpp; the peers' sources from ../shared/tools/peer-bench, in
# this test harness only, never in the library):
#   flash   text + data of the image minus the same harness with no filter (libm and libc
#           functions a filter pulls in count)
#   object  the filter object's size [bytes] (static RAM)
#   stack   the high-water mark of the whole run [bytes]
#   instr   instructions per update: qemu -icount (one instruction per virtual ns) counted with
#           SysTick and calibrated against a loop of known length. A proxy for cycles, not cycles:
#           a real M4F takes 1-14 cycles per instruction (loads, divisions, square roots) and
#           waits on its flash.
# Writes OUT/cost.md (a Markdown table) and prints it. Each filter at -Os and at -O2 (the
# library, the peers and the harness alike), hard float, no LTO, sections collected
# (--gc-sections), newlib-nano. Usage: cost-cortex-m4f.sh OUT [PREFIX of an installed
# Cortex-M4F libazimuth_c; built here when absent]. Exit 77 (skipped) without the cross compiler
# or qemu.
set -euo pipefail
out=${1:-build/cortex-m4f-cost}
prefix=${2:-}
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
peers=${AZIMUTH_PEERS:-$root/../shared/tools/peer-bench/peers}
rows=${AZIMUTH_COST_ROWS:-1000}
command -v arm-none-eabi-g++ >/dev/null || { echo "arm-none-eabi-g++ not found: skipped"; exit 77; }
command -v qemu-system-arm >/dev/null || { echo "qemu-system-arm not found: skipped"; exit 77; }
mkdir -p "$out"
out=$(cd "$out" && pwd)
# lib OPT DIR: libazimuth_c built by CMake for the Cortex-M4F at OPT, installed in DIR/prefix.
lib() {
  cmake -S "$root" -B "$2/lib-build" -DCMAKE_TOOLCHAIN_FILE="$root/cmake/arm-none-eabi.cmake" \
    -DAZIMUTH_ARM_OPT="$1" >"$2/cmake.log"
  cmake --build "$2/lib-build" -j2 >>"$2/cmake.log"
  cmake --install "$2/lib-build" --prefix "$2/prefix" >>"$2/cmake.log"
}
{
  echo "constexpr int kReplayRows = $rows;"
  echo "const float kReplayInput[$rows][10] = {"
  gzip -dc "$root/examples/synthetic_rotation.csv.gz" | awk -F, -v n="$rows" \
    'NR > 1 && NR <= n + 1 { printf "{%sf,%sf,%sf,%sf,%sf,%sf,%sf,%sf,%sf,%sf},\n", $1,$2,$3,$4,$5,$6,$7,$8,$9,$10 }'
  echo "};"
} >"$out/replay_input.h"
flash() { arm-none-eabi-size "$1" | awk 'NR == 2 { print $1 + $2 }'; }
have_peers=0
if [ -f "$peers/Fusion/FusionAhrs.c" ] && [ -f "$peers/vqf/vqf.cpp" ]; then
  have_peers=1
else
  echo "peers not found in $peers: Fusion and VQF are not measured"
fi
echo "| filter | optimisation | flash [bytes] | object [bytes] | stack [bytes] | instructions per update |" >"$out/cost.md"
echo "|---|---|---|---|---|---|" >>"$out/cost.md"
# measure OPT PREFIX: every filter built at OPT (the library from PREFIX), run, one table row each.
measure() {
  local opt=$1 pre=$2 dir=$out/${1#-}
  mkdir -p "$dir"
  local cpu=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 "$opt" -ffunction-sections -fdata-sections -fno-math-errno)
  local cxx=(-std=c++17 -fno-exceptions -fno-rtti -Wno-psabi -I"$out")
  local link=(-nostartfiles -T "$here/mps2.ld" -specs=nano.specs -specs=nosys.specs -Wl,--gc-sections)
  arm-none-eabi-g++ "${cpu[@]}" "${cxx[@]}" -c "$here/startup_mps2.cpp" -o "$dir/startup.o"
  build() {  # build ID OBJECTS...: link, run under qemu -icount
    local id=$1
    shift
    arm-none-eabi-g++ "${cpu[@]}" "${link[@]}" "$dir/startup.o" "$@" -o "$dir/cost_$id.elf"
    if arm-none-eabi-nm "$dir/cost_$id.elf" | grep -Eq ' (malloc|_malloc_r|__cxa_throw)$'; then
      echo "cost_$id pulls in heap or exception symbols" >&2
      exit 1
    fi
    rm -f "$dir/cost_$id.txt"
    timeout 300 qemu-system-arm -M mps2-an386 -cpu cortex-m4 -icount shift=0 -display none -monitor none \
      -serial none -chardev file,id=semihost,path="$dir/cost_$id.txt" \
      -semihosting-config enable=on,target=native,chardev=semihost -kernel "$dir/cost_$id.elf"
  }
  harness() {  # harness ID [FLAGS...]
    local id=$1
    shift
    arm-none-eabi-g++ "${cpu[@]}" "${cxx[@]}" -DCOST_FILTER="$id" "$@" -c "$here/cost.cpp" -o "$dir/harness_$id.o"
  }
  harness 0
  build 0 "$dir/harness_0.o"
  local id ids="1 2"
  for id in 1 2; do
    harness $id -I"$pre/include"
    build $id "$dir/harness_$id.o" -L"$pre/lib" -lazimuth_c -lm
  done
  if [ $have_peers = 1 ]; then
    harness 3 -I"$peers/Fusion"
    arm-none-eabi-gcc "${cpu[@]}" -std=c99 -I"$peers/Fusion" -c "$peers/Fusion/FusionAhrs.c" -o "$dir/FusionAhrs.o"
    build 3 "$dir/harness_3.o" "$dir/FusionAhrs.o" -lm
    harness 4 -I"$peers/vqf" -DVQF_SINGLE_PRECISION
    arm-none-eabi-g++ "${cpu[@]}" "${cxx[@]}" -DVQF_SINGLE_PRECISION -DNDEBUG -I"$peers/vqf" -c "$peers/vqf/vqf.cpp" -o "$dir/vqf.o"
    build 4 "$dir/harness_4.o" "$dir/vqf.o" -lm
    ids="1 2 3 4"
  fi
  local base
  base=$(flash "$dir/cost_0.elf")
  for id in $ids; do
    local line name
    line=$(grep '^cost ' "$dir/cost_$id.txt") || { echo "cost_$id printed nothing" >&2; exit 1; }
    name=$(sed 's/.*name=\([^;]*\);.*/\1/' <<<"$line")
    get() { sed "s/.*$1=\([0-9]*\).*/\1/" <<<"$line"; }
    echo "| $name | $opt | $(( $(flash "$dir/cost_$id.elf") - base )) | $(get object) | $(get stack) | $(get instructions_per_update) |" >>"$out/cost.md"
  done
}
if [ -z "$prefix" ]; then
  mkdir -p "$out/lib-Os"
  lib -Os "$out/lib-Os"
  prefix=$out/lib-Os/prefix
fi
measure -Os "$prefix"
mkdir -p "$out/lib-O2"
lib -O2 "$out/lib-O2"
measure -O2 "$out/lib-O2/prefix"
echo "Cortex-M4F (qemu mps2-an386, -icount), $rows updates at 100 Hz of examples/synthetic_rotation; arm-none-eabi-gcc $(arm-none-eabi-gcc -dumpversion), hard float, no LTO; every filter and the harness at the optimisation shown:"
cat "$out/cost.md"
