"""SimulationResult: summary figures by hand, save/load round trip, DataFrame view, batches."""

import numpy as np
import pytest

import rac


def test_summary_figures_by_hand():
    r = rac.simulate("tuned", duration=2.0)
    s = r.summary()
    late = r.t >= 1.0
    np.testing.assert_allclose(s.max_error_mm, np.abs(r.e[late]).max(axis=0) * 1e3, rtol=1e-12)
    np.testing.assert_allclose(s.peak_tau_Nm, np.abs(r.tau).max(axis=0), rtol=1e-12)
    k = np.flatnonzero(r.t >= 0.1)
    np.testing.assert_allclose(s.chattering_Nm, np.abs(np.diff(r.tau, axis=0))[k - 1].mean(axis=0), rtol=1e-12)
    bad = np.flatnonzero((np.abs(r.e) >= 1e-3).any(axis=1))
    if bad.size and bad[-1] == len(r.t) - 1:
        assert np.isnan(s.settle_time_s)
    else:
        assert s.settle_time_s == pytest.approx(r.t[bad[-1] + 1] if bad.size else r.t[0])
    # a run that never settles reports nan
    assert np.isnan(rac.simulate("paper", duration=2.0).summary().settle_time_s)


def test_save_load_roundtrip(tmp_path):
    r = rac.simulate("paper_literal")
    p = tmp_path / "run.npz"
    r.save(p)
    r2 = rac.SimulationResult.load(p)
    for k in ("t", "q", "qd", "X", "Xd", "e", "tau", "P_hat", "V", "status"):
        np.testing.assert_array_equal(getattr(r, k), getattr(r2, k))
    assert r2.diverged and r2.divergence_time == r.divergence_time and r2.name == "paper_literal"
    with np.load(p) as z:  # plain numpy can read it
        assert z["e"].shape == r.e.shape


def test_dataframe_view():
    pd = pytest.importorskip("pandas")
    df = rac.simulate("paper", duration=0.5).to_dataframe()
    assert isinstance(df, pd.DataFrame) and len(df) == 501
    assert {"t", "e_x", "e_y", "tau_1", "tau_2", "P_hat_5", "V", "status"} <= set(df.columns)


def test_log_decimation_and_batch_agree():
    full = rac.simulate("paper", duration=1.0)
    dec = rac.simulate("paper", duration=1.0, log_every=10)
    assert dec.t.shape == (101,)
    np.testing.assert_array_equal(dec.e, full.e[::10])
    batch = rac.simulate_many(["paper", "tuned", "paper"], threads=2, progress=False)
    np.testing.assert_array_equal(batch[0].e[:1001], rac.simulate("paper").e[:1001])
    np.testing.assert_array_equal(batch[0].tau, batch[2].tau)
    assert [b.name for b in batch] == ["paper", "tuned", "paper"]


def test_lyapunov_decreases_for_adaptive_without_unstructured_terms():
    """eq. (37): with no friction or disturbance (dA = 0) and the exact Jacobian,
    V of eq. (28) is non-increasing along the Slotine-Li closed loop, up to the
    O(dt) error of sampling (tolerance 1e-6 per step, relative to V)."""
    sc = rac.scenario("paper")
    sc.terms = rac.UnstructuredTerms.none()
    sc.controller.law = "adaptive"
    sc.duration = 3.0
    r = rac.simulate(sc)
    dV = np.diff(r.V)
    assert r.V[-1] < r.V[0] - 1.0  # measured: 51.42 -> 49.22 over 3 s
    assert np.all(dV <= 1e-6 * r.V[:-1] + 1e-12), dV.max()


