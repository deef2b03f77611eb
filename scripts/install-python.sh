#!/usr/bin/env bash
# Sets up and installs the Python package azimuth on a fresh Debian machine: Debian's
# python3-dev, python3-numpy, python3-matplotlib (for examples/compare_filters.py's plot),
# python3-pybind11 (+ pybind11-dev), python3-pytest and the C++ build
# tools, then `pip install --no-build-isolation .` from this checkout into a virtual environment
# that sees Debian's numpy (--system-site-packages; Debian's own Python refuses pip installs).
# The environment: $AZIMUTH_VENV (default ~/.venvs/azimuth). Nothing is fetched from PyPI.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
venv=${AZIMUTH_VENV:-$HOME/.venvs/azimuth}
"$root/scripts/setup.sh" python
[ -x "$venv/bin/python" ] || /usr/bin/python3 -m venv --system-site-packages "$venv"
(cd "$root" && "$venv/bin/python" -m pip install --no-build-isolation --no-deps --no-index .)
"$venv/bin/python" -c "import azimuth; print('azimuth installed:', azimuth.__file__)"
echo "use it with: . $venv/bin/activate   (then python3 -c 'import azimuth')"
