"""Builds the compiled core (core/, CMake) into mmagents.runtimes._core; the rest is pyproject.

The core is optional: with ``MMAGENTS_NO_CORE=1``, or where no C++ compiler or CMake is
found, the install goes on without it, says so in one line, and the Python agents run
everything. A compiler that is found but fails stops the install (set MMAGENTS_NO_CORE=1
to install without the core).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = Path(__file__).resolve().parent


class CMakeExtension(Extension):
    """An extension CMake builds from ``core/``."""

    def __init__(self, name: str) -> None:
        super().__init__(name, sources=[])


def _why_not() -> str | None:
    """Why the core is not to be built here, or None."""
    if os.environ.get("MMAGENTS_NO_CORE", "") not in ("", "0"):
        return "MMAGENTS_NO_CORE is set"
    if sys.version_info >= (3, 14):  # its tuples cache their hash, unset by a type's alloc
        return "the core's States and Steps are not made right for Python 3.14 yet"
    compiler = os.environ.get("CXX", "c++")
    if shutil.which(compiler) is None:
        return f"no C++ compiler ({compiler}) found"
    if shutil.which("cmake") is None:
        return "no cmake found"
    return None


def forget_other_configuration(build: Path, prefixes: str) -> None:
    """Remove ``build`` if CMake configured it against other prefixes than ``prefixes``.

    pip builds in a build environment of its own that it deletes afterwards, while the
    build directory stays in the source tree: configured again there, CMake would look for
    Pinocchio and Boost where its cache found them, in the environment that is gone, and
    fail. A directory configured against these prefixes is kept (an incremental build).
    """
    cache = build / "CMakeCache.txt"
    if not cache.is_file():
        return
    for line in cache.read_text(encoding="utf-8", errors="replace").splitlines():
        name, _, value = line.partition("=")
        if name.split(":", 1)[0] == "CMAKE_PREFIX_PATH":
            if value == prefixes:
                return
            break
    shutil.rmtree(build)


class BuildCore(build_ext):
    """Configure and build core/ with CMake against the pin wheel's libraries."""

    def build_extension(self, ext: Extension) -> None:
        """Build ``ext`` with CMake, or say in one line why it is not built."""
        why = _why_not()
        if why is not None:
            print(f"mmagents: {why}: the compiled core is not built, the Python agents will run")
            return
        import nanobind

        prefix = subprocess.check_output([sys.executable, "-m", "cmeel", "cmake"], text=True)
        out = Path(self.get_ext_fullpath(ext.name)).resolve().parent
        build = Path(self.build_temp).resolve() / "core"
        prefixes = f"{prefix.strip()};{nanobind.cmake_dir()}"
        forget_other_configuration(build, prefixes)
        build.mkdir(parents=True, exist_ok=True)
        configure = [
            "cmake",
            "-S",
            str(HERE / "core"),
            "-B",
            str(build),
            "-DCMAKE_BUILD_TYPE=Release",
            f"-DCMAKE_PREFIX_PATH={prefixes}",
            f"-DPython_EXECUTABLE={sys.executable}",
            f"-DCMAKE_LIBRARY_OUTPUT_DIRECTORY={out}",
        ]
        subprocess.check_call(configure)
        jobs = str(os.cpu_count() or 1)
        subprocess.check_call(["cmake", "--build", str(build), "--parallel", jobs])


setup(ext_modules=[CMakeExtension("mmagents.runtimes._core")], cmdclass={"build_ext": BuildCore})
