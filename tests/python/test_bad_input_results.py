"""Bad input on the N-joint surface (issue 22: items 8, 9, 12, 13): saved results are
checked on load and written atomically, the MuJoCo chain plant's friction callback cannot
reach another thread's or model's run, the status word prints its bits, ur5_pose's tool
(there from t = 0) is no event, and save_scenario refuses what is not a scenario."""

import json
import threading

import numpy as np
import pytest

import rac
from rac.results import ResultFileError
from rac.task_scenarios import TaskResult

# --------------------------------------------------------------------------------------
# Item 8: TaskResult.load checks the file; results are written atomically


@pytest.fixture(scope="module")
def panda_file(tmp_path_factory):
    """A short panda_payload run (load identifier on) saved under a label of its own."""
    r = rac.simulate("panda_payload", duration=1.2, name="my_panda_run")
    return r, r.save(tmp_path_factory.mktemp("res") / "panda.npz")


def _rewrite(src, dst, drop=(), meta=None, **arrays):
    with np.load(src) as z:
        a = {k: z[k] for k in z.files}
    m = json.loads(str(a["__meta__"]))
    for k in drop:
        if k in m:
            m.pop(k)
        else:
            a.pop(k)
    m.update(meta or {})
    a["__meta__"] = np.array(json.dumps(m))
    a.update(arrays)
    np.savez(dst, **a)
    return dst


def _t_nan(a):
    a = a.copy()
    a[500] = np.nan
    return a


def _first(a, x):
    a = a.copy()
    a[0] = x
    return a


BAD = {  # what is wrong -> (how to make it, the field the refusal names)
    "tau_10_rows": (lambda z: {"tau": z["tau"][:10]}, "tau"),
    "nan_in_t": (lambda z: {"t": _t_nan(z["t"])}, "'t'"),
    "zero_effort": (lambda z: {"effort": _first(z["effort"], 0.0)}, "effort"),
    "negative_effort": (lambda z: {"effort": _first(z["effort"], -87.0)}, "effort"),
    "nan_load_event": (lambda z: {"load_events": np.array([np.nan])}, "load_events"),
}


@pytest.mark.parametrize("what", list(BAD))
def test_load_refuses_inconsistent_arrays_naming_file_and_field(panda_file, tmp_path, what):
    _, p = panda_file
    make, field = BAD[what]
    with np.load(p) as z:
        bad = _rewrite(p, tmp_path / f"{what}.npz", **make(z))
    with pytest.raises(ValueError) as e:
        TaskResult.load(bad)
    assert isinstance(e.value, ResultFileError)
    assert f"'{bad}'" in str(e.value) and field in str(e.value), str(e.value)


@pytest.mark.parametrize("drop", [("payload_id",), ("payload_id", "identified")])
def test_a_file_without_the_identifiers_payload_is_refused(panda_file, tmp_path, drop):
    # loaded as zeros, it turned payload_mass_9s from the identifier's into the control law's
    r, p = panda_file
    assert r.meta["identified"] is True and len(r.payload_id) == len(r.t)
    bad = _rewrite(p, tmp_path / "no_pid.npz", drop=drop)
    with pytest.raises(ResultFileError, match=r"no_pid\.npz.*'payload_id' has shape \(0, 10\) but the run ran "
                                              r"the load identifier"):
        TaskResult.load(bad)


@pytest.mark.parametrize("meta, field", [({"identified": 1}, "identified"), ({"identified": False}, "identified"),
                                         ({"payload_time": None}, "payload_time"), ({"dt": 0.0}, "dt")])
def test_load_refuses_bad_metadata_naming_the_field(panda_file, tmp_path, meta, field):
    _, p = panda_file
    bad = _rewrite(p, tmp_path / "meta.npz", meta=meta)
    with pytest.raises(ResultFileError, match=rf"meta\.npz.*'{field}'"):
        TaskResult.load(bad)


def test_a_saved_run_keeps_its_name_and_figures(panda_file):
    r, p = panda_file
    back = TaskResult.load(p)
    assert back.name == "my_panda_run"
    assert back.metrics()["payload_mass_9s"] == r.metrics()["payload_mass_9s"]
    assert back.identified is True


def _interrupted_savez(monkeypatch):
    real = np.savez_compressed

    def half(file, *a, **k):  # writes a part of the file, then the process is interrupted
        real(file, *a, **k)
        with open(file, "r+b") as fh:
            fh.truncate(100)
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez_compressed", half)


@pytest.mark.parametrize("which", ["task", "two_link"])
def test_an_interrupted_save_leaves_the_previous_file(tmp_path, monkeypatch, which):
    r = rac.simulate("ur5_pose", duration=0.05) if which == "task" else rac.simulate("paper", duration=0.05)
    cls = type(r)
    p = tmp_path / "run.npz"
    r.save(p)
    before = p.read_bytes()
    _interrupted_savez(monkeypatch)
    with pytest.raises(KeyboardInterrupt):
        r.save(p)
    monkeypatch.undo()
    assert p.read_bytes() == before
    assert sorted(x.name for x in tmp_path.iterdir()) == ["run.npz"]  # no temporary left behind
    assert cls.load(p).name == r.name


