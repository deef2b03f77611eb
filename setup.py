"""Builds the extension azimuth._core with CMake (the same sources as the C++ library) and
installs it with the pure-Python layer of python/azimuth.

AZIMUTH_CMAKE_BUILD_DIR=DIR reuses an existing CMake build directory (its libraries are already
compiled: only the module is built); otherwise a fresh Release build of the libraries and the
module is made in the setuptools build directory. AZIMUTH_JOBS sets the parallel jobs.
"""
import os
import pathlib
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = pathlib.Path(__file__).parent.resolve()


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        reuse = os.environ.get("AZIMUTH_CMAKE_BUILD_DIR")
        build = pathlib.Path(reuse or (pathlib.Path(self.build_temp) / "cmake")).resolve()
        build.mkdir(parents=True, exist_ok=True)
        args = ["cmake", "-S", str(ROOT), "-B", str(build), "-DAZIMUTH_PYTHON=ON",
                f"-DPython_EXECUTABLE={sys.executable}"]
        if not reuse:
            args += ["-DCMAKE_BUILD_TYPE=Release", "-DAZIMUTH_BUILD_TESTS=OFF",
                     "-DAZIMUTH_BUILD_BENCHMARKS=OFF", "-DAZIMUTH_BUILD_APPS=OFF"]
        subprocess.check_call(args)
        jobs = os.environ.get("AZIMUTH_JOBS", str(os.cpu_count() or 1))
        subprocess.check_call(["cmake", "--build", str(build), "--target", "azimuth_python",
                               "-j", jobs])
        built = next((build / "python" / "azimuth").glob("_core*.so"))
        target = pathlib.Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built, target)


setup(
    packages=["azimuth"],
    package_dir={"azimuth": "python/azimuth"},
    package_data={"azimuth": ["py.typed", "*.pyi"]},
    ext_modules=[CMakeExtension("azimuth._core")],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
)
