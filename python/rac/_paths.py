"""Where the installed C++ headers and CMake package config are (like pybind11)."""

from __future__ import annotations

from pathlib import Path


def _package_dir(sub: str) -> Path:
    """The installed package folder holding ``sub`` (next to this file in a wheel install;
    next to the compiled ``_core`` in an editable install, where this file is the source)."""
    here = Path(__file__).resolve().parent
    if (here / sub).exists():
        return here
    try:
        from . import _core

        return Path(_core.__file__).resolve().parent
    except ImportError:  # pragma: no cover - a source tree without a build
        return here


def include_dir() -> str:
    """Folder holding ``rac/rac.hpp``: add it to the include path of a C++ build."""
    return str(_package_dir("include") / "include")


def cmake_dir() -> str:
    """Folder holding ``racConfig.cmake``: pass as ``-Drac_DIR=...`` (or put its
    prefix on ``CMAKE_PREFIX_PATH``) so that ``find_package(rac CONFIG)`` works."""
    return str(_package_dir("share") / "share" / "cmake" / "rac")
