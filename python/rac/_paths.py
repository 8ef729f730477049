"""Where the installed C++ headers and CMake package config are (like pybind11)."""

from __future__ import annotations

from pathlib import Path


def include_dir() -> str:
    """Folder holding ``rac/rac.hpp``: add it to the include path of a C++ build."""
    return str(Path(__file__).resolve().parent / "include")


def cmake_dir() -> str:
    """Folder holding ``racConfig.cmake``: pass as ``-Drac_DIR=...`` (or put its
    prefix on ``CMAKE_PREFIX_PATH``) so that ``find_package(rac CONFIG)`` works."""
    return str(Path(__file__).resolve().parent / "share" / "cmake" / "rac")
