"""Build and run the C++ tests (CTest) and the installed-package example from pytest,
so that the README's one test command covers C++ and Python.

Uses cmake and ninja from the `test` extra and Eigen from cmeel-eigen (or the
system). The build tree is kept in build/cpp-tests so reruns are incremental."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import rac

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / "build" / "cpp-tests"


def _cmake():
    exe = shutil.which("cmake")
    if exe is None:
        pytest.fail("cmake not found: install the test extra (pip install '.[test]')")
    return exe


def _run(cmd, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if p.returncode != 0:
        raise AssertionError(f"{' '.join(map(str, cmd))} failed ({p.returncode}):\n{p.stdout[-6000:]}\n{p.stderr[-6000:]}")
    return p


@pytest.fixture(scope="module")
def cpp_build():
    if not (ROOT / "CMakeLists.txt").is_file():
        pytest.skip("not run from a source checkout")
    gen = ["-G", "Ninja"] if shutil.which("ninja") else []
    _run([_cmake(), "-S", ROOT, "-B", BUILD, *gen, "-DRAC_BUILD_TESTS=ON", "-DRAC_BUILD_EXAMPLES=ON",
          f"-DPython_EXECUTABLE={sys.executable}", "-DCMAKE_BUILD_TYPE=Release"])
    _run([_cmake(), "--build", BUILD, "--parallel", str(os.cpu_count() or 2)], timeout=3600)
    return BUILD


def test_ctest_passes(cpp_build):
    p = _run(["ctest", "--test-dir", cpp_build, "--output-on-failure"], timeout=1800)
    print(p.stdout[-3000:])
    assert "100% tests passed" in p.stdout


def test_example_builds_against_installed_wheel(tmp_path):
    """find_package(rac) from the pip-installed package (rac.cmake_dir()), as a C++ user would."""
    if not (ROOT / "examples" / "CMakeLists.txt").is_file():
        pytest.skip("not run from a source checkout")
    gen = ["-G", "Ninja"] if shutil.which("ninja") else []
    _run([_cmake(), "-S", ROOT / "examples", "-B", tmp_path, *gen, f"-Drac_DIR={rac.cmake_dir()}",
          f"-DPython_EXECUTABLE={sys.executable}", "-DCMAKE_BUILD_TYPE=Release"])
    _run([_cmake(), "--build", tmp_path], timeout=900)
    exe = tmp_path / "rt_loop"
    p = _run([exe, "200"], timeout=120)
    assert "jitter" in p.stdout and "overruns" in p.stdout, p.stdout
