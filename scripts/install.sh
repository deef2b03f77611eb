#!/usr/bin/env bash
# Installs the azimuth command line for this user: sets up what it needs (Debian packages),
# builds it (as scripts/run.sh does, into build-main/) and installs it with `cmake --install`
# into PREFIX (default ~/.local: the command in ~/.local/bin, the libraries, headers and the
# C API's pkg-config file beside it). Says how to put PREFIX/bin on PATH when it is not.
#   ./scripts/install.sh [PREFIX]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
prefix=${1:-$HOME/.local}
"$root/scripts/setup.sh" main
build="${BUILD_DIR:-$root/build-main}"
BUILD_DIR="$build" "$root/scripts/build.sh" -DAZIMUTH_BUILD_TESTS=OFF -DAZIMUTH_BUILD_BENCHMARKS=OFF
cmake --install "$build" --prefix "$prefix" >/dev/null
echo "installed $prefix/bin/azimuth ($("$prefix/bin/azimuth" --version))"
case ":$PATH:" in
  *":$prefix/bin:"*) echo "$prefix/bin is on PATH: run azimuth --help" ;;
  *) echo "$prefix/bin is not on PATH: add it with"
     echo "  echo 'export PATH=\"$prefix/bin:\$PATH\"' >> ~/.bashrc && export PATH=\"$prefix/bin:\$PATH\"" ;;
esac
