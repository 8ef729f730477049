"""Smoke test of rac.bench: tiny counts, the report's shape; no timing assertions."""

import json
import math

import pytest

import rac

rac_bench = pytest.importorskip("rac.bench")


def test_controller_rows_are_finite():
    rows = rac_bench.bench_controller(n=200, repeat=1)
    names = [r["name"] for r in rows]
    assert "Controller.step()" in names and "Controller._floor() (binding floor)" in names
    assert all(math.isfinite(r["value"]) for r in rows)
    # Per-call times and their ratio are positive; "step - floor" is a difference of two
    # noisy 200-call timings and may be either sign at this count.
    assert all(r["value"] > 0 for r in rows if not r["name"].startswith("step - floor"))


def test_simulate_and_batch_rows():
    rows = rac_bench.bench_simulate(durations=(0.05,), log_every_long=10, repeat=1)
    assert [r["log_every"] for r in rows] == [1, 10]
    assert rows[0]["rows"] == 51 and rows[1]["rows"] == 6  # 0.05 s at 1 kHz, every 10th
    batch = rac_bench.bench_batch(runs=2, duration=0.05, repeat=1)
    assert batch[-1]["unit"] == "ratio" and batch[-1]["value"] > 0


def test_cli_main_writes_json_and_table(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert rac_bench.cli_main(["--quick", "--only", "controller", "--no-progress", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| controller | Controller.step() |" in printed
    report = json.loads(out.read_text())
    assert report["machine"]["logical_cpus"] >= 1
    assert {r["group"] for r in report["results"]} == {"controller"}
    # Provenance (bench/report.py checks it before it writes a README table).
    prov = report["provenance"]
    assert prov["rac_version"] == rac.__version__
    assert prov["commit"] == "unknown" or (len(prov["commit"]) == 40 and int(prov["commit"], 16) >= 0)
    assert isinstance(prov["dirty"], bool)
    assert prov["cpu"] and prov["logical_cpus"] >= 1 and prov["date_utc"].endswith("Z")
    assert len(prov["load_average_start"].split()) == 3 or prov["load_average_start"] == "n/a"
    assert "compiler" in prov and "flags" in prov


def test_cli_main_help_and_bad_subset(capsys):
    with pytest.raises(SystemExit) as e:
        rac_bench.cli_main(["--help"])
    assert e.value.code == 0
    with pytest.raises(SystemExit) as e:
        rac_bench.cli_main(["--only", "nonsense"])
    assert e.value.code == 2


def test_task_rows():
    """The task group: the Panda loop's rows, its breakdown, and (with MuJoCo) the rollout ratio."""
    rows = rac_bench.bench_task(repeat=1, duration=0.05)
    by = {r["name"]: r for r in rows}
    loop = by["rac.simulate('panda_payload') 0.05 s"]
    assert loop["unit"] == "ms" and loop["value"] > 0 and loop["per_step_us"] > 0
    assert any(n.strip().startswith("of which the C++ loop") for n in by)
    try:
        import mujoco  # noqa: F401
        from mujoco import rollout  # noqa: F401
    except ImportError:
        assert any(r["note"].startswith("skipped") for r in rows)
        return
    mj = [r for r in rows if r["name"].startswith("MuJoCo rollout, bare Panda")]
    sub = int(rac._core.task_loop("panda_payload").substeps)
    # the loop's steps, and x substeps when the plant takes more than one per period
    assert [r["mj_steps"] for r in mj] == ([50] if sub == 1 else [50, 50 * sub])
    assert all(r["value"] > 0 and r["timestep_s"] == pytest.approx(1e-3 / sub) for r in mj)
    ratio = [r for r in rows if r["unit"] == "ratio"]
    assert len(ratio) == len(mj) and all(math.isfinite(r["value"]) and r["value"] > 0 for r in ratio)


def test_cli_only_task_is_accepted(capsys):
    with pytest.raises(SystemExit) as e:
        rac_bench.cli_main(["--only", "task,nonsense"])
    assert e.value.code == 2
    assert "task" in rac_bench.GROUPS


def test_cli_merge_replaces_only_the_groups_run(tmp_path):
    out = tmp_path / "bench.json"
    out.write_text(json.dumps({"benchmark": "rac Python", "results": [
        {"group": "controller", "name": "old", "value": 1.0, "unit": "ns/call", "note": ""},
        {"group": "simulate", "name": "kept", "value": 2.0, "unit": "ms", "note": ""}]}))
    assert rac_bench.cli_main(["--quick", "--only", "controller", "--no-progress", "--merge", "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    names = [(r["group"], r["name"]) for r in report["results"]]
    assert ("simulate", "kept") in names and ("controller", "old") not in names
    assert ("controller", "Controller.step()") in names
    assert report["merged_runs"][0]["groups"] == ["controller"]
    assert report["merged_runs"][0]["provenance"]["rac_version"] == rac.__version__
