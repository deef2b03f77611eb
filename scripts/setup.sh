#!/usr/bin/env bash
# Installs the Debian packages a task needs, if missing. Nothing is downloaded at build time.
#   setup.sh [main]    the library and the command line (what ./scripts/run.sh needs)
#   setup.sh quick     + GoogleTest (the quick and sanitizer tiers)
#   setup.sh test      + GoogleTest, Google Benchmark, chromium (the browser tests), socat (the
#                      pseudo-terminal pairs of the live tests), bc (scripts/bench-stream.sh)
#   setup.sh embedded  + the arm-none-eabi toolchain and qemu (the Cortex-M4F tier)
#   setup.sh python    + python3-dev, numpy, matplotlib (the example's plot), pybind11, pytest, mypy (the Python package and its
#                      tests; mypy's stubtest checks the type stub)
#   setup.sh fuzz      + clang and libFuzzer (the fuzz tier, and the clang build)
#   setup.sh all       everything above
set -euo pipefail
what=${1:-main}
main=(build-essential cmake pkg-config libeigen3-dev libcli11-dev nlohmann-json3-dev zlib1g-dev libfast-float-dev
      libboost-dev)
quick=(libgtest-dev libgmock-dev)
test=(libgtest-dev libgmock-dev libbenchmark-dev chromium socat bc)
embedded=(gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm)
fuzz=(clang libclang-rt-14-dev libgtest-dev libgmock-dev)
python=(python3-dev python3-numpy python3-matplotlib python3-pybind11 pybind11-dev python3-pytest python3-setuptools python3-mypy
        python3-venv python3-pip)
case "$what" in
  main) pkgs=("${main[@]}") ;;
  quick) pkgs=("${main[@]}" "${quick[@]}") ;;
  test) pkgs=("${main[@]}" "${test[@]}") ;;
  embedded) pkgs=("${main[@]}" "${embedded[@]}") ;;
  fuzz) pkgs=("${main[@]}" "${fuzz[@]}") ;;
  python) pkgs=("${main[@]}" "${python[@]}") ;;
  all) pkgs=("${main[@]}" "${test[@]}" "${embedded[@]}" "${python[@]}") ;;
  *) echo "setup.sh: unknown set '$what' (main, quick, test, embedded, python, fuzz, all)" >&2; exit 2 ;;
esac
missing=()
for p in "${pkgs[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
