"""Build of the C++ planning extension (grasptool.planning._ompl) against the system OMPL.

Everything else about the package lives in pyproject.toml. The extension needs the Debian
packages libompl-dev, libeigen3-dev and a C++17 compiler (scripts/system-packages.txt). When
OMPL's headers are missing the package still installs, without motion planning.
"""

import os
import sys
from pathlib import Path

from setuptools import setup

OMPL_INCLUDE = os.environ.get("GRASPTOOL_OMPL_INCLUDE", "/usr/include/ompl-1.5")
EIGEN_INCLUDE = os.environ.get("GRASPTOOL_EIGEN_INCLUDE", "/usr/include/eigen3")
SRC = Path("grasptool/planning/_ompl")

ext_modules = []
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
