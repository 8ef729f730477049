"""The C++ URDF loader (rac/chain/urdf_loader.hpp, CMake component rac::urdf over urdfdom)
gives the same ChainDescription as the Python loader (rac.urdf), and rejects the same
inputs.

tests/cpp/urdf/ is a small CMake project that takes rac from this source tree and links
rac::urdf; its program urdf_to_json prints the description as JSON. Skipped, with the
reason, when cmake or urdfdom (PyPI cmeel-urdfdom + cmeel-urdfdom-headers, or the
system's liburdfdom-dev) is not available. Tolerance 1e-14: urdfdom turns rpy into a
quaternion, rac.urdf into a matrix."""

import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rac import urdf as ru

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / "build" / "urdf-loader"
ROBOTS = Path(ru.__file__).resolve().parent / "data" / "robots"


@pytest.fixture(scope="module")
def urdf_to_json():
    cmake = shutil.which("cmake")
    if cmake is None:
        pytest.skip("cmake not found (test extra)")
    if not (ROOT / "tests" / "cpp" / "urdf" / "CMakeLists.txt").is_file():
        pytest.skip("not run from a source checkout")
    gen = ["-G", "Ninja"] if shutil.which("ninja") else []
    p = subprocess.run([cmake, "-S", ROOT / "tests" / "cpp" / "urdf", "-B", BUILD, *gen, "-DCMAKE_BUILD_TYPE=Release",
                        f"-DPython_EXECUTABLE={sys.executable}"], capture_output=True, text=True)
    if p.returncode != 0:
        if "rac::urdf was not configured" in p.stdout + p.stderr:
            pytest.skip("urdfdom not found: pip install cmeel-urdfdom cmeel-urdfdom-headers (or liburdfdom-dev)")
        raise AssertionError(p.stdout[-4000:] + p.stderr[-4000:])
    p = subprocess.run([cmake, "--build", BUILD], capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-4000:]
    exe = BUILD / "urdf_to_json"

    def run(path, base, tip, locked=None, gravity=None):
        args = [str(exe), str(path), base, tip] + [f"{k}={v!r}" for k, v in (locked or {}).items()]
        if gravity is not None:
            args += ["--gravity", *map(repr, gravity)]
        return subprocess.run(args, capture_output=True, text=True, timeout=60)

    return run


def assert_same(cpp: dict, py: ru.ChainDescription, tol=1e-14):
    assert cpp["name"] == py.name and len(cpp["joints"]) == py.dof
    np.testing.assert_allclose(cpp["tip"], py.tip, rtol=0, atol=tol)
    np.testing.assert_array_equal(cpp["gravity"], py.gravity)
    assert sorted(cpp["notes"]) == sorted(py.notes)  # same sentences (C++ orders locked joints by name)
    for c, p in zip(cpp["joints"], py.joints):
        assert (c["name"], c["link"], c["type"]) == (p.name, p.link, p.type)
        np.testing.assert_allclose(c["placement"], p.placement, rtol=0, atol=tol)
        np.testing.assert_allclose(c["axis"], p.axis, rtol=0, atol=tol)
        np.testing.assert_allclose(c["inertia"], p.inertia, rtol=0, atol=tol * max(1.0, np.abs(p.inertia).max()))
        for k in ("lower", "upper", "velocity", "effort", "damping", "friction"):
            assert c[k] == getattr(p, k), (p.name, k)


@pytest.mark.parametrize("urdf, base, tip, locked, gravity", [
    ("panda.urdf", "panda_link0", "panda_link8", {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}, None),
    ("panda.urdf", "panda_link0", "panda_link8", {"panda_finger_joint1": 0.03}, None),  # the mimic finger follows
    ("panda.urdf", "panda_link0", "panda_hand_tcp", {"panda_finger_joint1": 0.01, "panda_joint7": 0.5}, None),
    ("ur5.urdf", "base_link", "tool0", None, None),
    ("ur5.urdf", "world", "wrist_2_link", {"wrist_3_joint": 0.2}, None),
    ("two_link.urdf", "base", "tip", None, (0.0, -9.8, 0.0)),
])
def test_cpp_loader_equals_python_loader(urdf_to_json, urdf, base, tip, locked, gravity):
    p = urdf_to_json(ROBOTS / urdf, base, tip, locked, gravity)
    assert p.returncode == 0, p.stderr
    py = ru.load_urdf(ROBOTS / urdf, base, tip, locked, gravity if gravity is not None else (0.0, 0.0, -9.81))
    assert_same(json.loads(p.stdout), py)


