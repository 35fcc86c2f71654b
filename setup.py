"""Build of the compiled extensions: the C++ planning extension (grasptool.planning._ompl)
against the system OMPL, and the C-shape search's C loops (grasptool.grasping.cshape._kernels).

Everything else about the package lives in pyproject.toml. The OMPL extension needs the Debian
packages libompl-dev, libeigen3-dev and a C++17 compiler (scripts/system-packages.txt). When
OMPL's headers are missing the package still installs, without motion planning. The C loops
need only a C compiler and Python's headers; when they cannot be built the package still
installs and the C-shape search runs its numpy forms (the same results, slower).
"""

import os
import sys
from pathlib import Path

from setuptools import Extension, setup

OMPL_INCLUDE = os.environ.get("GRASPTOOL_OMPL_INCLUDE", "/usr/include/ompl-1.5")
EIGEN_INCLUDE = os.environ.get("GRASPTOOL_EIGEN_INCLUDE", "/usr/include/eigen3")
SRC = Path("grasptool/planning/_ompl")

# Plain C on the Python C API (buffers in, no numpy headers, no pybind11). No FMA contraction:
# every product and sum is rounded as numpy rounds it, so the results are numpy's bit for bit.
ext_modules = [
    Extension(
        "grasptool.grasping.cshape._kernels",
        ["grasptool/grasping/cshape/_kernels.c"],
        extra_compile_args=["-O3", "-ffp-contract=off"],
        optional=True,
    )
]
if Path(OMPL_INCLUDE, "ompl/config.h").exists() and Path(EIGEN_INCLUDE, "Eigen/Geometry").exists():
    from pybind11.setup_helpers import Pybind11Extension

    ext_modules.append(
        Pybind11Extension(
            "grasptool.planning._ompl",
            [str(SRC / "module.cpp")],
            include_dirs=[OMPL_INCLUDE, EIGEN_INCLUDE, str(SRC)],
            libraries=["ompl"],
            cxx_std=17,
            # -O3 but no -march=native: the extension is built and run on different machines.
            extra_compile_args=["-O3"],
            depends=[str(SRC / "robot_checker.hpp")],
        )
    )
elif os.environ.get("GRASPTOOL_REQUIRE_OMPL"):
    sys.exit(f"OMPL headers not found under {OMPL_INCLUDE} (install libompl-dev libeigen3-dev)")
else:
    print(f"warning: OMPL headers not found under {OMPL_INCLUDE}; building without motion planning", file=sys.stderr)

setup(ext_modules=ext_modules)
