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
    # No RAC_BUILD_EXAMPLES: no CTest runs them here; installed_examples below builds and runs
    # them against the installed package, as a C++ user would. Building them here too cost
    # about 10 minutes of compile CPU for nothing (.ninja_log, two jobs: rt_loop 89 s,
    # panda_loop 225 s, urdf_loop 294 s).
    _run([_cmake(), "-S", ROOT, "-B", BUILD, *gen, "-DRAC_BUILD_TESTS=ON", "-DRAC_BUILD_EXAMPLES=OFF",
          f"-DPython_EXECUTABLE={sys.executable}", "-DCMAKE_BUILD_TYPE=Release"])
    _run([_cmake(), "--build", BUILD, "--parallel", str(os.cpu_count() or 2)], timeout=3600)
    return BUILD


def test_ctest_passes(cpp_build):
    p = _run(["ctest", "--test-dir", cpp_build, "--output-on-failure"], timeout=1800)
    print(p.stdout[-3000:])
    assert "100% tests passed" in p.stdout


@pytest.fixture(scope="module")
def installed_examples(tmp_path_factory):
    """examples/ configured against the pip-installed package (rac.cmake_dir()), as a C++
    user would: find_package(rac) with the optional component urdf. Returns (build folder,
    configure output, build(target)); each test builds the programs it runs."""
    if not (ROOT / "examples" / "CMakeLists.txt").is_file():
        pytest.skip("not run from a source checkout")
    build = tmp_path_factory.mktemp("examples")
    gen = ["-G", "Ninja"] if shutil.which("ninja") else []
    cfg = _run([_cmake(), "-S", ROOT / "examples", "-B", build, *gen, f"-Drac_DIR={rac.cmake_dir()}",
                f"-DPython_EXECUTABLE={sys.executable}", "-DCMAKE_BUILD_TYPE=Release"])

    def make(*targets):
        _run([_cmake(), "--build", build, "--target", *targets], timeout=1800)

    return build, cfg.stdout, make


def test_example_builds_against_installed_wheel(installed_examples):
    """find_package(rac) from the pip-installed package (rac.cmake_dir()), as a C++ user would."""
    build, _, make = installed_examples
    make("rt_loop", "panda_loop")
    exe = build / "rt_loop"
    p = _run([exe, "200"], timeout=120)
    assert "jitter" in p.stdout and "overruns" in p.stdout, p.stdout
    _check_panda_loop(build / "panda_loop")


def _tutorial_blocks():
    from test_docs import code_blocks

    return code_blocks((ROOT / "docs" / "tutorials" / "your_own_arm.md").read_text())


def test_urdf_loop_runs_the_tutorial_command(installed_examples, tmp_path):
    """examples/urdf_loop.cpp, the C++ part of docs/tutorials/your_own_arm.md: the page's
    URDF and the page's command (the block under "In C++"), run as the page shows it, 10 s
    at 1 kHz with the payload at 4 s; the outcome the page states (position error below
    1 mm, orientation below 0.5 degree, no fault, nothing allocated in the loop); a tip name
    the URDF does not have is refused with exit 3 and the loader's reason, bad arguments
    with exit 2. Every excerpt of the program that the page quotes is in the program."""
    build, configure_log, make = installed_examples
    if "urdf_loop not built" in configure_log:
        pytest.skip("urdfdom not found: pip install cmeel-urdfdom cmeel-urdfdom-headers (or liburdfdom-dev)")
    make("urdf_loop")
    exe = build / "urdf_loop"
    blocks = _tutorial_blocks()
    files = {v: c for _, c, k, v, _ in blocks if k == "test-file"}
    (tmp_path / "my_arm.urdf").write_text(files["my_arm.urdf"])
    source = (ROOT / "examples" / "urdf_loop.cpp").read_text()
    excerpts = [c for lang, c, k, v, _ in blocks if lang == "cpp"]
    assert excerpts, "the tutorial quotes no C++"
    for c in excerpts:  # the page quotes the program, it does not paraphrase it
        for line in c.strip().splitlines():
            assert line.strip() in source, f"tutorial line not in examples/urdf_loop.cpp: {line!r}"
    cmds = [cmd for lang, c, k, v, _ in blocks if lang == "bash" and "urdf_loop " in c
            for cmd in c.splitlines() if cmd.strip().startswith("./build/urdf_loop ")]
    assert len(cmds) == 1, cmds
    argv = cmds[0].split("#")[0].split()[1:]
    p = subprocess.run([exe, *argv], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    out = p.stdout
    print(out)
    assert p.returncode == 0, (p.returncode, out, p.stderr)
    assert "iiwa_like, 7 joints (base .. flange), pose task, 10000 periods" in out, out
    e_p = float(re.search(r"max \|e_p\| from 1 s on, outside 0.5 s after the payload: ([0-9.]+) mm", out).group(1))
    e_o = float(re.search(r"max \|e_o\|: ([0-9.]+) deg", out).group(1))
    assert e_p < 1.0 and e_o < 0.5, out
    assert re.search(r"payload ([0-9.]+) kg at 4.0 s", out), out
    assert "heap allocations in the loop: 0" in out, out
    assert "(no fault)" in out, out
    m = re.search(r"step compute time \[us\]: median ([0-9.]+)\s+p99 ([0-9.]+)\s+max ([0-9.]+)", out)
    assert m and 0.0 < float(m.group(1)) <= float(m.group(2)) <= float(m.group(3)), out
    # a tip the URDF does not have: the loader's reason, exit 3
    bad = subprocess.run([exe, "my_arm.urdf", "base", "no_such_link"], cwd=tmp_path, capture_output=True, text=True,
                         timeout=60)
    assert bad.returncode == 3, (bad.returncode, bad.stdout, bad.stderr)
    assert "tip_link 'no_such_link' is not a link of robot 'iiwa_like'" in bad.stderr, bad.stderr
    # a file that is not there: urdfdom refuses it, exit 3
    gone = subprocess.run([exe, "missing.urdf", "base", "flange"], cwd=tmp_path, capture_output=True, text=True,
                          timeout=60)
    assert gone.returncode == 3 and "could not read or parse 'missing.urdf'" in gone.stderr, gone.stderr
    # bad arguments: usage, exit 2
    for args in (["my_arm.urdf", "base"], ["my_arm.urdf", "base", "flange", "--seconds", "abc"],
                 ["my_arm.urdf", "base", "flange", "--frobnicate"]):
        u = subprocess.run([exe, *args], cwd=tmp_path, capture_output=True, text=True, timeout=60)
        assert u.returncode == 2 and "usage:" in u.stderr, (args, u.returncode, u.stderr)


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
