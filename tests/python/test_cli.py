"""The rac command line: files written, --help everywhere, bad options exit 2."""

import json
import subprocess
import sys

import numpy as np
import pytest

import rac
from rac.cli import main


def run(*args):
    return subprocess.run([sys.executable, "-m", "rac", *args], capture_output=True, text=True, timeout=300)


def test_simulate_writes_files(tmp_path, capsys):
    assert main(["simulate", "--scenario", "paper", "--duration", "1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "settle time" in out
    for name in ("paper.npz", "paper_summary.md", "paper_summary.json", "figures/paper_fig3_error_x.png",
                 "figures/paper_overview.png"):
        assert (tmp_path / name).is_file(), name
    data = json.loads((tmp_path / "paper_summary.json").read_text())
    assert data["name"] == "paper" and data["diverged"] is False
    r = rac.SimulationResult.load(tmp_path / "paper.npz")
    assert r.t.shape == (1001,) and np.isfinite(r.e).all()


def test_report_writes_table(tmp_path):
    assert main(["report", "--duration", "1", "--out", str(tmp_path), "--scenarios", "paper", "paper_literal",
                 "--quiet"]) == 0
    md = (tmp_path / "summary.md").read_text()
    assert "paper's claim" in md and "paper_literal" in md
    # paper never settles and paper_literal diverges (0.606 s): both read "never".
    settle = next(line for line in md.splitlines() if line.startswith("| both errors < 1 mm after"))
    assert settle.split("|")[3:5] == [" never ", " never "], settle
    assert (tmp_path / "figures" / "comparison.png").is_file()


def test_scenarios_lists_names(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    for name in rac.scenario_names():
        assert name in out


@pytest.mark.parametrize("cmd", [[], ["simulate"], ["report"], ["scenarios"]])
def test_help(cmd):
    p = run(*cmd, "--help")
    assert p.returncode == 0 and "usage" in p.stdout.lower()


@pytest.mark.parametrize("bad", [["--nope"], ["simulate", "--duration", "-1"], ["simulate", "--duration", "x"],
                                 ["simulate", "--scenario", "nope"], ["simulate", "--log-every", "0"], ["frobnicate"]])
def test_bad_options_exit_2_with_one_line(bad):
    p = run(*bad)
    assert p.returncode == 2
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "error" in lines[0], p.stderr


def test_cmake_dir_points_at_package_config():
    p = run("--cmake-dir")
    assert p.returncode == 0
    from pathlib import Path

    d = Path(p.stdout.strip())
    assert (d / "racConfig.cmake").is_file() and (d / "racTargets.cmake").is_file()
    assert (Path(rac.include_dir()) / "rac" / "controller.hpp").is_file()