def _interrupted_at(stop_name, simulate):
    """`simulate` that raises KeyboardInterrupt (Ctrl-C) when asked for `stop_name`."""
    def interrupted(name, **kw):
        if name == stop_name:
            raise KeyboardInterrupt
        return simulate(name, **kw)
    return interrupted


def test_an_interrupted_task_report_leaves_no_stale_summary(tmp_path, monkeypatch):
    from rac import run

    run.report_task_scenarios(["ur5_pose"], tmp_path, duration=0.1, figures=False)
    first = json.loads((tmp_path / "task_summary.json").read_text())
    assert list(first) == ["ur5_pose"]
    monkeypatch.setattr(run, "simulate", _interrupted_at("panda_payload", run.simulate))
    with pytest.raises(KeyboardInterrupt):  # ur5_pose.npz is rewritten (0.2 s), then the report stops
        run.report_task_scenarios(["ur5_pose", "panda_payload"], tmp_path, duration=0.2, figures=False)
    assert len(TaskResult.load(tmp_path / "ur5_pose.npz").t) == 201
    # the 0.1 s run's summary is not left beside the 0.2 s arrays
    assert not (tmp_path / "task_summary.json").exists() and not (tmp_path / "task_summary.md").exists()
    monkeypatch.undo()
    run.report_task_scenarios(["ur5_pose"], tmp_path, duration=0.2, figures=False)
    again = json.loads((tmp_path / "task_summary.json").read_text())
    m = TaskResult.load(tmp_path / "ur5_pose.npz").metrics()
    assert again["ur5_pose"].pop("payload_com_9s_m") == pytest.approx(m.pop("payload_com_9s_m"))
    assert again["ur5_pose"] == pytest.approx(m, nan_ok=True)
    assert not [x for x in tmp_path.iterdir() if x.name.startswith(".")]


def test_an_interrupted_two_link_report_leaves_no_stale_summary(tmp_path, monkeypatch):
    from rac import cli

    argv = ["report", "--out", str(tmp_path), "--duration", "0.1", "--no-figures", "--quiet", "--scenarios"]
    assert cli.main(argv + ["paper"]) == 0
    assert (tmp_path / "summary.json").exists() and (tmp_path / "paper_summary.json").exists()
    monkeypatch.setattr(rac, "simulate", _interrupted_at("tuned", rac.simulate))
    with pytest.raises(KeyboardInterrupt):
        cli.main(argv + ["paper,tuned"])
    assert not (tmp_path / "summary.json").exists() and not (tmp_path / "summary.md").exists()


# --------------------------------------------------------------------------------------
# Item 9: the MuJoCo chain plant

def _mj():  # the optional extra: these tests run where it is installed
    return pytest.importorskip("mujoco")


@pytest.fixture()
def chain_plant():
    _mj()
    from rac.mujoco import MujocoChainPlant

    loop = rac._core.task_loop("ur5_pose")
    plant = MujocoChainPlant(loop)
    plant.set_state(np.asarray(loop.q0) + 0.05, np.full(6, 0.1), t=0.25)
    return plant


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_step_refuses_a_non_finite_torque_and_keeps_the_state(chain_plant, bad):
    q, qd, t = chain_plant.q, chain_plant.qd, chain_plant.t
    tau = np.zeros(6)
    tau[2] = bad
    with pytest.raises(ValueError, match=r"step: tau must be 6 finite"):
        chain_plant.step(tau, 3)
    assert np.array_equal(chain_plant.q, q) and np.array_equal(chain_plant.qd, qd) and chain_plant.t == t
    chain_plant.step(np.zeros(6), 3)  # still steps, from where it was
    assert not np.array_equal(chain_plant.q, q) and np.abs(chain_plant.q - q).max() < 1e-3


@pytest.mark.parametrize("arg", ["q", "qd", "t"])
def test_set_state_refuses_nan_naming_the_argument(chain_plant, arg):
    q, qd, t = chain_plant.q, chain_plant.qd, chain_plant.t
    new = {"q": np.zeros(6), "qd": np.zeros(6), "t": 1.0}
    new[arg] = np.nan if arg == "t" else np.array([0, 0, np.nan, 0, 0, 0.0])
    with pytest.raises(ValueError, match=rf"set_state: {arg} must be"):
        chain_plant.set_state(**new)
    assert np.array_equal(chain_plant.q, q) and np.array_equal(chain_plant.qd, qd) and chain_plant.t == t


def test_a_negative_payload_is_refused(chain_plant):
    p = np.asarray(rac._core.task_loop("ur5_pose").payload_true, dtype=float)
    mass = chain_plant.model.body_mass.copy()
    with pytest.raises(ValueError, match="mass > 0"):
        chain_plant.attach_payload(p * (-4.0 / p[0]))
    assert np.array_equal(chain_plant.model.body_mass, mass)
    with pytest.raises(ValueError, match=r"Payload\.mass must be in \(0, inf\] \(got -4"):
        rac.Payload(mass=-4.0, com=(0, 0, 0.05), time=0.0)


