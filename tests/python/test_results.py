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
