"""The one C++ kernel (Pinocchio's headers; the C kernels are listed in pyproject.toml).

Its headers come from the build requirements (pyproject.toml [build-system]): Pinocchio and
Boost from the ``libpinocchio`` wheel, Eigen from ``cmeel-eigen``, all installed under a
``cmeel.prefix`` folder of a site-packages. Pinocchio is used header-only: nothing is
linked, so the kernel does not depend on the version of the ``pin`` installed beside it.
"""

from __future__ import annotations

import sys
from pathlib import Path

from setuptools import Extension, setup


def _cmeel_include(name: str) -> str:
    """The cmeel include folder holding ``name`` on this build's sys.path."""
    for entry in sys.path:
        folder = Path(entry, "cmeel.prefix", "include")
        if (folder / name).is_dir():
            return str(folder)
    raise SystemExit(
        f"coordtool build: no cmeel.prefix/include/{name} on sys.path; the build "
        "requirements libpinocchio and cmeel-eigen provide it (pip installs them)"
    )


_ARM = Extension(
    "coordtool.kernels.arm",
    ["coordtool/kernels/arm.pyx"],
    language="c++",
    include_dirs=[
        "coordtool/kernels",
        _cmeel_include("pinocchio"),
        str(Path(_cmeel_include("eigen3"), "eigen3")),
    ],
    # the definitions Pinocchio's own CMake targets require of their users
    define_macros=[
        ("BOOST_MPL_LIMIT_LIST_SIZE", "30"),
        ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
        ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None),
        ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
    ],
    # -g0: without it, 50 MB of debug information
    extra_compile_args=["-std=c++17", "-O2", "-g0", "-Wno-deprecated-declarations"],
    depends=["coordtool/kernels/arm_model.hpp"],
)

setup(ext_modules=[_ARM])