def test_recycled_log_storage_gives_identical_results():
    """simulate() reuses the memory of dropped results (bounded pool): the arrays of a
    run written into recycled storage equal those of a run into fresh memory, and a
    result still alive is never reused."""
    import gc

    from rac import _core

    gc.collect()  # results of earlier tests in reference cycles return their logs now, not mid-test
    _core._log_pool_clear()
    fresh = rac.simulate("tuned", duration=0.5)
    keep = fresh.e.copy()
    junk = rac.simulate("paper", duration=0.8)  # larger log, different numbers
    del junk
    assert _core._log_pool()[0] == 1
    again = rac.simulate("tuned", duration=0.5)  # written into junk's storage
    assert _core._log_pool()[0] == 0
    np.testing.assert_array_equal(again.e, fresh.e)
    np.testing.assert_array_equal(fresh.e, keep)  # the live result was not touched
    for k in ("t", "q", "qd", "X", "Xd", "tau", "P_hat", "V", "status"):
        np.testing.assert_array_equal(getattr(again, k), getattr(fresh, k))
    del again, fresh
    n, nbytes = _core._log_pool()
    assert 1 <= n <= 32 and nbytes <= 64 << 20
    for _ in range(40):
        rac.simulate("tuned", duration=0.2)
    assert _core._log_pool()[0] <= 32
    _core._log_pool_clear()
    assert _core._log_pool() == (0, 0)


@pytest.mark.parametrize("duration, every", [(0.5, 1), (0.5, 7), (0.0125, 1), (1.0, 100)])
def test_scenario_counts_are_the_logs(duration, every):
    """Scenario.steps() and log_rows() are the counts the closed loop uses (one definition,
    in C++): a run that does not diverge logs log_rows() rows, at every log_every-th period."""
    sc = rac.scenario("tuned")
    sc.duration, sc.log_every = duration, every
    r = rac.simulate(sc)
    assert len(r.t) == sc.log_rows() == sc.steps() // every + 1
    np.testing.assert_allclose(r.t[-1], (sc.log_rows() - 1) * every * sc.controller.dt, rtol=0, atol=1e-12)
    sc.log_every = 0
    with pytest.raises(ValueError, match="log_every"):
        sc.log_rows()


# ---- provenance, repr, plot ------------------------------------------------------------------

def test_saved_result_records_scenario_gains_and_version(tmp_path):
    sc = rac.scenario("tuned")
    sc.controller.alpha = 60.0
    r = rac.simulate(sc, duration=0.5, name="mine")
    r.save(tmp_path / "r.npz")
    back = rac.SimulationResult.load(tmp_path / "r.npz")
    assert back.rac_version == rac.__version__
    assert back.config["scenario"]["controller"]["alpha"] == 60.0
    rebuilt = back.scenario
    assert rebuilt == r.scenario and rebuilt.controller.alpha == 60.0 and rebuilt.duration == 0.5
    np.testing.assert_array_equal(rac.simulate(rebuilt).tau, r.tau)  # the file reproduces the run


def test_short_repr_and_plot():
    r = rac.simulate("paper_literal")
    text = repr(r)
    assert text.startswith("SimulationResult('paper_literal', ") and "diverged at 0.6" in text and len(text) < 160
    import matplotlib.pyplot as plt

    for kind in ("overview", "path", "errors"):
        fig = r.plot(kind)
        assert fig.axes and all(ax.get_xlabel() for ax in fig.axes if ax.get_visible())
        plt.close(fig)
    with pytest.raises(ValueError, match="kind"):
        r.plot("nope")


def test_every_axis_has_units():
    import matplotlib.pyplot as plt

    r = rac.simulate("tuned", duration=1.0)
    for fig in (rac.plots.overview(r), rac.plots.compare([r]), rac.plots.task_space_paths([r, r])):
        for ax in fig.axes:
            if ax.get_visible():
                assert "[" in ax.get_ylabel() and "[" in ax.get_xlabel(), (ax.get_title(), ax.get_ylabel())
        plt.close(fig)


