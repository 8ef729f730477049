"""Build and run the C++ tests (CTest) and the installed-package example from pytest,
so that the README's one test command covers C++ and Python.

Uses cmake and ninja from the `test` extra and Eigen from cmeel-eigen (or the
system). The build tree is kept in build/cpp-tests so reruns are incremental."""

import os
import re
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
    _check_panda_loop(tmp_path / "panda_loop")


def _check_panda_loop(exe):
    """examples/panda_loop.cpp: 0.3 s of the Panda at 1 kHz (--duration), exit 0, the
    step's timing and the status printed; a bad option exits 2."""
    p = _run([exe, "--duration", "0.3"], timeout=120)
    out = p.stdout
    assert "300 periods" in out, out
    m = re.search(r"step compute time \[us\]: median ([0-9.]+)\s+p99 ([0-9.]+)\s+max ([0-9.]+)", out)
    assert m, out
    median, p99, worst = map(float, m.groups())
    assert 0.0 < median <= p99 <= worst, out
    assert "(no fault)" in out and "jitter" in out and "overruns" in out, out
    # The final task error of the true tip: from the 20 mm initial error the loop converges
    # (alpha = 40 1/s: e^-12 of it after 0.3 s, plus the tracking error of the circle).
    e = float(re.search(r"final \|e\| = ([0-9.]+) mm", out).group(1))
    assert e < 5.0, out
    bad = subprocess.run([exe, "--duration", "abc"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "usage" in bad.stderr, (bad.returncode, bad.stderr)
