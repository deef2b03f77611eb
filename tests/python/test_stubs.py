"""The package's type stub is generated from one source and matches the installed module.

python/azimuth/__init__.pyi is written by scripts/gen-python-stubs.py from the annotated signatures
of azimuth/_api.py and the core's table of status bits; here it must equal what the generator
writes now, and mypy's stubtest must find it consistent with the module as installed (every name,
signature and Status member). The private module azimuth._api is the stub's source, not a stub
target (tests/python/stubtest-allowlist.txt).
"""
import importlib.metadata
import importlib.util
import os
import pathlib
import subprocess
import sys

import pytest

import azimuth

SOURCE = pathlib.Path(os.environ.get("AZIMUTH_SOURCE_DIR", pathlib.Path(__file__).parents[2]))


def test_stub_in_the_tree_is_what_the_generator_writes():
    r = subprocess.run([sys.executable, str(SOURCE / "scripts" / "gen-python-stubs.py"), "--check"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_installed_stub_matches_the_module():
    if importlib.util.find_spec("mypy") is None:
        pytest.skip("mypy not installed (Debian: python3-mypy): stubtest not run")
    r = subprocess.run([sys.executable, "-m", "mypy.stubtest", "azimuth", "--allowlist",
                        str(SOURCE / "tests" / "python" / "stubtest-allowlist.txt")],
                       capture_output=True, text=True, cwd="/")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Success" in r.stdout


def test_the_package_exposes_its_api_only():
    public = {n for n in dir(azimuth) if not n.startswith("_")}
    assert public == set(azimuth.__all__) - {"__version__"}, public ^ set(azimuth.__all__)
    assert azimuth.__version__ == importlib.metadata.version("azimuth")


def test_status_names_and_texts_are_the_core_table():
    assert azimuth.Status.GAP == 131072
    d = azimuth.Status.describe(azimuth.Status.GAP | azimuth.Status.REST)
    assert set(d) == {"GAP", "REST"}
    assert "samples were lost" in d["GAP"] and "qkf only" in d["REST"]