@pytest.mark.parametrize("seed", range(6))
def test_cpp_loader_on_random_trees(urdf_to_json, tmp_path, seed):
    from test_urdf import random_tree

    rng = np.random.default_rng(500 + seed)
    xml, tip, locked = random_tree(rng, 2 + seed)
    path = tmp_path / "random.urdf"
    path.write_text(xml)
    p = urdf_to_json(path, "root", tip, locked)
    assert p.returncode == 0, p.stderr
    assert_same(json.loads(p.stdout), ru.load_urdf(path, "root", tip, locked), tol=1e-13)


# A non-numeric mass makes urdfdom drop the link's <inertial> with an error in its log and
# load the rest: the C++ loader refuses the file with urdfdom's words.
URDFDOM_DROPS = {"link 'side': mass"}


def test_cpp_loader_rejects_what_python_rejects(urdf_to_json, tmp_path):
    """Every broken URDF of test_urdf.py is rejected (exit 2). The message names the
    element as the Python loader's does, except where urdfdom itself refuses the file
    (then it says so and urdfdom prints its reason)."""
    from test_urdf import BAD_CASES, write

    same, by_urdfdom = 0, 0
    for i, (body, base, tip, locked, match) in enumerate(BAD_CASES):
        if locked and not all(isinstance(v, (int, float)) for v in locked.values()):
            continue  # the command line takes numbers only
        path = write(tmp_path, body, name=f"robot{i}")
        if "robot 'robot'" in match:
            match = match.replace("robot 'robot'", f"robot 'robot{i}'")
        with pytest.raises(ValueError):
            ru.load_urdf(path, base, tip, locked)
        p = urdf_to_json(path, base, tip, locked)
        if match in URDFDOM_DROPS:
            # urdfdom logs an error, drops the <inertial> it cannot parse and would go on
            assert p.returncode == 2 and "Could not parse inertial element" in p.stderr, p.stderr
            assert "as written (it would load the rest)" in p.stderr, p.stderr
            continue
        assert p.returncode == 2, (match, p.stdout, p.stderr)
        if re.search(match, p.stderr):
            same += 1
        else:
            assert "urdfdom could not" in p.stderr, (match, p.stderr)
            by_urdfdom += 1
    print(f"C++ loader: {same} rejections with the Python loader's message, {by_urdfdom} by urdfdom's parser")
    assert same >= 15


HOSTILE_NUMBERS = ["nan", "inf", "-inf", "1e308", "-1e308", "1e-320", "0", "-1", "", "abc", "1e999", "0x10", "1,5",
                   " 2 ", "+3", "1e3", "-0"]
NUMBER = re.compile(r"-?\d+(\.\d*)?([eE][-+]?\d+)?")
FUZZED_ARMS = [("panda.urdf", "panda_link0", "panda_link8", {"panda_finger_joint1": 0.0}),
               ("ur5.urdf", "base_link", "tool0", {}), ("two_link.urdf", "base", "tip", {})]


def mutate(text: str, rng) -> str:
    """One to three random edits: truncation, a stray markup character, a number replaced
    by a hostile one (twice as likely), a line deleted or repeated, a byte changed."""
    for _ in range(rng.randint(1, 3)):
        k = rng.randrange(7)
        if k == 0:
            text = text[:rng.randrange(len(text) + 1)]
        elif k == 1:
            i = rng.randrange(len(text) + 1)
            text = text[:i] + rng.choice("<>&\"'=/") + text[i:]
        elif k in (2, 3):
            found = list(NUMBER.finditer(text))
            if found:
                m = rng.choice(found)
                text = text[:m.start()] + rng.choice(HOSTILE_NUMBERS) + text[m.end():]
        elif k in (4, 5):
            lines = text.split("\n")
            i = rng.randrange(len(lines))
            if k == 4:
                del lines[i]
            else:
                lines.insert(i, lines[rng.randrange(len(lines))])
            text = "\n".join(lines)
        elif text:
            i = rng.randrange(len(text))
            text = text[:i] + chr(rng.randrange(1, 127)) + text[i + 1:]
    return text