def test_chain_plants_in_four_threads_match_the_serial_run():
    mj = _mj()
    from rac.mujoco import simulate_task_mujoco

    ref = simulate_task_mujoco("panda_payload", duration=0.3)
    out, errors = [None] * 4, []

    def run(i):
        try:
            out[i] = simulate_task_mujoco("panda_payload", duration=0.3)
        except Exception as exc:  # noqa: BLE001 - every failure is reported below
            errors.append(repr(exc))

    threads = [threading.Thread(target=run, args=(i,)) for i in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert errors == []
    for r in out:
        assert np.array_equal(r.q, ref.q) and np.array_equal(r.tau, ref.tau) and np.array_equal(r.payload_id,
                                                                                                ref.payload_id)
    assert mj.get_mjcb_passive() is None


def test_other_models_compile_and_step_while_a_chain_plant_steps(chain_plant):
    mj = _mj()
    xml = '<mujoco><worldbody><body><joint type="hinge" damping="0.5"/><geom size=".1"/></body></worldbody></mujoco>'
    ref_m = mj.MjModel.from_xml_string(xml)
    ref_d = mj.MjData(ref_m)
    ref_d.qvel[0] = 1.0
    for _ in range(50):
        mj.mj_step(ref_m, ref_d)
    stop, errors, other = threading.Event(), [], []

    def elsewhere():
        try:
            while not stop.is_set():
                m = mj.MjModel.from_xml_string(xml)
                d = mj.MjData(m)
                d.qvel[0] = 1.0
                for _ in range(50):
                    mj.mj_step(m, d)
                other.append(float(d.qvel[0]))
        except Exception as exc:  # noqa: BLE001
            errors.append(repr(exc))

    th = threading.Thread(target=elsewhere)
    th.start()
    try:
        for _ in range(40):
            chain_plant.step(np.zeros(6), 25)
    finally:
        stop.set()
        th.join()
    assert errors == [] and other
    assert set(other) == {float(ref_d.qvel[0])}  # the chain plant's friction never reached that model
    assert mj.get_mjcb_passive() is None


def test_one_plant_is_not_stepped_from_two_threads_at_once(chain_plant):
    _mj()
    from rac import mujoco as rm

    q = chain_plant.q
    with rm._friction_installed(chain_plant):  # as while another thread is inside its step()
        with pytest.raises(RuntimeError, match="being stepped by another thread"):
            chain_plant.step(np.zeros(6), 1)
    assert np.array_equal(chain_plant.q, q)
    chain_plant.step(np.zeros(6), 1)


# --------------------------------------------------------------------------------------
# Item 13: the status word printed; ur5_pose's tool is no event


def test_status_prints_its_bit_names(capsys):
    print(rac.status(6))
    assert capsys.readouterr().out == "SATURATED|PROJECTED\n"
    assert f"{rac.status(6)}" == "SATURATED|PROJECTED" and f"{rac.status(6):d}" == "6"
    assert str(rac.status(0)) == "OK"
    assert rac.status.names(6) == ["saturated", "projected"]


def test_status_shows_bits_rac_does_not_define():
    assert str(rac.status(1 << 30)) == hex(1 << 30)
    assert str(rac.status(2 | 1 << 30)) == f"SATURATED|{hex(1 << 30)}"


def test_ur5_pose_tool_from_the_start_is_no_event():
    r = rac.simulate("ur5_pose", duration=1.5)
    assert r.payload_time == 0.0 and r.payload_true[0] > 0
    m = r.metrics()
    assert "max_e_after_event_mm" not in m and "recovery_s" not in m
    assert m["max_e_mm"] < 1.0
    fig = r.plot()
    labels = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert "1 mm" in labels and "payload attached" not in labels
    # panda_payload's payload at 4 s is one
    p = rac.simulate("panda_payload", duration=4.6)
    assert "max_e_after_event_mm" in p.metrics()
    labels = [t.get_text() for ax in p.plot().axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert "payload attached" in labels


# --------------------------------------------------------------------------------------
# Item 12: save_scenario refuses what is not a scenario, writing nothing


@pytest.mark.parametrize("what", ["panda_payload", "tuned", 42, None])
def test_save_scenario_refuses_a_non_scenario_and_writes_nothing(tmp_path, what):
    p = tmp_path / "s.toml"
    with pytest.raises(TypeError, match=r"save_scenario takes a rac\.Scenario, got ") as e:
        rac.save_scenario(what, p)
    if isinstance(what, str):
        assert f"rac.scenario('{what}')" in str(e.value)
    assert list(tmp_path.iterdir()) == []
    # the name's own scenario, saved as the message says, round-trips
    if isinstance(what, str):
        rac.save_scenario(rac.scenario(what), p)
        assert "[scenario]" in p.read_text() and type(rac.load_scenario(p)) is type(rac.scenario(what))
