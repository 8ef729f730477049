"""The documentation keeps its word: the site builds with warnings as errors, every code
block of README.md and docs/ runs (the convention is at the top of docs/index.md), the
README's C++ consumer builds against the installed wheel, and no tracked file names a
path outside the repository."""

from __future__ import annotations

import importlib.metadata
import os
import re
import shutil
import subprocess
import sys
import time
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

import rac

ROOT = Path(__file__).resolve().parents[2]
DIST = "rac-control"


def _tracked() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return [ROOT / p for p in out.splitlines() if (ROOT / p).is_file()]


# ---- self-contained ----------------------------------------------------------------------------

# Written in pieces so that this file does not match itself.
_OUTSIDE = [re.compile(p) for p in (
    r"\.\./" + "shared", "shared" + r"/(paper|design)", r"(?<![\w.])/" + r"work/", "paper/" + "ERRATA",
    "ERRATA" + r"\.md", r"\bERRATA (point|controller|\d)",
)]


def test_no_tracked_file_names_a_path_outside_the_repository():
    bad = []
    for p in _tracked():
        try:
            text = p.read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError):
            continue  # binary
        for n, line in enumerate(text.splitlines(), 1):
            for pat in _OUTSIDE:
                if pat.search(line):
                    bad.append(f"{p.relative_to(ROOT)}:{n}: {line.strip()[:120]}")
    assert not bad, "files naming paths outside the repository:\n" + "\n".join(bad)


def test_errata_page_has_every_correction_and_its_check():
    text = (ROOT / "docs" / "errata.md").read_text()
    heads = re.findall(r"^### ((?:A|C)\d+)\. ", text, re.M)
    assert heads == [f"A{i}" for i in range(1, 8)] + [f"C{i}" for i in range(1, 11)]
    for part in re.split(r"^### ", text, flags=re.M)[1:]:
        assert "*Checked by:*" in part and "test_" in part, part[:60]
        for name in re.findall(r"`(test_\w+)`", part):  # every test named exists
            hits = [p for p in (ROOT / "tests").rglob("test_*") if re.search(rf"\b{name}\b", p.read_text())]
            assert hits, f"errata {part[:4]}: no test called {name}"


# ---- one version ------------------------------------------------------------------------------

def test_one_version_everywhere():
    v = rac.__version__
    assert importlib.metadata.version(DIST) == v
    cff = (ROOT / "CITATION.cff").read_text()
    assert re.search(rf'^version: "{re.escape(v)}"', cff, re.M)
    assert f"## {v}" in (ROOT / "CHANGELOG.md").read_text()
    cmake = (ROOT / "CMakeLists.txt").read_text()
    assert "_version.py" in cmake and not re.search(r"project\(rac VERSION \d", cmake)
    assert re.search(r'dynamic = \["version"\]', (ROOT / "pyproject.toml").read_text())
    assert (ROOT / "LICENSE").read_text().startswith("BSD 3-Clause License")


