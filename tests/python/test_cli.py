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
    assert (tmp_path / "figures" / "comparison.png").is_file() and (tmp_path / "figures" / "paths_xy.png").is_file()
    assert "docs/errata.md" in md and "ERRATA" not in md


def test_report_task_scenarios_comma_separated(tmp_path):
    # the spelling: --scenarios panda_payload,ur5_pose (spaces work too)
    assert main(["report", "--duration", "1", "--out", str(tmp_path), "--scenarios", "panda_payload,ur5_pose",
                 "--quiet"]) == 0
    md = (tmp_path / "task_summary.md").read_text()
    assert "| panda_payload |" in md and "| ur5_pose |" in md
    assert (tmp_path / "figures" / "panda_payload_payload.png").is_file()
    assert main(["report", "--scenarios", "panda_payload,bogus", "--out", str(tmp_path)]) == 2


def test_scenarios_lists_names(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    for name in rac.scenario_names():
        assert name in out


@pytest.mark.parametrize("cmd", [[], ["simulate"], ["report"], ["scenarios"]])
def test_help(cmd):
    p = run(*cmd, "--help")
    assert p.returncode == 0 and "usage" in p.stdout.lower()


BAD = [
    ["--nope"], ["frobnicate"],
    ["simulate", "--duration", "-1"], ["simulate", "--duration", "x"], ["simulate", "--duration", "inf"],
    ["simulate", "--duration", "nan"], ["simulate", "--duration", "1e300"], ["simulate", "--duration", "999999"],
    ["simulate", "--scenario", "nope"], ["simulate", "--log-every", "0"], ["simulate", "--log-every", "10**30"],
    ["simulate", "--log-every", "100000000000"], ["simulate", "--log-every", "99999999999999999999999"],
    ["simulate", "--out", ""], ["simulate", "--config", "absent.toml"], ["simulate", "--scenario", "tuned", "--config", "x"],
    ["report", "--scenarios", "paper", "bogus"], ["report", "--duration", "0"], ["report", "--out", ""],
    ["report", "--duration", "5e5"], ["report", "--jobs", "0"], ["report", "--figures", "many"],
    ["animate", "--out", "x.avi"], ["animate", "--fps", "0"], ["animate", "--result", "absent.npz"],
    ["animate", "--speed", "-1"], ["animate", "--fps", "1000", "--speed", "0.01"],
    ["scenarios", "--toml", "nope"], ["scenarios", "--out", "x.toml"], ["scenarios", "--toml", "tuned", "--out", "x.txt"],
    ["sweep", "--seed", "-1"], ["compare", "--seed", "-3"], ["sweep", "--out", ""], ["compare", "--duration", "inf"],
    ["sweep", "--runs", "0"],
]


@pytest.mark.parametrize("bad", BAD, ids=[" ".join(b) or "''" for b in BAD])
def test_bad_options_exit_2_with_one_line_and_write_nothing(bad, tmp_path):
    before = set(tmp_path.iterdir())
    p = subprocess.run([sys.executable, "-m", "rac", *bad], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert p.returncode == 2, (p.returncode, p.stderr[-2000:])
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "error" in lines[0] and "Traceback" not in p.stderr, p.stderr
    assert set(tmp_path.iterdir()) == before, "wrote files before failing"


def test_out_that_is_a_file_or_unwritable_is_refused(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    for argv in (["simulate", "--out", str(f)], ["report", "--out", str(f)], ["report", "--out", str(f / "sub")],
                 ["animate", "--out", str(tmp_path)]):
        p = run(*argv)
        assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, (argv, p.stderr)
    assert f.read_text() == "x"


def test_version():
    p = run("--version")
    assert p.returncode == 0 and p.stdout.strip().startswith(f"rac {rac.__version__}")


def test_simulate_out_paths_are_joined_cleanly(tmp_path, capsys):
    assert main(["simulate", "--duration", "0.2", "--no-figures", "--out", str(tmp_path) + "/"]) == 0
    out = capsys.readouterr().out
    assert "//" not in out and f"{tmp_path}/tuned.npz" in out


def test_config_file_round_trip_through_the_cli(tmp_path, capsys):
    toml = tmp_path / "my.toml"
    assert main(["scenarios", "--toml", "tuned", "--out", str(toml)]) == 0
    toml.write_text(toml.read_text().replace("alpha = 75.0", "alpha = 50.0").replace('name = "tuned"', 'name = "mine"'))
    assert main(["simulate", "--config", str(toml), "--duration", "0.5", "--no-figures", "--out", str(tmp_path)]) == 0
    r = rac.SimulationResult.load(tmp_path / "mine.npz")
    assert r.scenario.controller.alpha == 50.0 and r.name == "mine" and r.t[-1] == pytest.approx(0.5)
    assert main(["scenarios", "--toml", "paper"]) == 0
    assert "[scenario.controller]" in capsys.readouterr().out
    toml.write_text("[scenario.controller]\nalfa = 1.0\n")
    p = run("simulate", "--config", str(toml), "--out", str(tmp_path / "never"))
    assert p.returncode == 2 and "scenario.controller.alfa" in p.stderr and not (tmp_path / "never").exists()


def test_animate_writes_a_gif(tmp_path):
    out = tmp_path / "arm.gif"
    assert main(["animate", "--scenario", "tuned", "--duration", "1", "--fps", "10", "--out", str(out)]) == 0
    from PIL import Image

    with Image.open(out) as im:
        assert im.format == "GIF" and im.n_frames == 11


def test_compare_without_pandas_names_the_extra(tmp_path):
    code = ("import sys, importlib.util as u; f = u.find_spec; "
            "u.find_spec = lambda n, *a: None if n == 'pandas' else f(n, *a); "
            "from rac.cli import main; sys.exit(main(['compare', '--out', sys.argv[1]]))")
    p = subprocess.run([sys.executable, "-c", code, str(tmp_path / "c")], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "pip install 'rac-control[study]'" in p.stderr and not (tmp_path / "c").exists()


def test_cmake_dir_points_at_package_config():
    p = run("--cmake-dir")
    assert p.returncode == 0
    from pathlib import Path

    d = Path(p.stdout.strip())
    assert (d / "racConfig.cmake").is_file() and (d / "racTargets.cmake").is_file()
    assert (Path(rac.include_dir()) / "rac" / "controller.hpp").is_file()