def test_estimate_legend_names_true_values_and_bounds():
    import matplotlib.pyplot as plt

    sc = rac.scenario("tuned")
    sc.controller.projection = True
    sc.controller.P_min, sc.controller.P_max = [0.0] * 5, [2.0, 2.0, 3.0, 20.0, 25.0]
    fig = rac.plots.parameter_estimates(rac.simulate(sc, duration=0.5), [3, 4])
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any("true 5.75" in s and "bounds [0, 20]" in s for s in labels), labels
    assert any("true 8.26" in s and "bounds [0, 25]" in s for s in labels), labels
    plt.close(fig)


# ---- loading checks every part of the file --------------------------------------------------

def _saved(tmp_path):
    p = tmp_path / "good.npz"
    rac.simulate("tuned", duration=0.2).save(p)
    with np.load(p) as z:
        return p, {k: z[k] for k in z.files}


def _write(tmp_path, arrays, name="bad.npz"):
    p = tmp_path / name
    np.savez(p, **arrays)
    return p


@pytest.mark.parametrize("mutate, words", [
    (lambda a: a.pop("tau"), "missing tau"),
    (lambda a: a.update(q=a["q"][:-1]), "rows"),
    (lambda a: a.update(e=a["e"].ravel()), "shape"),
    (lambda a: a.update(status=a["status"].astype(float)), "dtype"),
    (lambda a: a.update(t=a["t"].astype(np.complex128)), "dtype"),
    (lambda a: a.update(tau=a["tau"][:, :1]), "differ in width"),
    (lambda a: a.update(P_true=np.zeros(3)), "P_true"),
    (lambda a: a.update(t=a["t"][::-1].copy()), "increasing"),
    (lambda a: a.update(meta=np.array("{not json")), "JSON"),
    (lambda a: a.update(meta=np.array('{"format": 7}')), "layout version 7"),
    (lambda a: a.update(meta=np.array(str(a["meta"]).replace('"dt": 0.001', '"dt": "fast"'))), "'dt'"),
])
def test_load_rejects_inconsistent_files_with_one_clear_error(tmp_path, mutate, words):
    _, arrays = _saved(tmp_path)
    mutate(arrays)
    with pytest.raises(rac.results.ResultFileError, match=words):
        rac.SimulationResult.load(_write(tmp_path, arrays))


