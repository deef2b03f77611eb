#!/usr/bin/env bash
# The firmware example (examples/firmware) as a user builds and runs it, checked against the host:
#  1. libazimuth_c for the Cortex-M4F by CMake with cmake/arm-none-eabi.cmake, installed into a
#     prefix; the installed C headers hold no Eigen and no template;
#  2. the calibration compiled in: `azimuth calibrate export` writes calibration.h from
#     embedded/firmware_calibration.json, and the recorded readings (examples/synthetic_rotation)
#     are turned into the raw readings that calibration maps back (embedded/make_readings.py);
#  3. main.c + driver_replay.c built with arm-none-eabi-gcc -std=c99 -Wall -Wextra -pedantic
#     -Werror against the installed library, run under qemu (MPS2-AN386, semihosting);
#  4. its lines must equal the host's: `azimuth fuse --calibration --rate` on the raw readings
#     (quaternion within AZIMUTH_FIRMWARE_TOLERANCE, default 5e-5: float on the target against
#     double on the host), the calibrated readings equal the recording's to float rounding, and
#     `azimuth stream` reads the firmware's lines (none malformed) into the same orientation.
# Steps 2-4 run on the bundled recording, and on the first 6000 rows of BROAD trial 02 where
# ../shared/data/broad (or AZIMUTH_BROAD_DIR) holds it.
# Exit 77 (skipped) without the cross compiler or qemu-system-arm.
set -euo pipefail
out=${1:-build/firmware-example}
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
cli=${AZIMUTH_CLI:-$root/build/azimuth}
rows=${AZIMUTH_FIRMWARE_ROWS:-2000}
tolerance=${AZIMUTH_FIRMWARE_TOLERANCE:-5e-5}
command -v arm-none-eabi-gcc >/dev/null || { echo "arm-none-eabi-gcc not found: skipped"; exit 77; }
command -v qemu-system-arm >/dev/null || { echo "qemu-system-arm not found: skipped"; exit 77; }
[ -x "$cli" ] || { echo "$cli not built (scripts/build.sh builds it)" >&2; exit 1; }
rm -rf "$out"
mkdir -p "$out"
out=$(cd "$out" && pwd)

echo "== 1. libazimuth_c for the Cortex-M4F (cmake -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake)"
cmake -S "$root" -B "$out/lib-build" -DCMAKE_TOOLCHAIN_FILE="$root/cmake/arm-none-eabi.cmake" >"$out/cmake.log"
cmake --build "$out/lib-build" -j2 >>"$out/cmake.log"
cmake --install "$out/lib-build" --prefix "$out/prefix" >>"$out/cmake.log"
ls "$out/prefix/lib/libazimuth_c.a" "$out/prefix/include/azimuth/azimuth.h" >/dev/null
if grep -nE 'template|Eigen|#include <(cmath|cstdint|type_traits)>|namespace' \
    "$out/prefix/include/azimuth/azimuth.h" "$out/prefix/include/azimuth/azimuth_params.h" | grep -v '^\S*:[0-9]*: \*\|/\*'; then
  echo "the installed C headers hold C++" >&2
  exit 1
fi
echo "installed: $(cd "$out/prefix" && find . -type f | sort | tr '\n' ' ')"

# run_on NAME INPUT RATE_HZ ROWS: steps 2-4 on the first ROWS rows of INPUT (SI, BROAD layout).
run_on() {
local name=$1 input=$2 rate=$3 rows=$4 dir=$out/$1
mkdir -p "$dir"
echo "==== $name: the first $rows rows of $input at $rate Hz"
echo "== 2. the calibration compiled in, and raw readings"
"$cli" calibrate export "$here/firmware_calibration.json" --format c-header -o "$dir/calibration.h"
python3 "$here/make_readings.py" "$input" \
  "$here/firmware_calibration.json" "$rows" "$rate" "$dir"

echo "== 3. the firmware: C99, -pedantic -Werror, for the Cortex-M4F; run under qemu"
arm=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -Os -ffunction-sections -fdata-sections)
cflags=(-std=c99 -Wall -Wextra -pedantic -Werror -DSENSOR_RATE_HZ=$rate -I"$dir" -I"$root/examples/firmware"
        -I"$out/prefix/include")
