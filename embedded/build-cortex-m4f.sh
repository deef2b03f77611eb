#!/usr/bin/env bash
# Compiles the heap-free core for a Cortex-M4F (arm-none-eabi-g++, hard float, -Os,
# -fno-exceptions -fno-rtti) and prints the code size of a float q-KF update.
# Exit 77 (skipped) when the cross compiler is not installed.
set -euo pipefail
out=${1:-build/cortex-m4f}
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
command -v arm-none-eabi-g++ >/dev/null || { echo "arm-none-eabi-g++ not found: skipped"; exit 77; }
mkdir -p "$out"
flags=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -Os -std=c++17
       -fno-exceptions -fno-rtti -ffunction-sections -fdata-sections -Wall -Wextra -Werror -Wno-psabi
       -DEIGEN_NO_DEBUG -DEIGEN_DONT_VECTORIZE -DAZIMUTH_INLINE=inline -DEIGEN_UNROLLING_LIMIT=0 -I"$root/include" -isystem /usr/include/eigen3)
arm-none-eabi-g++ "${flags[@]}" -c "$root/src/core/instantiate.cpp" -o "$out/instantiate.o"
sum_sizes() { local s=0 size; while read -r _ size _; do s=$((s + 16#$size)); done; echo "$s"; }
for filter in Qkf AdaptiveQkf; do
  unit="${filter}_float_update"
  arm-none-eabi-g++ "${flags[@]}" -DAZIMUTH_EMBEDDED_FILTER="$filter" -c "$here/filter_update.cpp" -o "$out/$unit.o"
  # Link a freestanding image so that nothing undefined (malloc, exceptions) hides.
  arm-none-eabi-g++ "${flags[@]}" -specs=nano.specs -specs=nosys.specs -Wl,--gc-sections \
    -Wl,-Map,"$out/$unit.map" "$out/$unit.o" "$out/instantiate.o" -o "$out/$unit.elf"
  if arm-none-eabi-nm "$out/$unit.elf" | grep -Eq ' (malloc|_Znwj|_Znaj|__cxa_throw|__cxa_allocate_exception)$'; then
    echo "$unit pulls in heap or exception symbols:" >&2
    arm-none-eabi-nm "$out/$unit.elf" | grep -E ' (malloc|_Znwj|_Znaj|__cxa_throw)$' >&2
    exit 1
  fi
  echo "== $unit: image (text data bss), including newlib start-up and libm:"
  arm-none-eabi-size "$out/$unit.elf"
  # Code reachable from the update after --gc-sections: the azimuth symbols in the image.
  total=$(arm-none-eabi-nm -S -C "$out/$unit.elf" | grep -E ' [TtWw] .*azimuth' | sum_sizes)
  libm=$(arm-none-eabi-nm -S -C "$out/$unit.elf" |
         grep -E ' [TtWw] (sinf|cosf|atan2f|sqrtf|atanf|fmodf|expf|tanf|__ieee754_[a-z0-9]+f|__kernel_[a-z]+f)$' | sum_sizes)
  echo "$unit: ${total} bytes of azimuth code (+ ${libm} bytes of libm float functions)"
done