def test_cpp_loader_fuzzed_against_python_loader(urdf_to_json, tmp_path):
    """1000 seeded mutations of the shipped arms through both loaders: neither crashes (the
    C++ program exits 0 or 2; the Python loader raises ValueError only); where both load,
    the descriptions are equal; the C++ loader accepts what the Python loader refuses only
    where the Python loader's reason is the XML ("not a readable URDF": urdfdom's tinyxml2
    reads text that is not well-formed and ignores the declared encoding; docs/arm.md), never for the data (a dropped <inertial> was such a
    case: urdfdom's logged errors now refuse the file)."""
    import random
    import warnings

    rng = random.Random(20261224)
    counts = {"both load, equal": 0, "both refuse": 0, "C++ lenient XML": 0, "C++ stricter": 0}
    for i in range(1000):
        name, base, tip, locked = rng.choice(FUZZED_ARMS)
        text = mutate((ROBOTS / name).read_text(), rng)
        path = tmp_path / f"m{i}.urdf"
        path.write_text(text, encoding="utf-8", errors="replace")
        py_error = None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                py = ru.load_urdf(path, base, tip, locked)
            except ValueError as e:
                py_error = str(e)
        p = urdf_to_json(path, base, tip, locked)
        assert p.returncode in (0, 2), (i, p.returncode, p.stderr[-2000:])
        if p.returncode == 0 and py_error is None:
            assert_same(json.loads(p.stdout), py, tol=1e-13)
            counts["both load, equal"] += 1
        elif p.returncode == 2 and py_error is not None:
            counts["both refuse"] += 1
        elif p.returncode == 0:
            assert "not a readable URDF" in py_error, (i, py_error)  # the XML, not the data
            counts["C++ lenient XML"] += 1
        else:
            assert p.stderr.startswith("error: "), p.stderr
            counts["C++ stricter"] += 1
    print("C++ loader against the Python loader on 1000 mutated URDFs:", counts)
    assert counts["both load, equal"] >= 100 and counts["both refuse"] >= 500


CONSUMER_CMAKE = """cmake_minimum_required(VERSION 3.18)
project(consumer LANGUAGES CXX)
find_package(rac REQUIRED COMPONENTS urdf)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE rac::urdf)
"""
CONSUMER_CPP = """#include <rac/chain/chain.hpp>
#include <rac/chain/urdf_loader.hpp>
#include <cstdio>
int main(int, char** argv) {
  const rac::SerialChain<6> ur5(rac::chain_from_urdf_file(argv[1], "base_link", "tool0"));
  rac::ChainData<6> data;
  rac::JointVec<6> q;
  q << 0.1, -0.2, 0.3, -0.4, 0.5, -0.6;
  const rac::JointVec<6> g = rac::gravity_torque(ur5, data, q);
  for (int i = 0; i < 6; ++i) std::printf("%.17g\\n", g[i]);
}
"""


def test_component_from_the_installed_package(urdf_to_json, tmp_path):
    """find_package(rac COMPONENTS urdf) from the pip-installed package, as a C++ user would;
    the program's g(q) equals rac.Arm.ur5().gravity(q)."""
    import rac

    (tmp_path / "CMakeLists.txt").write_text(CONSUMER_CMAKE)
    (tmp_path / "consumer.cpp").write_text(CONSUMER_CPP)
    gen = ["-G", "Ninja"] if shutil.which("ninja") else []
    p = subprocess.run([shutil.which("cmake"), "-S", tmp_path, "-B", tmp_path / "b", *gen, f"-Drac_DIR={rac.cmake_dir()}",
                        f"-DPython_EXECUTABLE={sys.executable}", "-DCMAKE_BUILD_TYPE=Release"],
                       capture_output=True, text=True)
    if p.returncode != 0 and "urdf_loader" not in str(list(Path(rac.include_dir()).rglob("urdf_loader.hpp"))):
        pytest.skip("the installed package predates the urdf component")
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    p = subprocess.run([shutil.which("cmake"), "--build", tmp_path / "b"], capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    out = subprocess.run([tmp_path / "b" / "consumer", ROBOTS / "ur5.urdf"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    g = np.array([float(x) for x in out.stdout.split()])
    np.testing.assert_allclose(g, rac.Arm.ur5().gravity([0.1, -0.2, 0.3, -0.4, 0.5, -0.6]), rtol=0, atol=1e-12)