def test_load_rejects_corrupt_truncated_and_foreign_files(tmp_path):
    p, _ = _saved(tmp_path)
    data = p.read_bytes()
    cases = {"truncated.npz": data[: len(data) // 2], "garbage.npz": b"\x00" * 100, "text.npz": b"hello\n"}
    for name, blob in cases.items():
        (tmp_path / name).write_bytes(blob)
    np.save(tmp_path / "single.npy", np.zeros(3))
    np.savez(tmp_path / "foreign.npz", x=np.zeros(3))
    for name in (*cases, "single.npy", "foreign.npz"):
        with pytest.raises(rac.results.ResultFileError, match="not a readable rac result"):
            rac.SimulationResult.load(tmp_path / name)
    with pytest.raises(FileNotFoundError):
        rac.SimulationResult.load(tmp_path / "absent.npz")
    assert issubclass(rac.results.ResultFileError, ValueError)


def test_layout_0_files_still_load(tmp_path):
    _, arrays = _saved(tmp_path)
    import json

    meta = json.loads(str(arrays["meta"]))
    for k in ("format", "rac_version", "config"):
        meta.pop(k)
    arrays["meta"] = np.array(json.dumps(meta))
    r = rac.SimulationResult.load(_write(tmp_path, arrays))
    assert r.config is None and r.scenario is None and len(r.t) == 201


def test_missing_pandas_names_the_extra(monkeypatch):
    import builtins

    real = builtins.__import__

    def fake(name, *a, **k):
        if name == "pandas" or name.startswith("pandas."):
            raise ImportError("No module named 'pandas'")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", fake)
    monkeypatch.delitem(__import__("sys").modules, "pandas", raising=False)
    with pytest.raises(ImportError, match=r"pip install 'rac-control\[study\]'"):
        rac.simulate("tuned", duration=0.1).to_dataframe()


@pytest.mark.parametrize("call", ["compare", "compare_task", "run_specs", "summarize"])
def test_the_study_without_pandas_names_the_extra(monkeypatch, call):
    """After ``pip install .`` alone (no study extra) every study entry point that returns a
    DataFrame raises rac.MissingDependency naming the extra, not a bare ModuleNotFoundError."""
    import sys

    from rac import study

    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas now raises ImportError
    with pytest.raises(rac.MissingDependency, match=r"needs pandas.*pip install 'rac-control\[study\]'"):
        if call == "compare":
            study.compare(laws=["proposed"], conditions=["nominal"], duration=0.05, progress=False)
        elif call == "compare_task":
            study.compare(laws=["proposed"], conditions=["nominal"], base="ur5_pose", duration=0.05, progress=False)
        elif call == "run_specs":
            study.run_specs(study.make_specs(["proposed"], ["nominal"], runs=1, duration=0.05), progress=False)
        else:
            study.summarize(None)


# ---- status flags and batched model functions -----------------------------------------------

def test_status_is_an_intflag():
    import enum

    assert issubclass(rac.status, enum.IntFlag)
    w = rac.status.SINGULAR | rac.status.FAULT_NONFINITE
    assert int(w) == int(rac._core.status.SINGULAR) | int(rac._core.status.FAULT_NONFINITE)
    assert rac.status.is_fault(w) and not rac.status.is_fault(rac.status.SATURATED)
    assert rac.status.names(w) == ["singular", "fault_nonfinite"]
    r = rac.simulate("tuned", duration=0.3)
    assert rac.status.SATURATED in rac.status(int(r.status_union))


def test_model_functions_take_batches():
    rng = np.random.default_rng(3)
    th = rac.theta(rac.table1_arm())
    q, qd, v, a = (rng.uniform(-2, 2, (7, 2)) for _ in range(4))
    cases = [
        (rac.mass_matrix, (th,), (q,)), (rac.coriolis_matrix, (th,), (q, qd)), (rac.gravity, (th,), (q,)),
        (rac.regressor, (), (q, qd, a)), (rac.regressor_slotine_li, (), (q, qd, v, a)),
        (rac.forward_kinematics, (1.0, 1.0), (q,)), (rac.jacobian, (1.0, 1.0), (q,)),
        (rac.jacobian_dot, (1.0, 1.0), (q, qd)),
    ]
    for f, fixed, states in cases:
        batch = f(*fixed, *states)
        one = np.stack([f(*fixed, *(s[i] for s in states)) for i in range(7)])
        assert batch.shape == one.shape and batch.shape[0] == 7, f.__name__
        np.testing.assert_array_equal(batch, one)
    # a (2,) argument broadcasts against a batch; mismatched batches and bad shapes still raise
    np.testing.assert_array_equal(rac.coriolis_matrix(th, q, qd[0])[3], rac.coriolis_matrix(th, q[3], qd[0]))
    with pytest.raises(ValueError, match="first dimension"):
        rac.coriolis_matrix(th, q, qd[:3])
    with pytest.raises(ValueError, match="q"):
        rac.mass_matrix(th, np.zeros((4, 3)))


def test_chattering_run_does_not_meet_the_claim():
    # 0.1 mm of task-space noise: the errors stay below 1 mm but the torque chatters by
    # several N m per sample (measured 5-6 N m); rac does not call that the paper's claim.
    sc = rac.scenario("tuned")
    sc.sensor.x_noise_std = 1e-4
    s = rac.simulate(sc, duration=2.0).summary()
    assert max(s.chattering_Nm) > s.chattering_limit_Nm
    assert not s.torque_acceptable and not s.meets_claim
    assert "torque chatters" in s.to_markdown() or not s.tracking_met
    assert rac.simulate("tuned", duration=2.0).summary().meets_claim