def test_install_hints_name_the_distribution():
    bad = []
    for p in _tracked():
        if p.suffix not in (".py", ".md", ".txt", ".cmake", ".toml") or p.name == "test_docs.py":
            continue
        for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1):
            if re.search(r"pip install ['\"]?rac(\[|['\"\s]|$)", line):
                bad.append(f"{p.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not bad, "install hints naming the wrong PyPI project:\n" + "\n".join(bad)


# ---- code blocks -------------------------------------------------------------------------------

FENCE_OPEN = re.compile(r"^```([\w+-]*)\s*$")
MARK = re.compile(r"^<!--\s*(skip-test|test-file):\s*(.+?)\s*-->\s*$")


def code_blocks(text: str):
    """(language, code, marker kind, marker value, line) for each fenced block."""
    lines = text.splitlines()
    out, i = [], 0
    while i < len(lines):
        m = FENCE_OPEN.match(lines[i])
        if not m:
            i += 1
            continue
        prev = next((lines[j] for j in range(i - 1, -1, -1) if lines[j].strip()), "")
        mark = MARK.match(prev.strip())
        j = i + 1
        while j < len(lines) and not lines[j].startswith("```"):
            j += 1
        out.append((m.group(1), "\n".join(lines[i + 1:j]) + "\n", mark.group(1) if mark else None,
                    mark.group(2) if mark else None, i + 1))
        i = j + 1
    return out


def shell_commands(code: str) -> list[str]:
    joined = re.sub(r"\\\n\s*", " ", code)
    cmds = []
    for line in joined.splitlines():
        out, quote = [], None
        for k, ch in enumerate(line):  # drop a # comment outside quotes
            if quote:
                quote = None if ch == quote else quote
            elif ch in "'\"":
                quote = ch
            elif ch == "#" and (k == 0 or line[k - 1].isspace()):
                break
            out.append(ch)
        cmd = "".join(out).strip()
        if cmd:
            cmds.append(cmd)
    return cmds


def _pages():
    pages = [ROOT / "README.md"] + sorted((ROOT / "docs").rglob("*.md"))
    return [p for p in pages if "tutorials" not in p.relative_to(ROOT).parts]


def _env():
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    env["MPLBACKEND"] = "Agg"
    return env


def test_every_block_follows_the_convention():
    problems = []
    for page in _pages() + sorted((ROOT / "docs" / "tutorials").glob("*.md")):
        for lang, code, kind, value, line in code_blocks(page.read_text()):
            where = f"{page.relative_to(ROOT)}:{line}"
            if kind == "skip-test":
                if len(value) < 10:
                    problems.append(f"{where}: skip-test needs a reason")
                continue
            if lang in ("python", "text") or kind == "test-file":
                continue
            if lang in ("bash", "sh", "console"):
                bad = [c for c in shell_commands(code) if not c.startswith(("rac ", "python "))]
                if bad:
                    problems.append(f"{where}: '{bad[0]}' is neither `rac ...` nor `python ...`; mark the block skip-test")
                continue
            problems.append(f"{where}: a ```{lang or '(no language)'} block needs <!-- test-file: NAME --> or "
                            "<!-- skip-test: reason --> above it (or the language python, bash or text)")
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("page", _pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_code_blocks_run(page, tmp_path, monkeypatch):
    blocks = code_blocks(page.read_text())
    if not any(k != "skip-test" and lang in ("python", "bash", "sh", "console") for lang, _, k, _, _ in blocks):
        pytest.skip("no runnable block")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", [page.name])
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ns: dict = {"__name__": "__main__"}
    for lang, code, kind, value, line in blocks:
        where = f"{page.relative_to(ROOT)}:{line}"
        if kind == "skip-test":
            continue
        if kind == "test-file":
            dest = tmp_path / value
            dest.parent.mkdir(parents=True, exist_ok=True)
            dest.write_text(code)
            continue
        if lang == "python":
            t0 = time.perf_counter()
            exec(compile(code, where, "exec"), ns)
            plt.close("all")
            print(f"{where}: python block ran in {time.perf_counter() - t0:.1f} s")
        elif lang in ("bash", "sh", "console"):
            for cmd in shell_commands(code):
                t0 = time.perf_counter()
                p = subprocess.run(["bash", "-c", cmd], cwd=tmp_path, env=_env(), capture_output=True, text=True,
                                   timeout=900)
                print(f"{where}: `{cmd}` -> {p.returncode} in {time.perf_counter() - t0:.1f} s; "
                      f"tail: {p.stdout.strip().splitlines()[-1:] }")
                assert p.returncode == 0, f"{where}: `{cmd}` exited {p.returncode}\n{p.stdout[-1500:]}\n{p.stderr[-1500:]}"


def test_readme_cpp_consumer_builds_against_the_installed_wheel(tmp_path):
    """The README's CMakeLists.txt + main.cpp, configured with -Drac_DIR=$(python -m rac
    --cmake-dir) and no Python for CMake to ask: Eigen must come from the config alone."""
    if shutil.which("c++") is None and shutil.which("g++") is None:
        pytest.skip("no C++ compiler")
    cmake = shutil.which("cmake", path=os.path.dirname(sys.executable)) or shutil.which("cmake")
    if cmake is None:
        pytest.skip("no cmake")
    files = {v: c for _, c, k, v, _ in code_blocks((ROOT / "README.md").read_text()) if k == "test-file"}
    assert {"CMakeLists.txt", "main.cpp"} <= set(files), sorted(files)
    src = tmp_path / "src"
    src.mkdir()
    for name, code in files.items():
        (src / name).write_text(code)
    cmake_dir = subprocess.run([sys.executable, "-m", "rac", "--cmake-dir"], capture_output=True, text=True,
                               check=True).stdout.strip()
    gen = ["-G", "Ninja"] if shutil.which("ninja", path=os.path.dirname(sys.executable)) or shutil.which("ninja") else []
    env = _env()
    env.pop("CMAKE_PREFIX_PATH", None)
    cfg = subprocess.run([cmake, "-S", str(src), "-B", str(tmp_path / "build"), *gen, f"-Drac_DIR={cmake_dir}",
                          "-DCMAKE_DISABLE_FIND_PACKAGE_Python=ON", "-DCMAKE_BUILD_TYPE=Release"],
                         capture_output=True, text=True, env=env, timeout=300)
    assert cfg.returncode == 0, cfg.stdout[-3000:] + cfg.stderr[-3000:]
    b = subprocess.run([cmake, "--build", str(tmp_path / "build"), "--parallel", "1"], capture_output=True,
                       text=True, env=env, timeout=900)
    assert b.returncode == 0, b.stdout[-3000:] + b.stderr[-3000:]
    exe = tmp_path / "build" / "my_robot"
    run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and "tau" in run.stdout, run.stdout + run.stderr


# ---- the site -----------------------------------------------------------------------------------

class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.links, self.ids = [], set()

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        for key in ("href", "src"):
            if a.get(key):
                self.links.append(a[key])


def test_site_builds_strict_and_every_link_resolves(tmp_path):
    pytest.importorskip("mkdocs", reason="the docs extra is not installed: pip install '.[docs]'")
    pytest.importorskip("mkdocstrings")
    site = tmp_path / "site"
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(ROOT / "mkdocs.yml"),
                        "-d", str(site)], cwd=ROOT, capture_output=True, text=True, env=_env(), timeout=600)
    wall = time.perf_counter() - t0
    print(f"mkdocs build --strict: {wall:.1f} s, index page {site / 'index.html'}")
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-5000:]
    assert (site / "index.html").is_file()
    # every docs page is in the site (the hook adds pages the nav does not list)
    for md in (ROOT / "docs").rglob("*.md"):
        rel = md.relative_to(ROOT / "docs")
        if md.name.endswith("_SECTION.md"):
            continue
        assert (site / rel.with_suffix(".html")).is_file(), f"{rel} is missing from the site"
    # the API pages carry the documented objects
    py = (site / "api" / "python.html").read_text()
    for name in ("rac.run.simulate", "rac.results.SimulationResult.load", "rac.config.load_scenario",
                 "rac._core.ControllerConfig", "rac._core.Controller.step", "rac.plots.task_space_path"):
        assert f'id="{name}"' in py, name
    cpp = (site / "api" / "cpp.html").read_text()
    for header in sorted((ROOT / "cpp" / "include").rglob("*.hpp")):
        assert header.relative_to(ROOT / "cpp" / "include").as_posix() in cpp, header
    assert "forward_kinematics" in cpp and "ControllerConfig" in cpp
    for tut in ("first_run", "control_loop", "provenance", "your_own_arm"):
        page = (site / "tutorials" / f"{tut}.html").read_text()
        assert "Output (run when the site was built" in page and "data:image/png;base64," in page, tut
    # internal links and anchors resolve
    broken = []
    pages = {h: _parse(h) for h in site.rglob("*.html")}
    for html, parsed in pages.items():
        for link in parsed.links:
            u = urlsplit(link)
            if u.scheme or link.startswith(("//", "mailto:")):
                continue
            base = site if u.path.startswith("/") else html.parent  # 404.html links from the site root
            target = html if not u.path else (base / unquote(u.path).lstrip("/")).resolve()
            if target.is_dir():
                target = target / "index.html"
            if not target.exists():
                broken.append(f"{html.relative_to(site)} -> {link}")
            elif u.fragment and target.suffix == ".html":
                ids = pages[target].ids if target in pages else _parse(target).ids
                if unquote(u.fragment) not in ids:
                    broken.append(f"{html.relative_to(site)} -> {link} (no such anchor)")
    assert not broken, "broken links:\n" + "\n".join(broken[:40])


def _parse(path: Path) -> _Links:
    p = _Links()
    p.feed(path.read_text(encoding="utf-8", errors="replace"))
    return p