# calibration.h from $out comes first on the include path: the generated one, not the example's.
arm-none-eabi-gcc "${arm[@]}" "${cflags[@]}" -c "$root/examples/firmware/main.c" -o "$dir/main.o"
arm-none-eabi-gcc "${arm[@]}" "${cflags[@]}" -c "$root/examples/firmware/driver_replay.c" -o "$dir/driver.o"
arm-none-eabi-g++ "${arm[@]}" -std=c++17 -fno-exceptions -fno-rtti -c "$here/startup_mps2.cpp" -o "$dir/startup.o"
arm-none-eabi-gcc "${arm[@]}" -nostartfiles -T "$here/mps2.ld" -specs=nano.specs -specs=nosys.specs \
  -u _printf_float -Wl,--gc-sections "$dir/startup.o" "$dir/main.o" "$dir/driver.o" \
  -L"$out/prefix/lib" -lazimuth_c -lm -o "$dir/firmware.elf"
arm-none-eabi-size "$dir/firmware.elf"
timeout 300 qemu-system-arm -M mps2-an386 -cpu cortex-m4 -display none -monitor none -serial none \
  -chardev file,id=semihost,path="$dir/firmware.csv" \
  -semihosting-config enable=on,target=native,chardev=semihost -kernel "$dir/firmware.elf"
echo "firmware printed $(($(wc -l <"$dir/firmware.csv") - 1)) rows"

echo "== 4. the host's fuse and stream against the firmware's lines"
"$cli" fuse "$dir/raw.csv" --calibration "$here/firmware_calibration.json" --rate $rate \
  -o "$dir/fuse.csv" 2>"$dir/fuse.log"
"$cli" stream - --rate $rate -o "$dir/stream.csv" <"$dir/firmware.csv" 2>"$dir/stream.log"
cat "$dir/stream.log"
python3 - "$dir" "$rows" "$tolerance" "$input" <<'PY'
import csv, math, sys
out, rows, tol = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
fw = list(csv.DictReader(open(f"{out}/firmware.csv")))
fuse = list(csv.DictReader(open(f"{out}/fuse.csv")))
stream = list(csv.DictReader(open(f"{out}/stream.csv")))
assert len(fw) == rows, f"the firmware printed {len(fw)} rows of {rows}"
assert len(fuse) == rows and len(stream) == rows, (len(fuse), len(stream))
def worst(a, b, names_a, names_b):
    return max(abs(float(x[i]) - float(y[j])) for x, y in zip(a, b) for i, j in zip(names_a, names_b))
q_fw = ["q_nb_w", "q_nb_x", "q_nb_y", "q_nb_z"]
q_host = ["qw", "qx", "qy", "qz"]
d_fuse = worst(fw, fuse, q_fw, q_host)
d_stream = worst(fw, stream, q_fw, q_host)
print(f"quaternion: firmware (float, qemu) against host fuse (double) {d_fuse:.3g}, against "
      f"stream of the firmware's lines {d_stream:.3g} (tolerance {tol:g})")
bad = [k for k, (x, y) in enumerate(zip(fw, fuse)) if int(x["status"]) & 3 != int(y["status"]) & 3]
assert not bad, f"initialisation bits differ on rows {bad[:5]}"
assert d_fuse <= tol and d_stream <= tol, "the firmware's orientation is not the host's"
log = open(f"{out}/stream.log").read()
assert f"{rows} rows fused" in log and " 0 malformed" in log, "stream did not read every line"
# The calibration compiled in: the firmware's calibrated readings are the recording's SI ones.
import gzip
src = list(csv.DictReader(gzip.open(sys.argv[4], "rt")))[:rows]
names = [f"{s}_{a}" for s in ("gyr", "acc", "mag") for a in "xyz"]
d_cal = max(abs(float(x[n]) - float(y[n])) / max(1.0, abs(float(y[n]))) for x, y in zip(fw, src) for n in names)
print(f"calibrated readings: firmware against the recording, largest relative difference {d_cal:.3g}")
assert d_cal <= 1e-5, "the firmware does not apply the calibration as the host does"
PY
}
run_on example "$root/examples/synthetic_rotation.csv.gz" 100 "$rows"
broad=${AZIMUTH_BROAD_DIR:-$root/../shared/data/broad}/02_undisturbed_slow_rotation_B.csv.gz
if [ -f "$broad" ]; then
  run_on broad02 "$broad" 285.714285714 6000
else
  echo "BROAD trial 02 not found at $broad: the firmware runs on the bundled recording only"
fi
